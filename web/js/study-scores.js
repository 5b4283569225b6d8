// How the Sweeps and Tunings tabs read a study's points: each point's kind, the cells of a heat map, the
// Pareto front, and a point written into a spec. Pure functions (no DOM), unit-tested under node --test.

/** A sweep point's kind: done and fine, a failed design, a diverged (or unstable) run, or not finished. */
export function pointKind(p) {
  if (p.status === "failed") return "failed";
  if (p.status === "done") return p.diverged || p.stable === false ? "diverged" : "ok";
  return "open";
}

/** A tuning evaluation's kind: told complete and feasible, complete but outside a constraint, failed, or open. */
export function evaluationKind(e) {
  if (e.state === null) return "open";
  if (e.state === "fail") return "failed";
  return e.feasible ? "ok" : "infeasible";
}

/** One point per cell (fx, fy) of a heat map: over the other fields, a finished point before an unfinished
 * one and, among finished ones, the lowest `value(p)`. */
export function heatCells(points, fx, fy, value) {
  const cells = new Map();
  for (const p of points) {
    const key = JSON.stringify([p.params[fx], p.params[fy]]);
    const old = cells.get(key);
    if (!old || pointKind(p) === "ok" && (pointKind(old) !== "ok" || value(p) < value(old))) cells.set(key, p);
  }
  return cells;
}

/** The Pareto front of (effort, MSE), both to be small: the points no other point beats on both. */
export function pareto(points) {
  const sorted = [...points].sort((a, b) => a.mean_effort - b.mean_effort || a.final_mse - b.final_mse);
  const front = [];
  for (const p of sorted) if (!front.length || p.final_mse < front.at(-1).final_mse) front.push(p);
  return front;
}

/** `spec` with `value` written at the dotted `path` (objects created on the way), as the service's
 * `studies.space.apply` writes a point into the base spec. */
export function setPath(spec, path, value) {
  const parts = path.split(".");
  let node = spec;
  for (const key of parts.slice(0, -1)) node = node[key] ??= {};
  node[parts.at(-1)] = value;
  return spec;
}

/** Below this relative spread a study's values are flat: what the points change is within the run's noise. */
export const FLAT = 0.05;

/** The relative spread (max − min) / min of the finite positive `values`, with their `lo` and `hi`; null with
 * fewer than two. */
export function spread(values) {
  const vs = values.filter((v) => typeof v === "number" && Number.isFinite(v) && v > 0);
  if (vs.length < 2) return null;
  const lo = Math.min(...vs), hi = Math.max(...vs);
  return { lo, hi, relative: (hi - lo) / lo };
}

/** A relative spread as a percentage at two significant digits: "0.9 %", "12 %", "3400 %". */
export const percentText = (relative) => `${Number((relative * 100).toPrecision(2))} %`;

/** "flat: all N points within X %" when the spread is below FLAT, else "". */
export const flatText = (s, noun = "points") =>
  (s && s.relative < FLAT ? `flat: all ${noun} within ${percentText(s.relative)} of the best` : "");

/** A field's range as a study's request gives it: a list of values, or {log | linear: [lo, hi]}. */
export function rangeOf(request) {
  if (Array.isArray(request)) {
    const nums = request.filter((v) => typeof v === "number");
    return nums.length ? { lo: Math.min(...nums), hi: Math.max(...nums), log: false, values: new Set(nums).size } : null;
  }
  const [lo, hi] = request.log ?? request.linear ?? [];
  return typeof lo === "number" ? { lo, hi, log: Boolean(request.log), values: request.points ?? Infinity } : null;
}

/** How close to an end of its range a point counts as on it (a share of the range, in log10 where log). */
export const EDGE = 0.02;

/** The fields where `params` (a best point) sits on an end of its range in `ranges` ({field: rangeOf(...)}):
 * [{field, end: "low" | "high", value}]. A field of fewer than three values has no inside, so no edge. */
export function edges(params, ranges) {
  const out = [];
  for (const [field, r] of Object.entries(ranges)) {
    const v = params[field];
    if (!r || typeof v !== "number" || r.values < 3 || !(r.hi > r.lo)) continue;
    const t = r.log && v > 0 && r.lo > 0 ? Math.log10(v / r.lo) / Math.log10(r.hi / r.lo) : (v - r.lo) / (r.hi - r.lo);
    if (t <= EDGE) out.push({ field, end: "low", value: v });
    else if (t >= 1 - EDGE) out.push({ field, end: "high", value: v });
  }
  return out;
}

/** "best point on the space's edge: q1 at the top of its range (1000), ...: widen the range", or "". */
export function edgeText(found, fmtValue = String) {
  if (!found.length) return "";
  const where = found.map((e) => `${e.field} at the ${e.end === "high" ? "top" : "bottom"} of its range (${fmtValue(e.value)})`);
  return `best point on the space's edge: ${where.join(", ")}; the optimum may lie outside, widen the range`;
}

/** A Plotly axis type for `values`: "log" when they are all positive and span two decades or more. */
export function axisType(values) {
  const s = spread(values);
  return s && values.every((v) => v === null || v > 0) && s.hi / s.lo >= 100 ? "log" : "linear";
}
