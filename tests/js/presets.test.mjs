// presets.js: a preset shows exactly the runs its caption names, from the newest sets the server answers.
import { test } from "node:test";
import assert from "node:assert/strict";
import { missingText, presetCaption, presetRuns, setQuery, setsOf } from "../../web/js/presets.js";

const KEYS = ["ilc-2-current", "ilc-2-previous", "rc-2-current", "rc-2-previous", "rc-1-current", "ilc-1-current", "ilc-1-previous"];
const scheme = (key) => { const [mode, models, error_path] = key.split("-"); return { mode, models: Number(models), error_path }; };
const CATALOG = { variants: KEYS.map((key) => ({ key, scheme: scheme(key) })), families: [{ family: "p-type" }, { family: "plug-in-rc" }] };
let next = 1;
const run = (key, extra = {}) => ({ id: next++, scheme: scheme(key), condition: "design model", tags: ["paper"], ...extra });
const family = (name, mode) => ({ id: next++, scheme: { family: name, mode }, condition: "design model", tags: ["classical"] });
const paper = KEYS.map((k) => run(k));

test("ILC vs RC shows the three pairs that differ only in mode (ILC, one model, previous error has no RC twin)", () => {
  const shown = presetRuns("ilc-rc", { paper });
  assert.deepEqual(shown.map((r) => `${r.scheme.mode}-${r.scheme.models}-${r.scheme.error_path}`).sort(),
    ["ilc-1-current", "ilc-2-current", "ilc-2-previous", "rc-1-current", "rc-2-current", "rc-2-previous"]);
  assert.deepEqual(shown.map((r) => r.id), [...shown.map((r) => r.id)].sort((a, b) => a - b));
});

test("one vs two models and current vs previous error pair the paper's variants by that choice only", () => {
  const models = presetRuns("models", { paper }).map((r) => `${r.scheme.mode}-${r.scheme.models}-${r.scheme.error_path}`).sort();
  assert.deepEqual(models, ["ilc-1-current", "ilc-1-previous", "ilc-2-current", "ilc-2-previous", "rc-1-current", "rc-2-current"]);
  const path = presetRuns("error-path", { paper }).map((r) => `${r.scheme.mode}-${r.scheme.models}-${r.scheme.error_path}`).sort();
  assert.deepEqual(path, ["ilc-1-current", "ilc-1-previous", "ilc-2-current", "ilc-2-previous", "rc-2-current", "rc-2-previous"]);
});

test("paper vs classical shows the paper set beside the baselines; a baseline tagged paper is not a paper variant", () => {
  const classical = [family("p-type", "ilc"), family("plug-in-rc", "rc")];
  const stray = { ...family("p-type", "ilc"), tags: ["paper"] };
  assert.equal(presetRuns("paper", { paper: [...paper, stray] }).length, 7);
  const shown = presetRuns("classical", { paper, classical });
  assert.equal(shown.length, 9);
  assert.equal(shown.filter((r) => r.scheme.family).length, 2);
  assert.deepEqual(setsOf("classical"), ["paper", "classical"]);
  assert.deepEqual(setsOf("ilc-rc"), ["paper"]);
});

test("grouped by condition, a pair is the two runs under the same condition", () => {
  const lab = KEYS.map((k) => run(k, { condition: "friction" }));
  const shown = presetRuns("ilc-rc", { paper: [...paper, ...lab] }, true);
  assert.equal(shown.length, 12);
  assert.deepEqual(setQuery("paper", true), { tag: "paper", by_condition: true });
  assert.deepEqual(setQuery("classical", false), { tag: "classical" });
});

test("an empty preset says no run is tagged, and offers to make the set", () => {
  const said = missingText("ilc-rc", { paper: [] }, CATALOG, 0);
  assert.equal(said.text, "No runs for this preset yet: no run is tagged “paper” yet.");
  assert.deepEqual(said.make, ["paper"]);
  const both = missingText("classical", { paper: [], classical: [] }, CATALOG, 0);
  assert.deepEqual(both.make, ["paper", "classical"]);
});

test("a partial set says which variants it lacks, and a complete one says nothing", () => {
  const five = paper.filter((r) => !["rc-1-current", "ilc-1-previous"].includes(`${r.scheme.mode}-${r.scheme.models}-${r.scheme.error_path}`));
  const said = missingText("paper", { paper: five }, CATALOG, 5);
  assert.equal(said.text, "All seven shows the 5 runs it has: the “paper” runs have 5 of the 7, without rc-1-current, ilc-1-previous (not run, or failed).");
  assert.deepEqual(missingText("paper", { paper }, CATALOG, 7), { text: "", make: [] });
});

test("the captions say where the runs come from and what the line styles mean", () => {
  assert.match(presetCaption("ilc-rc", false), /newest paper set that differ only in mode\. Line: ILC solid, RC dashed/);
  assert.equal(presetCaption("ilc-rc", true).includes("Line:"), false);
  assert.match(presetCaption("classical", false), /classical set/);
  assert.equal(presetCaption("", false), "");
});
