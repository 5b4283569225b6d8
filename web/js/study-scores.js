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
