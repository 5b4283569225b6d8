// What the compare plots draw from a run's series: smoothing, the trials-to-target marker and the log axis's
// floor. Pure functions (no DOM), unit-tested under node --test.

/** Decades below the highest value drawn that an automatic floor keeps: an inverse-model run at 1e-35 would
 * otherwise stretch a log axis of 1e-3 ... 1e-9 curves over 32 decades. */
export const AUTO_DECADES = 10;

/** Exponential moving average of log10 y (`alpha`; 0: none), back in y's units. */
export function smoothed(y, alpha) {
  if (!alpha) return y;
  let s = Math.log10(y[0]);
  return y.map((v, k) => { s = k ? alpha * s + (1 - alpha) * Math.log10(v) : s; return 10 ** s; });
}

/** The first trial (1-based) whose MSE is below `fraction` of trial 1's, or null. */
export function trialsToTarget(mse, fraction) {
  const k = mse.findIndex((v) => v < fraction * mse[0]);
  return k < 0 ? null : k + 1;
}

/** The log axis of `curves` ([{name, y}]) under "clip below" `clip` ("" automatic, "none", or a floor such as
 * "1e-12"): `range` in log10 units for plotly (null: plotly's own), `floor`, and the curves that go below it
 * (with their lowest value), which the plot names. */
export function logAxis(curves, clip) {
  const positive = curves.map((c) => ({ name: c.name, low: Math.min(...c.y.filter((v) => v > 0)), high: Math.max(...c.y) }))
    .filter((c) => Number.isFinite(c.low) && Number.isFinite(c.high));
  if (!positive.length || clip === "none") return { range: null, floor: null, below: [] };
  const top = Math.max(...positive.map((c) => c.high));
  const floor = clip ? Number(clip) : top * 10 ** -AUTO_DECADES;
  const below = positive.filter((c) => c.low < floor).map((c) => ({ name: c.name, low: c.low }));
  if (!below.length && !clip) return { range: null, floor: null, below: [] };
  const low = Math.max(floor, Math.min(...positive.map((c) => c.low)));
  return { range: [Math.log10(low) - 0.2, Math.log10(top) + 0.2], floor, below };
}
