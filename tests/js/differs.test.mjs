// differs.js: "What differs" names the settings that differ, says "off" for an effect a run has not switched on,
// and "—" (with why) where a setting does not apply.
import { test } from "node:test";
import assert from "node:assert/strict";
import { flatten, notApplicable, settingLabel, settingsOf, whatDiffers } from "../../web/js/differs.js";

const ILC = { mode: "ilc", models: 2, error_path: "current" };
const run = (id, spec, extra = {}) => ({ id, scheme: spec.scheme || ILC, condition: "design model", ...extra, spec });
const diff = (runs) => whatDiffers(runs, runs.map((r) => settingsOf(r, r.spec, "X Y Z")));

test("only the settings that differ, in the launch panel's order", () => {
  const a = run(1, { scheme: ILC, weights: { q1: 0.1, q2: 0.01, r: 1 }, trials: 200 });
  const b = run(2, { scheme: ILC, weights: { q1: 10, q2: 0.01, r: 1 }, trials: 100 });
  const { keys, cells } = diff([a, b]);
  assert.deepEqual(keys, ["trials", "weights.q1"]);
  assert.deepEqual(cells.map((c) => c["weights.q1"].text), ["0.1", "10"]);
});

test("a rig effect one run has and the other has not reads on/off, its parameters off, never 'default'", () => {
  const friction = run(1, { scheme: ILC, rig: { friction: { coulomb: 0.02 }, seed: 2 } }, { condition: "friction (coulomb 0.02)" });
  const plain = run(2, { scheme: ILC });
  const atDefaults = run(3, { scheme: ILC, rig: { friction: {} } }, { condition: "friction" });
  const { keys, cells } = diff([friction, plain, atDefaults]);
  assert.ok(keys.includes("rig.friction"), "an effect at its defaults ({}) still differs from none");
  assert.deepEqual(cells.map((c) => c["rig.friction"].text), ["on", "off", "on"]);
  assert.deepEqual(cells.map((c) => c["rig.friction.coulomb"].text), ["0.02", "off", "default"]);
  assert.deepEqual(cells.map((c) => c["rig.seed"].text), ["2", "default", "default"]);
  assert.deepEqual(cells.map((c) => c.condition.text), ["friction (coulomb 0.02)", "design model", "friction"]);
});

test("per-axis effects are off on the axes that lack them", () => {
  const a = run(1, { scheme: ILC, axes: { x: { rig: { saturation: { limit: 8 } } }, y: {} } });
  const b = run(2, { scheme: ILC, axes: { x: {}, y: {} } });
  const { cells } = diff([a, b]);
  assert.deepEqual(cells.map((c) => c["axes.x.rig.saturation.limit"].text), ["8", "off"]);
});

test("a classical baseline's LQR weights and internal models do not apply; the paper's runs have no learning law", () => {
  const paper = run(1, { scheme: ILC, weights: { q1: 0.1, q2: 0.01, r: 1 } });
  const baseline = run(2, { scheme: { family: "p-type" }, learning: { gamma: 0.5 } }, { scheme: { family: "p-type", mode: "ilc" } });
  const { keys, cells } = diff([paper, baseline]);
  assert.ok(keys.includes("scheme.family") && keys.includes("learning.gamma"));
  assert.equal(cells[1]["weights.q1"].text, "—");
  assert.match(cells[1]["weights.q1"].why, /^does not apply: the classical baseline p-type is not designed by LQR/);
  assert.equal(cells[1]["scheme.models"].text, "—");
  assert.equal(cells[0]["learning.gamma"].text, "—");
  assert.equal(cells[1]["scheme.mode"].text, "ilc");
  assert.equal(notApplicable(paper, "weights.q1"), "");
});

test("long lists are counted, not spelled out; labels read in words", () => {
  assert.deepEqual(flatten({ reference: Array(200).fill(0), a: [1, 2] }), { reference: "[200 values]", a: "[1,2]" });
  assert.equal(settingLabel("weights.q1"), "q1: internal-model weight");
  assert.equal(settingLabel("axes.y.noise.std"), "Y axis: Noise σ (m)");
  assert.equal(settingLabel("rig.friction.coulomb"), "Rig: friction.coulomb");
});

test("two classical runs differ by their learning parameters, named; a paper run has none of them", () => {
  const p = (id, gamma) => run(id, { scheme: { family: "p-type" }, learning: { gamma, q_cutoff_hz: null } },
    { scheme: { family: "p-type", mode: "ilc" } });
  const paper = run(3, { scheme: ILC, weights: { q1: 0.1, q2: 0.01, r: 1 } });
  const { keys, cells } = diff([p(1, 30), p(2, 10), paper]);
  assert.ok(keys.includes("learning.gamma"));
  assert.deepEqual(cells.slice(0, 2).map((c) => c["learning.gamma"].text), ["30", "10"]);
  assert.equal(cells[2]["learning.gamma"].text, "—");
  assert.match(cells[2]["learning.gamma"].why, /no learning parameter gamma/);
  assert.equal(settingLabel("learning.gamma"), "Learning: gamma");
  assert.ok(keys.indexOf("learning.gamma") < keys.indexOf("weights.q1"));
});

test("a measured run beside its design differs only in where its trials come from, the first row", () => {
  const spec = { scheme: ILC, trials: 12 };
  const { keys, cells } = diff([run(1, spec, { kind: "simulated" }), run(2, spec, { kind: "measured", design_run_id: 1 })]);
  assert.deepEqual(keys, ["kind"]);
  assert.deepEqual(cells.map((c) => c.kind.text), ["the model (simulated)", "a rig (measured)"]);
  assert.equal(settingLabel("kind"), "Trials from");
});
