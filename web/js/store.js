// Shared state: the runs the service knows, the selection, the view state mirrored in the URL,
// and live progress from the SSE streams.

import { api } from "./api.js";
import { fmtExact, schemeKey } from "./ui.js";
import { defaultObserver, defaultWeights } from "./schemes.js";

const FINAL = new Set(["done", "failed", "cancelled"]);
const MAX_STREAMS = 4; // browsers allow ~6 connections per host; keep some for plain requests
const LIST_LIMIT = 200;

export const store = {
  catalog: null,
  health: null,
  runs: new Map(),
  count: 0,
  // view state (in the URL)
  view: "runs",
  selected: [],
  axis: "all",
  scale: "log",
  preset: "",
  runId: null,
  trial: null,
  sweepId: null,
  tuningId: null,
  search: "",
  smooth: 0,
  target: 0,
  group: "", // "condition": the compare view groups the runs by condition (condition.js)
  /** SSE progress events received per run id (shown on the progress bar, read by the tests). */
  events: {},
  /** Per run id, the MSE of each trial reported over SSE since this page joined: {x: trials, y: mse}. */
  live: {},
};

const listeners = new Map();
export function on(topic, fn) {
  if (!listeners.has(topic)) listeners.set(topic, new Set());
  listeners.get(topic).add(fn);
}
function emit(topic, payload) {
  for (const fn of listeners.get(topic) || []) fn(payload);
}

export const isActive = (run) => run && !FINAL.has(run.status);

/** The run's spec with what it left out filled from the catalog's defaults (the weights by scheme). */
export function effectiveSpec(run) {
  const key = schemeKey(run.scheme);
  const d = store.catalog?.defaults || {};
  const spec = run.spec || {};
  return {
    ...spec,
    trials: spec.trials ?? d.trials,
    weights: spec.weights ?? defaultWeights(key),
    observer: { ...defaultObserver(key), ...spec.observer },
    noise: { ...d.noise, ...spec.noise },
    true_plant: { ...d.true_plant, ...spec.true_plant },
  };
}

/** "0.1/0.01/1" (q1/q2/r), observer weights too unless 1. */
export function weightsText(run) {
  const { weights: w = {}, observer: o = {} } = effectiveSpec(run);
  const main = ["q1", "q2", "r"].map((k) => (k in w ? fmtExact(w[k]) : "?")).join("/");
  const obs = ["qo1", "qo2", "ro"].filter((k) => k in o && o[k] !== 1).map((k) => ` ${k}=${fmtExact(o[k])}`);
  return main + obs.join("");
}

/** The axes a run simulated, in x, y, z order ("axes" left out: the gantry's three). */
export function axesOf(run) {
  const given = run.spec?.axes ? Object.keys(run.spec.axes) : store.catalog?.defaults.axes || ["x", "y", "z"];
  return ["x", "y", "z"].filter((a) => given.includes(a));
}

export const axesText = (run) => axesOf(run).map((a) => a.toUpperCase()).join(" ");

// ---- URL ----

export function readUrl() {
  const q = new URLSearchParams(location.search);
  store.view = ["runs", "compare", "run", "sweeps", "tunings"].includes(q.get("view")) ? q.get("view") : "runs";
  store.selected = (q.get("runs") || "").split(",").map(Number).filter((n) => n > 0);
  store.axis = ["all", "x", "y", "z"].includes(q.get("axis")) ? q.get("axis") : "all";
  store.scale = q.get("scale") === "linear" ? "linear" : "log";
  store.preset = q.get("preset") || "";
  store.runId = Number(q.get("run")) || null;
  store.trial = Number(q.get("trial")) || null;
  store.sweepId = Number(q.get("sweep")) || null;
  store.tuningId = Number(q.get("tuning")) || null;
  store.search = q.get("q") || "";
  store.smooth = [0.6, 0.9].includes(Number(q.get("smooth"))) ? Number(q.get("smooth")) : 0;
  store.target = Number(q.get("target")) > 0 && Number(q.get("target")) < 1 ? Number(q.get("target")) : 0;
  store.group = q.get("group") === "condition" ? "condition" : "";
  writeUrl(); // the entry as read, in full: the first one carries its view before a click can push the next
}

/** Mirror the view state in the URL. Another view (or another run's detail) is a new history entry, so that
 * Back returns to the previous view; anything else (selection, axis, scale, trial, the runs search, the compare
 * view's smoothing, target and grouping) replaces the current one. */
