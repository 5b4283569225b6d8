// Shared state: the view state mirrored in the URL (url.js), the runs this page knows (a cache by id), the runs
// table's list (the server pages, filters and sorts it: runs-query.js), every tag and condition (facets), and
// live progress from the SSE streams.

import { api } from "./api.js";
import { fmtExact, schemeKey } from "./ui.js";
import { learningText } from "./format.js";
import { defaultObserver, defaultWeights, familyDefaults } from "./schemes.js";
import { DEFAULTS, DEFAULT_SORT, isNewEntry, parseState, stateQuery } from "./url.js";
import { PAGE, isFiltered, listParams, queryKey } from "./runs-query.js";

const FINAL = new Set(["done", "failed", "cancelled"]);
const MAX_STREAMS = 4; // browsers allow ~6 connections per host; keep some for plain requests
const MAX_IDS = 500; // GET /api/runs?ids= takes this many at a time
const POLL_MS = 1500; // while a run this page knows is active
const IDLE_MS = 5000; // otherwise

export const store = {
  catalog: null,
  health: null,
  /** Every run this page has seen, by id (the list's pages, the ticked runs, presets, launches). */
  runs: new Map(),
  /** The runs table's query as loaded: its runs' ids in order, how many match, and the query they are of. */
  list: { ids: [], count: 0, key: "", loading: false },
  /** Every run counted, and every tag and condition (GET /api/runs/facets). */
  facets: { total: 0, tags: [], conditions: [] },
  ...structuredClone(DEFAULTS),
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

/** The run's spec with what it left out filled from the catalog's defaults (the weights by scheme, a classical
 * family's learning parameters). */
export function effectiveSpec(run) {
  const key = schemeKey(run.scheme);
  const d = store.catalog?.defaults || {};
  const spec = run.spec || {};
  return {
    ...spec,
    ...(run.scheme.family ? { learning: { ...familyDefaults(run.scheme.family), ...spec.learning } } : {}),
    trials: spec.trials ?? d.trials,
    weights: spec.weights ?? defaultWeights(key),
    observer: { ...defaultObserver(key), ...spec.observer },
    noise: { ...d.noise, ...spec.noise },
    true_plant: { ...d.true_plant, ...spec.true_plant },
  };
}

/** "0.1/0.01/1" (q1/q2/r), observer weights too unless 1; a classical family's learning parameters instead. */
export function weightsText(run) {
  const { weights: w = {}, observer: o = {}, learning } = effectiveSpec(run);
  if (run.scheme.family) return learningText(learning);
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
  Object.assign(store, parseState(location.search));
  writeUrl(); // the entry as read, in full: the first one carries its view before a click can push the next
}

function writeUrl(push = false) {
  const url = `${location.pathname}?${stateQuery(store)}`;
  if (url === location.pathname + location.search) return;
  if (push) history.pushState(null, "", url);
  else history.replaceState(null, "", url);
}

export function setState(patch) {
  const push = isNewEntry(store, patch);
  Object.assign(store, patch);
  writeUrl(push);
  emit("state", patch);
}

// Back and Forward: the URL of the entry is the state to show
window.addEventListener("popstate", () => {
  const state = parseState(location.search);
  Object.assign(store, state);
  emit("state", state);
});

// ---- the runs this page knows ----

/** Keep `run`; SSE may be ahead of the list, so an active run keeps the larger progress. */
function keep(run) {
  const old = store.runs.get(run.id);
  if (old && isActive(run) && old.progress && old.progress.trial > run.progress.trial) run.progress = old.progress;
  store.runs.set(run.id, run);
  if (run.status === "running") watch(run.id);
}

/** The runs of `ids` that this page does not know yet, fetched (however old; an id that is gone stays unknown). */
export async function resolve(ids) {
  const unknown = [...new Set(ids)].filter((id) => !store.runs.has(id));
  for (let i = 0; i < unknown.length; i += MAX_IDS) {
    const chunk = unknown.slice(i, i + MAX_IDS);
    const page = await api.runs({ ids: chunk.join(","), limit: MAX_IDS });
    page.data.forEach(keep);
    if (page.data.length) emit("runs", page.data.map((r) => r.id));
  }
  schedulePoll();
}

/** Keep the runs of a server answer (a preset's set, a study's runs) and say so. */
export function keepAll(runs) {
  runs.forEach(keep);
  emit("runs", runs.map((r) => r.id));
  schedulePoll();
}

// ---- the runs table's list ----

let listRequest = 0;

/** Load the table's query afresh (its first page), or `more`: its next page. An answer to an older query is
 * dropped. */
export async function refreshList({ more = false } = {}) {
  const variants = store.catalog?.variants || [];
  const key = queryKey(store);
  const offset = more && key === store.list.key ? store.list.ids.length : 0;
  const n = ++listRequest;
  store.list.loading = true;
  emit("loading");
  let page;
  try {
    page = await api.runs(listParams(store, variants, offset));
  } finally {
    if (n === listRequest) store.list.loading = false;
  }
  if (n !== listRequest) return;
  page.data.forEach(keep);
  const ids = page.data.map((r) => r.id);
  store.list = { ids: offset ? [...store.list.ids, ...ids.filter((id) => !store.list.ids.includes(id))] : ids,
    count: page.count, key, loading: false };
  emit("list");
  if (!offset) refreshFacets();
  schedulePoll();
}

export async function refreshFacets() {
  try { store.facets = await api.facets(); } catch { return; } // the menus keep what they had
  emit("facets");
}

/** A run launched, edited or finished in this page. */
export function upsert(run) {
  const old = store.runs.get(run.id);
  const isNew = !old;
  keep(run);
  if (old && JSON.stringify(old.tags) !== JSON.stringify(run.tags)) refreshFacets();
  if (isNew && !store.list.ids.includes(run.id)) {
    if (!isFiltered(store) && store.sort === DEFAULT_SORT) {
      store.list.ids.unshift(run.id);
      store.list.count += 1;
      emit("list");
    } else {
      refreshList().catch(() => {});
    }
    refreshFacets();
  } else {
    emit("runs", [run.id]);
  }
  emit("run", run.id);
  schedulePoll();
}

export function forget(id) {
  store.runs.delete(id);
  delete store.live[id];
  if (store.list.ids.includes(id)) {
    store.list.ids = store.list.ids.filter((x) => x !== id);
    store.list.count -= 1;
  }
  unwatch(id);
  setState({ selected: store.selected.filter((x) => x !== id) });
  emit("list");
  refreshFacets();
}

// ---- polling: the active runs, and the runs made elsewhere ----

let pollTimer = null;
let pollDelay = 0;
/** The next poll: in POLL_MS while a run this page knows is active, else in IDLE_MS (runs launched by a script,
 * the rig bridge or a colleague still appear); a hidden tab skips its polls and polls as it is shown again. */
function schedulePoll(delay = [...store.runs.values()].some(isActive) ? POLL_MS : IDLE_MS) {
  if (pollTimer && pollDelay <= delay) return;
  clearTimeout(pollTimer);
  pollDelay = delay;
  pollTimer = setTimeout(async () => {
    pollTimer = null;
    if (!document.hidden) {
      try { await poll(); } catch { /* the next poll retries */ }
    }
    schedulePoll();
  }, delay);
}
document.addEventListener("visibilitychange", () => { if (!document.hidden && store.list.key) schedulePoll(0); });

/** The active runs afresh, and the head of the list. */
async function poll() {
  const active = [...store.runs.values()].filter(isActive).map((r) => r.id).slice(0, MAX_IDS);
  if (active.length) {
    const page = await api.runs({ ids: active.join(","), limit: MAX_IDS });
    page.data.forEach(keep);
    emit("runs", page.data.map((r) => r.id));
  }
  await refreshHead();
}

/** The list's first page afresh, merged before the pages loaded (a sweep's new runs, launches elsewhere);
 * the pages loaded stay. */
export async function refreshHead() {
  const key = queryKey(store);
  if (key !== store.list.key) return;
  const head = await api.runs(listParams(store, store.catalog?.variants || [], 0, PAGE));
  if (key !== store.list.key) return;
  head.data.forEach(keep);
  const ids = head.data.map((r) => r.id);
  const changed = head.count !== store.list.count || ids.some((id, i) => store.list.ids[i] !== id);
  if (changed) {
    store.list.ids = [...ids, ...store.list.ids.filter((id) => !ids.includes(id))].slice(0, Math.max(head.count, ids.length));
    store.list.count = head.count;
    emit("list");
    refreshFacets();
  } else {
    emit("runs", ids);
  }
  schedulePoll();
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
