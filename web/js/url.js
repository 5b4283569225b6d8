// The view state in the URL: which view, the ticked runs, the compare view's settings, the runs table's query.
// Pure functions (no DOM): store.js reads and writes location with them; unit-tested under node --test.

export const VIEWS = ["runs", "compare", "run", "sweeps", "tunings"];
export const STATUSES = ["queued", "running", "done", "failed", "cancelled"];
export const ORIGINS = ["single", "sweep", "tuning", "study"];
/** The runs table's server-side sort keys (GET /api/runs `sort`; "-" for descending). */
export const SORTS = ["id", "created_at", "name", "status", "scheme", "condition", "final_mse", "min_mse", "mean_effort"];
export const DEFAULT_SORT = "-created_at";
/** "Clip below" on the log MSE axis: "" is automatic (curves.js AUTO_DECADES), "none" shows every decade. */
export const CLIPS = ["", "none", "1e-6", "1e-9", "1e-12", "1e-15"];

/** Every key of the state and its default. */
export const DEFAULTS = {
  view: "runs", selected: [], axis: "all", scale: "log", preset: "", runId: null, trial: null, sweepId: null,
  tuningId: null, smooth: 0, target: 0, group: "", clip: "", play: true,
  search: "", tag: "", scheme: "", status: "", condition: "", origin: "", sort: DEFAULT_SORT,
};

const positive = (text) => (Number(text) > 0 && Number.isInteger(Number(text)) ? Number(text) : null);
const oneOf = (text, allowed, fallback) => (allowed.includes(text) ? text : fallback);
const isSort = (text) => SORTS.includes((text || "").replace(/^-/, ""));

/** The state a query string ("?view=compare&runs=2,3") holds; whatever is missing or malformed is its default. */
export function parseState(search) {
  const q = new URLSearchParams(search);
  const get = (k) => q.get(k) || "";
  return {
    view: oneOf(get("view"), VIEWS, "runs"),
    selected: [...new Set(get("runs").split(",").map(positive).filter(Boolean))],
    axis: oneOf(get("axis"), ["all", "x", "y", "z"], "all"),
    scale: get("scale") === "linear" ? "linear" : "log",
    preset: get("preset"),
    runId: positive(get("run")),
    trial: positive(get("trial")),
    sweepId: positive(get("sweep")),
    tuningId: positive(get("tuning")),
    smooth: [0.6, 0.9].includes(Number(get("smooth"))) ? Number(get("smooth")) : 0,
    target: Number(get("target")) > 0 && Number(get("target")) < 1 ? Number(get("target")) : 0,
    group: get("group") === "condition" ? "condition" : "",
    clip: oneOf(get("clip"), CLIPS, ""),
    play: get("play") !== "0", // false: the run detail's 3D view starts paused (web/viewer.js reads it from the URL)
    search: get("q"),
    tag: get("tag"),
    scheme: get("scheme"),
    status: oneOf(get("status"), STATUSES, ""),
    condition: get("condition"),
    origin: oneOf(get("origin"), ORIGINS, ""),
    sort: isSort(get("sort")) ? get("sort") : DEFAULT_SORT,
  };
}

/** The query string of a state (without "?"): the view always, anything else only when off its default. */
export function stateQuery(state) {
  const q = new URLSearchParams();
  q.set("view", state.view);
  const put = (key, value, fallback = DEFAULTS[key]) => { if (value !== fallback && value !== null && value !== "") q.set(key, value); };
  if (state.selected.length) q.set("runs", state.selected.join(","));
  put("axis", state.axis, "all");
  put("scale", state.scale, "log");
  put("preset", state.preset, "");
  put("run", state.runId, null);
  put("trial", state.trial, null);
  put("sweep", state.sweepId, null);
  put("tuning", state.tuningId, null);
  put("q", state.search, "");
  for (const key of ["tag", "scheme", "status", "condition", "origin", "sort", "smooth", "target", "group", "clip"]) put(key, state[key]);
  if (state.play === false) q.set("play", "0");
  return q.toString().replace(/%2C/g, ",");
}

/** Whether `patch` opens another view (or another run's detail): a new history entry, so that Back returns to
 * the previous view; anything else (ticks, the compare settings, the runs query) replaces the current one. */
export function isNewEntry(state, patch) {
  return ("view" in patch && patch.view !== state.view)
    || ("runId" in patch && patch.runId !== state.runId && (patch.view ?? state.view) === "run");
}
