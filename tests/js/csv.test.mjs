// csv.js: a comparison's curves as CSV.
import { test } from "node:test";
import assert from "node:assert/strict";
import { csvText } from "../../web/js/csv.js";

test("one row per trial, a column per curve, empty past a short curve's end, names quoted where needed", () => {
  const text = csvText([{ head: "mse #1 plain", y: [0.5, 0.25] }, { head: 'mse #2 "q1, 10"', y: [1] }]);
  assert.equal(text, 'trial,mse #1 plain,"mse #2 ""q1, 10"""\n1,0.5,1\n2,0.25,\n');
  assert.equal(csvText([]), "trial\n");
});
