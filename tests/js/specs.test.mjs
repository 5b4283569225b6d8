// specs.js: the launch bodies of the paper and classical sets, a family's spec, numbers from the form's text.
import { test } from "node:test";
import assert from "node:assert/strict";
import { classicalSet, familySpec, paperSet, parseNumber } from "../../web/js/specs.js";

const CATALOG = {
  defaults: { trials: 200 },
  variants: [{ key: "ilc-2-current", scheme: { mode: "ilc", models: 2, error_path: "current" }, section: "3.1", figure: 15,
    title: "ILC, two models", weights: { q1: 0.1, q2: 0.01, r: 1 }, observer: { qo1: 1, qo2: 1, ro: 1 } }],
  families: [{ family: "p-type", title: "P-type ILC", parameters: { gamma: {}, lead: {}, q_cutoff_hz: {} } }],
};

test("the paper set is each variant with its default weights, named by its figure and tagged paper", () => {
  assert.deepEqual(paperSet(CATALOG), [{
    spec: { scheme: { mode: "ilc", models: 2, error_path: "current" }, weights: { q1: 0.1, q2: 0.01, r: 1 },
      observer: { qo1: 1, qo2: 1, ro: 1 }, trials: 200 },
    name: "fig15 ilc-2-current", tags: ["paper"], notes: "§3.1, Fig. 15: ILC, two models",
  }]);
});

test("the classical set is each family with its defaults, tagged classical", () => {
  assert.deepEqual(classicalSet(CATALOG), [{ spec: { scheme: { family: "p-type" }, trials: 200 }, name: "p-type",
    tags: ["classical"], notes: "P-type ILC" }]);
});

test("a family's spec has its learning parameters and no LQR weights or rig; an empty field is its default", () => {
  const spec = { scheme: { mode: "ilc" }, weights: { q1: 1 }, observer: {}, rig: { friction: {} }, trials: 50 };
  assert.deepEqual(familySpec(spec, CATALOG.families[0], { gamma: " 0.5 ", lead: "2", q_cutoff_hz: "" }),
    { scheme: { family: "p-type" }, trials: 50, learning: { gamma: 0.5, lead: 2 } });
  assert.deepEqual(familySpec({}, CATALOG.families[0], { gamma: "half" }).learning, { gamma: "half" });
});

test("a number where the text is one, else the text for the service to name", () => {
  assert.equal(parseNumber(" 1e-3 "), 0.001);
  assert.equal(parseNumber("abc"), "abc");
  assert.equal(parseNumber(""), "");
});
