// curves.js: smoothing, trials to target and the log axis's floor.
import { test } from "node:test";
import assert from "node:assert/strict";
import { AUTO_DECADES, logAxis, smoothed, trialsToTarget } from "../../web/js/curves.js";

test("smoothing is an EMA of log10 MSE; off returns the series itself", () => {
  const y = [1e-3, 1e-5, 1e-5];
  assert.equal(smoothed(y, 0), y);
  const s = smoothed(y, 0.5);
  assert.ok(Math.abs(Math.log10(s[1]) - -4) < 1e-12 && Math.abs(Math.log10(s[2]) - -4.5) < 1e-12);
});

test("trials to target is the first trial below the fraction of trial 1", () => {
  assert.equal(trialsToTarget([1, 0.5, 0.09, 0.01], 0.1), 3);
  assert.equal(trialsToTarget([1, 0.5], 0.1), null);
});

test("an inverse-model run at 1e-35 does not stretch the axis: the floor is 10 decades under the top, and it is named", () => {
  const curves = [{ name: "#1 ilc", y: [1e-3, 1e-9] }, { name: "#2 inverse", y: [1e-3, 1e-35] }];
  const { range, floor, below } = logAxis(curves, "");
  assert.equal(floor, 1e-3 * 10 ** -AUTO_DECADES);
  assert.ok(Math.abs(range[0] - (Math.log10(floor) - 0.2)) < 1e-9 && Math.abs(range[1] - (-3 + 0.2)) < 1e-9);
  assert.deepEqual(below, [{ name: "#2 inverse", low: 1e-35 }]);
});

test("curves within the automatic floor keep plotly's own range; 'none' shows every decade; a chosen floor holds", () => {
  const curves = [{ name: "#1", y: [1e-3, 1e-9] }];
  assert.deepEqual(logAxis(curves, ""), { range: null, floor: null, below: [] });
  assert.deepEqual(logAxis([{ name: "#2", y: [1e-3, 1e-35] }], "none"), { range: null, floor: null, below: [] });
  const chosen = logAxis(curves, "1e-6");
  assert.equal(chosen.floor, 1e-6);
  assert.deepEqual(chosen.below, [{ name: "#1", low: 1e-9 }]);
  assert.deepEqual(logAxis([], ""), { range: null, floor: null, below: [] });
});
