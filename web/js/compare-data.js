// What the compare view's parts share: the ticked runs, their per-trial metrics (loaded once a run is done),
// the series of the chosen axis, and each run's colour and line style.

import { api } from "./api.js";
import { store, isActive } from "./store.js";
import { PRESETS } from "./presets.js";
import { colorOrder, dashOf, runColor } from "./colors.js";
import { designOf, kindStyle, mixesKinds } from "./measured.js";

export const metrics = new Map(); // run id -> metrics body
const loadedWith = new Map(); // run id -> the run's status when its metrics were loaded
const requests = new Map(); // run id -> number of the latest metrics request (older answers are dropped)

/** Load a run's metrics (a deleted run's are dropped: it leaves the comparison). */
export async function load(id) {
  const status = store.runs.get(id)?.status;
  const n = (requests.get(id) || 0) + 1;
  requests.set(id, n);
  let body = null;
  try { body = await api.metrics(id); } catch { /* deleted */ }
  if (requests.get(id) !== n) return;
  if (body) { metrics.set(id, body); loadedWith.set(id, status); } else metrics.delete(id);
}

/** Metrics are stale while the run is active, and once more after it finished. */
export const stale = (id) => !metrics.has(id) || isActive(store.runs.get(id)) || loadedWith.get(id) !== store.runs.get(id)?.status;

export const selectedRuns = () => store.selected.map((id) => store.runs.get(id)).filter(Boolean);
export const grouped = () => store.group === "condition";
/** The distinct conditions of `runs`, in the order they first appear. */
export const conditionsOf = (runs) => [...new Set(runs.map((r) => r.condition))];
/** A curve's or chip's name: "#id name", and "(measured)" or "(simulated)" when the ticked runs mix the two. */
export const runLabel = (run) => `#${run.id} ${run.name}${mixesKinds(selectedRuns()) ? ` (${kindStyle(run).kind})` : ""}`;
export const axisText = () => (store.axis === "all" ? "all axes" : `axis ${store.axis.toUpperCase()}`);

/** A run's series `what` ("mse", "effort") on the chosen axis, or null. */
export function series(m, what) {
  if (!m) return null;
  if (store.axis === "all") return m[what];
  return m.axes?.[store.axis]?.[what] ?? null;
}

/** The SSE series that stands in for a run's overall MSE curve until its metrics are stored. */
export const liveOf = (run) => (store.axis === "all" && !metrics.get(run.id)?.mse?.length ? store.live[run.id] : undefined);

/** The run's colour (the same in every view: colors.js) and its line style in this view; measured runs beside
 * simulated ones take their design run's colour, dotted (measured.js kindStyle). */
export function styleOf(run) {
  const runs = selectedRuns();
  if (mixesKinds(runs)) {
    return { color: runColor(store.runs.get(designOf(run)) || run, colorOrder(store.catalog)), dash: kindStyle(run, runs).dash };
  }
  const p = PRESETS[store.preset];
  return {
    color: runColor(run, colorOrder(store.catalog)),
    dash: dashOf(run, { dim: p?.dim, values: p?.dim ? Object.keys(p.values) : [], grouped: grouped(),
      conditions: conditionsOf(selectedRuns()) }),
  };
}
