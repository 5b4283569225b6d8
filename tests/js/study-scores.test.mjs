// study-scores.js: how the Sweeps and Tunings tabs read their points.
import { test } from "node:test";
import assert from "node:assert/strict";
import { evaluationKind, heatCells, pareto, pointKind, setPath } from "../../web/js/study-scores.js";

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