function writeUrl(push = false) {
  const q = new URLSearchParams();
  q.set("view", store.view);
  if (store.selected.length) q.set("runs", store.selected.join(","));
  if (store.axis !== "all") q.set("axis", store.axis);
  if (store.scale !== "log") q.set("scale", store.scale);
  if (store.preset) q.set("preset", store.preset);
  if (store.runId) q.set("run", store.runId);
  if (store.trial) q.set("trial", store.trial);
  if (store.sweepId) q.set("sweep", store.sweepId);
  if (store.tuningId) q.set("tuning", store.tuningId);
  if (store.search) q.set("q", store.search);
  if (store.smooth) q.set("smooth", store.smooth);
  if (store.target) q.set("target", store.target);
  if (store.group) q.set("group", store.group);
  const url = `${location.pathname}?${q.toString().replace(/%2C/g, ",")}`;
  if (url === location.pathname + location.search) return;
  if (push) history.pushState(null, "", url);
  else history.replaceState(null, "", url);
}

export function setState(patch) {
  const push = ("view" in patch && patch.view !== store.view)
    || ("runId" in patch && patch.runId !== store.runId && (patch.view ?? store.view) === "run");
  Object.assign(store, patch);
  writeUrl(push);
  emit("state", patch);
}

// Back and Forward: the URL of the entry is the state to show
window.addEventListener("popstate", () => {
  readUrl();
  const { view, selected, axis, scale, preset, runId, trial, sweepId, tuningId, search, smooth, target, group } = store;
  emit("state", { view, selected, axis, scale, preset, runId, trial, sweepId, tuningId, search, smooth, target, group });
});

// ---- runs list ----

export async function refreshRuns() {
  const page = await api.runs({ sort: "-created_at", limit: LIST_LIMIT });
  const seen = new Set();
  for (const run of page.data) {
    seen.add(run.id);
    const old = store.runs.get(run.id);
    // SSE may be ahead of the list: keep the larger progress
    if (old && isActive(run) && old.progress && old.progress.trial > run.progress.trial) run.progress = old.progress;
    store.runs.set(run.id, run);
    if (isActive(run) && run.status === "running") watch(run.id);
  }
  for (const id of [...store.runs.keys()]) if (!seen.has(id)) store.runs.delete(id);
  store.count = page.count;
  emit("runs");
  schedulePoll();
}

export function upsert(run) {
  store.runs.set(run.id, run);
  emit("runs");
  emit("run", run.id);
  schedulePoll();
}

export function forget(id) {
  store.runs.delete(id);
  delete store.live[id];
  store.selected = store.selected.filter((x) => x !== id);
  unwatch(id);
  writeUrl();
  emit("runs");
}

let pollTimer = null;
function schedulePoll() {
  if (pollTimer) return;
  const active = [...store.runs.values()].some(isActive);
  if (!active) return;
  pollTimer = setTimeout(async () => {
    pollTimer = null;
    try { await refreshRuns(); } catch { schedulePoll(); }
  }, 1500);
}

// ---- SSE ----

const streams = new Map();

/** Follow a run's event stream; `force` opens it even when MAX_STREAMS are open (a run just launched). */
export function watch(id, force = false) {
  if (streams.has(id) || (!force && streams.size >= MAX_STREAMS)) return;
  const source = new EventSource(api.eventsUrl(id));
  streams.set(id, source);
  source.addEventListener("progress", (ev) => {
    const data = JSON.parse(ev.data);
    store.events[id] = (store.events[id] || 0) + 1;
    const live = (store.live[id] ||= { x: [], y: [] });
    // the catch-up event has no MSE; a reconnected stream may repeat the latest trial
    if (typeof data.mse === "number" && !(live.x.at(-1) >= data.trial)) { live.x.push(data.trial); live.y.push(data.mse); }
    const run = store.runs.get(id);
    if (run) {
      run.progress = { trial: data.trial, trials: data.trials };
      if (run.status === "queued") run.status = "running";
    }
    emit("progress", { id, ...data });
  });
  const finish = async () => {
    unwatch(id);
    try { upsert(await api.run(id)); } catch { /* deleted meanwhile */ }
  };
  for (const name of ["done", "failed", "cancelled"]) source.addEventListener(name, finish);
  source.onerror = () => { if (source.readyState === EventSource.CLOSED) unwatch(id); };
}

function unwatch(id) {
  const s = streams.get(id);
  if (s) { s.close(); streams.delete(id); }
}
