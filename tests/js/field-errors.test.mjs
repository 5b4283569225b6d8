// field-errors.js: a 422 in a user's words, each reason with the field it belongs to.
import { test } from "node:test";
import assert from "node:assert/strict";
import { fieldErrors, fieldOf, placeErrors, plainText } from "../../web/js/field-errors.js";

// POST /api/sweeps's answer to {"weights.q1": {"log": [-1, 10], "points": 0}}, as the service gives it
const UNION = "list[json-or-python[json=any,python=tagged-union[list[...],dict[str,...],str,bool,int,float,none]]]";
const SWEEP_422 = [
  { type: "list_type", loc: ["body", "grid", "weights.q1", UNION], msg: "Input should be a valid list" },
  { type: "greater_than", loc: ["body", "grid", "weights.q1", "function-after[_one_scale(), Range]", "log", 0], msg: "Input should be greater than 0" },
  { type: "greater_than_equal", loc: ["body", "grid", "weights.q1", "function-after[_one_scale(), Range]", "points"],
    msg: "Input should be greater than or equal to 1" },
  { type: "greater_than_equal", loc: ["body", "spec", "trials"], msg: "Input should be greater than or equal to 1" },
  { type: "value_error", loc: ["body", "grid"], msg: "1000 x 1000 values x 1 condition(s) = 1000000 runs, more than max_points = 500" },
];

test("pydantic's schema tags leave the field, a range's ends are named, the union's other branch is dropped", () => {
  assert.deepEqual(fieldErrors(SWEEP_422), [
    { field: "grid.weights.q1.from", msg: "must be greater than 0" },
    { field: "grid.weights.q1.points", msg: "must be greater than or equal to 1" },
    { field: "trials", msg: "must be greater than or equal to 1" },
    { field: "grid", msg: "1000 x 1000 values x 1 condition(s) = 1000000 runs, more than max_points = 500" },
  ]);
  assert.equal(fieldOf(["body", "spec", "weights", "q1", "constrained-float"]), "weights.q1");
  assert.equal(fieldOf(["body", "space", "weights.r", "function-after[_ordered(), function-after[_one_scale(), TuningRange]]", "log", 1]),
    "space.weights.r.to");
  assert.equal(fieldOf(["body", "spec", "axes", "x", "reference", 0]), "axes.x.reference.0"); // an index elsewhere stays
});

test("a type mismatch with no better reason for its field is kept, in plain words", () => {
  assert.deepEqual(fieldErrors([{ type: "float_type", loc: ["body", "spec", "weights", "r"], msg: "Input should be a valid number" }]),
    [{ field: "weights.r", msg: "must be a valid number" }]);
  assert.equal(plainText("Value error, q1 must be positive"), "q1 must be positive");
  assert.deepEqual(fieldErrors("busy"), [{ field: "", msg: "busy" }]);
});

test("each reason goes to the longest place that holds its field, the part past it first; the rest apart", () => {
  const placed = placeErrors(fieldErrors(SWEEP_422), ["grid.weights.q1", "trials"]);
  assert.deepEqual(placed["grid.weights.q1"], ["from: must be greater than 0", "points: must be greater than or equal to 1"]);
  assert.deepEqual(placed.trials, ["must be greater than or equal to 1"]);
  assert.deepEqual(placed.rest, ["grid: 1000 x 1000 values x 1 condition(s) = 1000000 runs, more than max_points = 500"]);
});
