// study-scores.js: how the Sweeps and Tunings tabs read their points.
import { test } from "node:test";
import assert from "node:assert/strict";
import { axisType, edges, edgeText, evaluationKind, flatText, heatCells, pareto, percentText, pointKind, rangeOf, setPath, spread }
  from "../../web/js/study-scores.js";

test("a point is ok, failed, diverged (or unstable) or open; an evaluation ok, infeasible, failed or open", () => {
  assert.equal(pointKind({ status: "done" }), "ok");
  assert.equal(pointKind({ status: "done", diverged: true }), "diverged");
  assert.equal(pointKind({ status: "done", stable: false }), "diverged");
  assert.equal(pointKind({ status: "failed" }), "failed");
  assert.equal(pointKind({ status: "running" }), "open");
  assert.equal(evaluationKind({ state: null }), "open");
  assert.equal(evaluationKind({ state: "fail" }), "failed");
  assert.equal(evaluationKind({ state: "complete", feasible: false }), "infeasible");
  assert.equal(evaluationKind({ state: "complete", feasible: true }), "ok");
});

test("a heat map cell keeps the best finished point over the other fields", () => {
  const p = (q1, r, q2, final, status = "done") => ({ params: { q1, r, q2 }, final_mse: final, status });
  const cells = heatCells([p(1, 1, 0.1, 5), p(1, 1, 0.2, 3), p(1, 1, 0.3, 1, "running"), p(2, 1, 0.1, 9)], "q1", "r", (x) => x.final_mse);
  assert.equal(cells.size, 2);
  assert.equal(cells.get(JSON.stringify([1, 1])).final_mse, 3);
});

test("the Pareto front keeps the points no other beats on both effort and MSE", () => {
  const pts = [[1, 5], [2, 3], [3, 4], [4, 1], [2, 6]].map(([mean_effort, final_mse]) => ({ mean_effort, final_mse }));
  assert.deepEqual(pareto(pts).map((p) => [p.mean_effort, p.final_mse]), [[1, 5], [2, 3], [4, 1]]);
});

test("a point's value is written at its dotted path, objects made on the way", () => {
  assert.deepEqual(setPath({ weights: { q2: 1 } }, "weights.q1", 10), { weights: { q2: 1, q1: 10 } });
  assert.deepEqual(setPath({}, "true_plant.gain", 1.3), { true_plant: { gain: 1.3 } });
});

test("a study's spread is relative to its lowest value; below 5 % it reads flat, with its percentage", () => {
  const s = spread([1.5512e-9, 1.5518e-9, 1.5650e-9, null, -1]);
  assert.equal(s.lo, 1.5512e-9);
  assert.equal(percentText(s.relative), "0.89 %");
  assert.equal(flatText(s), "flat: all points within 0.89 % of the best");
  assert.equal(flatText(spread([1, 2])), ""); // 100 %: not flat
  assert.equal(spread([3]), null);
  assert.equal(flatText(null), "");
});

test("the best point is on the edge where it sits at an end of a field of three values or more", () => {
  const ranges = { "weights.q1": rangeOf({ log: [0.1, 1000], points: 5 }), "weights.r": rangeOf([0.1, 1, 10]),
    "weights.q2": rangeOf({ linear: [0, 1], points: 2 }) };
  assert.deepEqual(edges({ "weights.q1": 1000, "weights.r": 1, "weights.q2": 1 }, ranges),
    [{ field: "weights.q1", end: "high", value: 1000 }]); // q2 has two values: no inside, so no edge
  assert.deepEqual(edges({ "weights.q1": 10, "weights.r": 0.1 }, ranges), [{ field: "weights.r", end: "low", value: 0.1 }]);
  // a tuning's continuous range: within 2 % of an end in log10 counts, 10 in [0.1, 1000] does not
  const tuned = { "weights.q1": rangeOf({ log: [0.1, 1000] }) };
  assert.equal(edges({ "weights.q1": 950 }, tuned).length, 1);
  assert.equal(edges({ "weights.q1": 10 }, tuned).length, 0);
  assert.match(edgeText(edges({ "weights.q1": 1000 }, ranges)), /q1 at the top of its range \(1000\).*widen the range/);
  assert.equal(edgeText([]), "");
});

test("an axis is logarithmic where its positive values span two decades", () => {
  assert.equal(axisType([1e-9, 2e-7]), "log");
  assert.equal(axisType([1.55e-9, 1.56e-9]), "linear");
  assert.equal(axisType([-1, 1000]), "linear");
});
