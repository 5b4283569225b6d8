// colors.js: a run's colour is a function of the run alone, the same in every view and preset.
import { test } from "node:test";
import assert from "node:assert/strict";
import { colorOrder, cssDash, dashOf, runColor } from "../../web/js/colors.js";

const CATALOG = { variants: [{ key: "ilc-2-current" }, { key: "rc-2-current" }], families: [{ family: "p-type" }] };
const ORDER = colorOrder(CATALOG);
const ILC = { mode: "ilc", models: 2, error_path: "current" };

test("the paper set's runs take their variant's colour, the same under every condition", () => {
  const a = { id: 3, scheme: ILC, tags: ["paper"], condition: "design model" };
  const b = { id: 40, scheme: ILC, tags: ["paper"], condition: "friction" };
  const rc = { id: 4, scheme: { ...ILC, mode: "rc" }, tags: ["paper"] };
  assert.equal(runColor(a, ORDER), runColor(b, ORDER));
  assert.notEqual(runColor(a, ORDER), runColor(rc, ORDER));
  assert.deepEqual(ORDER, ["ilc-2-current", "rc-2-current", "p-type"]);
});

test("any other run takes a colour from its id: 30 runs of one sweep get 30 colours, and the same ones tomorrow", () => {
  const runs = Array.from({ length: 30 }, (_, i) => ({ id: 100 + i, scheme: ILC, tags: ["sweep-3"] }));
  const colours = runs.map((r) => runColor(r, ORDER));
  assert.equal(new Set(colours).size, 30);
  assert.deepEqual(runs.map((r) => runColor({ ...r }, ORDER)), colours);
});

test("the line style says what a view compares", () => {
  const ilc = { id: 1, scheme: ILC, condition: "design model" };
  const rc = { id: 2, scheme: { ...ILC, mode: "rc" }, condition: "friction" };
  assert.equal(dashOf(ilc, { dim: "mode", values: ["ilc", "rc"] }), "solid");
  assert.equal(dashOf(rc, { dim: "mode", values: ["ilc", "rc"] }), "dash");
  assert.equal(dashOf(rc, { grouped: true, conditions: ["design model", "friction"] }), "dash");
  assert.equal(dashOf({ id: 3, scheme: { family: "p-type", mode: "ilc" } }), "dot");
  assert.equal(dashOf(ilc), "solid");
  assert.equal(cssDash("dot"), "dotted");
});
