// The runs table: the server searches, filters, sorts and pages the runs (store.js refreshList, the query in
// the URL); live progress; ticks for Compare (a tick redraws its row only; shift-click ticks a range, the
// header box every run shown); edit (name, tags, notes), clone, cancel, delete and export per run
// (run-actions.js); the columns shown (runs-columns.js).

import { el, fmt, schemeShort, schemeTiny, timeText } from "./ui.js";
import { countText, rankDigits } from "./format.js";
import { store, on, setState, isActive, weightsText, axesText, refreshHead, refreshList } from "./store.js";
import { PAGE, emptyText, isFiltered, queryKey, summaryText } from "./runs-query.js";
import { DEFAULT_SORT, ORIGINS, STATUSES } from "./url.js";
import { actions } from "./run-actions.js";
import { columnChooser } from "./runs-columns.js";
import { measuredBadge } from "./measured-badge.js";

// label: the header in words; wire: the field of the run (GET /api/runs) shown on hover with what it means;
// sort: the server's sort key (none: not sortable, the value lives in the spec)
const COLUMNS = [
  { key: "id", label: "#", wire: "id", title: "run number", sort: "id", num: true },
  { key: "name", label: "Name", wire: "name", title: "name and tags", sort: "name" },
  { key: "scheme", label: "Scheme", wire: "scheme, condition", title: "mode · internal models · error path, and under it the condition (rig effects, true plant, noise) when the run met more than the design model", sort: "scheme", also: { sort: "condition", label: "condition" } },
  { key: "weights", label: "Weights q1/q2/r", wire: "spec.weights", title: "LQR weights (observer weights listed when not 1); not sortable" },
  { key: "axes", label: "Axes", wire: "spec.axes", title: "the axes the run simulated; not sortable" },
  { key: "status", label: "Status", wire: "status, progress", title: "state and trials done", sort: "status" },
  { key: "final_mse", label: "Final MSE (m²)", wire: "summary.final_mse", title: "MSE of the last trial over the run's axes, with the digits that rank the runs shown (the full value on hover)", sort: "final_mse", num: true },
  { key: "min_mse", label: "Min MSE (m²)", wire: "summary.min_mse", title: "lowest MSE of any trial", sort: "min_mse", num: true },
  { key: "mean_effort", label: "Effort (mean u²)", wire: "summary.mean_effort", title: "control effort: mean u² over all trials", sort: "mean_effort", num: true },
  { key: "created_at", label: "Created", wire: "created_at", title: "date and time of the launch", sort: "created_at" },
];
const DESCENDING_FIRST = new Set(["id", "created_at"]);
const DESIGN_MODEL = "design model";
const SEARCH_MS = 250;

const QUERY_KEYS = ["search", "tag", "scheme", "status", "condition", "origin", "sort"];
const rows = new Map(); // id -> {tr, sig}
let tbody, menus, summary, more, empty, allBox, search, digits = { final_mse: 3, min_mse: 3 };
let ticked = new Set(); // the selection the rows show
let lastTicked = null; // the row a shift-click ranges from

/** Reported to tests and the bench: when the first page of rows was drawn (performance.now(), ms). */
window.ilcrcRuns = { firstRowsAt: 0 };

export function buildRuns() {
  const view = document.getElementById("view-runs");
  menus = {
    scheme: el("select", { id: "filter-scheme", onchange: (e) => setState({ scheme: e.target.value }) }),
    tag: el("select", { id: "filter-tag", onchange: (e) => setState({ tag: e.target.value }) }),
    condition: el("select", { id: "filter-condition", onchange: (e) => setState({ condition: e.target.value }) }),
    origin: el("select", { id: "filter-origin", onchange: (e) => setState({ origin: e.target.value }) },
      el("option", { value: "" }, "any origin"),
      ...ORIGINS.map((o) => el("option", { value: o }, { single: "launched on its own", sweep: "made by a sweep",
        tuning: "made by a tuning", study: "made by a sweep or tuning" }[o]))),
    status: el("select", { id: "filter-status", onchange: (e) => setState({ status: e.target.value }) },
      el("option", { value: "" }, "any status"), ...STATUSES.map((s) => el("option", { value: s }, s))),
  };
  summary = el("span.summary", { id: "runs-summary", "aria-live": "polite" });
  let typing = null;
  search = el("input", { type: "search", id: "runs-search", value: store.search, placeholder: "name, tags, notes, #id",
    "aria-label": "search the runs by name, tags and notes",
    oninput: (e) => { clearTimeout(typing); typing = setTimeout(() => setState({ search: e.target.value.trim() }), SEARCH_MS); } });
  const toolbar = el("div.toolbar", {},
    el("label", {}, "Search ", search),
    el("label", {}, "Scheme ", menus.scheme),
    el("label", {}, "Tag ", menus.tag),
    el("label", {}, "Condition ", menus.condition),
    el("label", {}, "Origin ", menus.origin),
    el("label", {}, "Status ", menus.status),
    el("span.spacer"),
    el("button", { type: "button", id: "compare-selected", onclick: () => setState({ view: "compare", preset: "" }) },
      "Compare ticked"),
    el("button", { type: "button", id: "untick-all", onclick: () => setState({ selected: [] }) }, "Untick all"),
    columnChooser(COLUMNS));
  allBox = el("input", { type: "checkbox", id: "tick-shown", "aria-label": "tick every run shown", onclick: tickShown });
  const head = el("tr", {}, el("th.sel", { scope: "col", title: "tick every run shown (shift-click a row's box: a range)" }, allBox),
    ...COLUMNS.map((c) => el("th", { scope: "col", class: `${c.num ? "num " : ""}col-${c.key}`, "aria-sort": "none",
      title: `${c.wire}: ${c.title}`, dataset: { key: c.key } },
      c.sort ? el("button.sort", { type: "button", dataset: { sort: c.sort }, onclick: () => sortBy(c.sort) }, c.label) : c.label,
      c.also ? [el("br"), el("button.sort.also", { type: "button", dataset: { sort: c.also.sort }, onclick: () => sortBy(c.also.sort) }, c.also.label)] : null)),
    el("th", { scope: "col" }, "Actions"));
  tbody = el("tbody");
  more = el("button", { type: "button", id: "runs-more", onclick: loadMore }, "Load more");
  empty = el("div.empty", { id: "runs-empty", hidden: true });
  view.replaceChildren(toolbar,
    el("p.runs-count", {}, summary, " ", more, " ",
      el("button.link", { type: "button", id: "runs-clear", hidden: true, onclick: clearFilters }, "show every run")),
    el("div.table-wrap", {}, el("table.runs", { id: "runs-table" }, el("thead", {}, head), tbody)),
    empty);
  on("list", renderRows);
  on("loading", () => { view.dataset.loading = String(store.list.loading); });
  on("runs", (ids) => updateRows(ids));
  on("facets", () => { renderMenus(); renderSummary(); });
  on("state", onState);
  on("progress", ({ id }) => updateProgress(id));
  renderMenus();
  renderRows();
}

// ---- the query ----

let listed = ""; // the query key the list was last asked for
function onState(patch) {
  if (search.value.trim() !== store.search && document.activeElement !== search) search.value = store.search;
  if (QUERY_KEYS.some((k) => k in patch) && queryKey(store) !== listed) {
    listed = queryKey(store);
    renderMenus();
    refreshList().catch(() => {});
  }
  if ("selected" in patch) updateTicks();
  if ("view" in patch && store.view === "runs" && store.list.key) refreshHead().catch(() => {}); // runs made meanwhile
}

/** The first list of the page (main.js, once the catalog is in). */
export function loadRuns() {
  listed = queryKey(store);
  return refreshList();
}

function loadMore() {
  more.disabled = true;
  refreshList({ more: true }).catch(() => {}).finally(() => { more.disabled = false; });
}

function sortBy(key) {
  const now = store.sort.replace(/^-/, "");
  const sort = now === key ? (store.sort.startsWith("-") ? key : `-${key}`) : DESCENDING_FIRST.has(key) ? `-${key}` : key;
  setState({ sort });
}

function clearFilters() {
  search.value = "";
  setState({ search: "", tag: "", scheme: "", status: "", condition: "", origin: "", sort: DEFAULT_SORT });
}

const option = (value, text) => el("option", { value }, text);

/** The menus from the catalog and the facets: every tag and condition the store has, with its count; a value in
 * the URL that no run carries stays chosen (the table then says nothing matches). */
function renderMenus() {
  const { catalog, facets } = store;
  const fill = (select, head, options, value) => {
    const values = new Set(options.map(([v]) => v));
    if (value && !values.has(value)) options.push([value, `${value} (no run)`]);
    select.replaceChildren(option("", head), ...options.map(([v, t]) => option(v, t)));
    select.value = value;
  };
  fill(menus.scheme, "all schemes", [["mode:ilc", "all ILC"], ["mode:rc", "all RC"],
    ...catalog.variants.map((v) => [v.key, `${v.key} (Fig. ${v.figure})`]),
    ...(catalog.families || []).map((f) => [`family:${f.family}`, `${f.family} (classical)`])], store.scheme);
  fill(menus.tag, "any tag", facets.tags.map((t) => [t.tag, `${t.tag} (${countText(t.count)})`]), store.tag);
  fill(menus.condition, "any condition", facets.conditions.map((c) => [c.condition, `${c.condition} (${countText(c.count)})`]),
    store.condition);
  menus.origin.value = store.origin;
  menus.status.value = store.status;
}

// ---- rows ----

/** What a row shows, as a string: a row is redrawn only when this changes (progress is filled in place). */
const signature = (run) => JSON.stringify([run.status, run.name, run.tags, run.notes, run.summary, run.error, run.condition,
  run.design_run_id, digits.final_mse, digits.min_mse]);

function rankColumns() {
  const runs = store.list.ids.map((id) => store.runs.get(id)).filter(Boolean);
  digits = Object.fromEntries(["final_mse", "min_mse"].map((k) => [k, rankDigits(runs.map((r) => r.summary?.[k]))]));
}

function renderRows() {
  rankColumns();
  const keep = new Set();
  const fragment = document.createDocumentFragment();
  for (const id of store.list.ids) {
    const run = store.runs.get(id);
    if (!run) continue;
    const entry = rowEntry(run);
    keep.add(id);
    fragment.append(entry.tr); // appending an attached row moves it: this orders the table
  }
  tbody.append(fragment);
  for (const [id, entry] of rows) if (!keep.has(id)) { entry.tr.remove(); rows.delete(id); }
  const sorted = store.sort.replace(/^-/, "");
  for (const th of document.querySelectorAll("#runs-table th[data-key]")) {
    const on = [...th.querySelectorAll("button.sort")].some((b) => b.dataset.sort === sorted);
    th.setAttribute("aria-sort", on ? (store.sort.startsWith("-") ? "descending" : "ascending") : "none");
    for (const b of th.querySelectorAll("button.sort")) b.classList.toggle("on", b.dataset.sort === sorted);
  }
  ticked = new Set(store.selected);
  for (const [id, entry] of rows) showTick(entry.tr, ticked.has(id));
  renderSummary();
  if (store.list.ids.length && !window.ilcrcRuns.firstRowsAt) window.ilcrcRuns.firstRowsAt = performance.now();
}

/** The row of `run`, drawn again if what it shows changed. */
function rowEntry(run) {
  const sig = signature(run);
  let entry = rows.get(run.id);
  if (!entry || entry.sig !== sig) {
    const tr = row(run);
    if (entry) entry.tr.replaceWith(tr);
    entry = { tr, sig };
    rows.set(run.id, entry);
  }
  return entry;
}

/** The rows of `ids` that changed (a poll, a finished run, an edit): those rows alone. */
function updateRows(ids) {
  const before = digits;
  rankColumns();
  if (before.final_mse !== digits.final_mse || before.min_mse !== digits.min_mse) { renderRows(); return; }
  for (const id of ids || []) {
    const run = store.runs.get(id);
    if (run && rows.has(id)) {
      const entry = rowEntry(run);
      showTick(entry.tr, ticked.has(id));
    }
  }
}

function renderSummary() {
  const { ids, count } = store.list;
  const total = store.facets.total || count;
  const said = summaryText({ shown: ids.length, count, total, ticked: store.selected.length, state: store });
  summary.textContent = said.text;
  more.hidden = !said.more;
  more.textContent = `Load ${countText(Math.min(PAGE, count - ids.length))} more`;
  document.getElementById("runs-clear").hidden = !isFiltered(store) || count === total;
  const nothing = emptyText({ count, total, state: store });
  empty.hidden = !nothing || store.list.loading;
  empty.replaceChildren(...(nothing === "none"
    ? ["No runs yet. Launch one on the left, or press ", el("strong", {}, "Run the paper set"),
      " to run all seven variants of the paper with their default weights."]
    : [nothing, " ", el("button.link", { type: "button", onclick: clearFilters }, "Show every run")]));
  document.getElementById("compare-selected").disabled = store.selected.length === 0;
  const shown = ids.filter((id) => rows.has(id));
  const all = shown.length > 0 && shown.every((id) => ticked.has(id));
  allBox.checked = all;
  allBox.indeterminate = !all && shown.some((id) => ticked.has(id));
}

function progressCell(run) {
  const cell = el("div.progress", {}, el("span.status"), el("progress", { "aria-label": `run ${run.id} progress` }), el("span.ptext"));
  fillProgress(cell, run);
  return cell;
}

/** Fills the cell in place: a cell replaced at every SSE event would never show its tooltip. */
function fillProgress(cell, run) {
  const p = run.progress || { trial: 0, trials: run.spec?.trials || 0 };
  const mse = store.live[run.id]?.y.at(-1);
  const [status, bar, text] = cell.children;
  Object.assign(cell.dataset, { status: run.status, trial: p.trial, trials: p.trials, events: store.events[run.id] || 0 });
  cell.title = `trial ${p.trial} of ${p.trials}${mse === undefined ? "" : `, latest MSE ${fmt(mse)}`}`;
  status.className = `status ${run.status}`;
  status.textContent = run.status;
  if (run.error) status.title = run.error; else status.removeAttribute("title");
  bar.max = p.trials || 1;
  bar.value = p.trial;
  text.textContent = `${p.trial}/${p.trials}`;
}

function updateProgress(id) {
  const run = store.runs.get(id);
  const entry = rows.get(id);
  if (run && entry) fillProgress(entry.tr.querySelector(".progress"), run);
}

/** A measured value with the digits that rank the column, the full value on hover; a narrow table may wrap it
 * before its exponent ("9.43532" over "e-5") rather than scroll sideways. */
function numberCell(v, d) {
  const [mantissa, exponent] = fmt(v, d).split("e");
  return el("td.num", { title: typeof v === "number" ? String(v) : null }, mantissa, ...(exponent ? [el("wbr"), `e${exponent}`] : []));
}

function row(run) {
  const s = run.summary || {};
  const check = el("input", { type: "checkbox", "aria-label": `tick run ${run.id} for comparison`,
    onclick: (e) => tick(run.id, e.target.checked, e.shiftKey) });
  const name = el("td.name", {},
    el("button.link", { type: "button", title: run.notes || "open the run detail", onclick: () => openRun(run.id) }, run.name),
    measuredBadge(run), ...(run.tags || []).map((t) => el("span.tag", {}, t)));
  const tr = el("tr", { dataset: { id: run.id } },
    el("td.sel", {}, check),
    el("td.num", {}, String(run.id)),
    name,
    el("td.scheme", { title: `${schemeShort(run.scheme)} · ${run.condition ?? DESIGN_MODEL}` }, schemeTiny(run.scheme),
      run.condition && run.condition !== DESIGN_MODEL ? el("span.condition", {}, run.condition) : null),
    el("td.mono.weights", {}, ...weightsText(run).split("/").flatMap((w, i) => (i ? ["/", el("wbr"), w] : [w]))),
    el("td.axes", {}, axesText(run)),
    el("td", {}, progressCell(run)),
    numberCell(s.final_mse, digits.final_mse),
    numberCell(s.min_mse, digits.min_mse),
    numberCell(s.mean_effort, 3),
    el("td.time", { title: run.created_at }, ...timeText(run.created_at).flatMap((t, i) => (i ? [" ", el("span", {}, t)] : [el("span", {}, t)]))),
    el("td", {}, el("div.actions", {}, actions(run, isActive(run)))));
  COLUMNS.forEach((c, i) => tr.children[i + 1].classList.add(`col-${c.key}`));
  return tr;
}

// ---- ticks: one row each, a range with shift, every run shown from the header ----

function showTick(tr, on) {
  tr.classList.toggle("selected", on);
  tr.querySelector("td.sel input").checked = on;
}

/** The rows whose tick changed (the selection changed here, in Compare, or by Back), and the summary. */
function updateTicks() {
  const now = new Set(store.selected);
  for (const id of new Set([...ticked, ...now])) {
    if (ticked.has(id) !== now.has(id) && rows.has(id)) showTick(rows.get(id).tr, now.has(id));
  }
  ticked = now;
  renderSummary();
}

function tick(id, on, range) {
  const ids = store.list.ids;
  const from = range && lastTicked !== null ? ids.indexOf(lastTicked) : -1;
  const to = ids.indexOf(id);
  const span = from >= 0 && to >= 0 ? ids.slice(Math.min(from, to), Math.max(from, to) + 1) : [id];
  lastTicked = id;
  setTicks(span, on);
}

/** Tick (or untick) `ids`; ticked runs keep their order, new ones follow in the table's order. */
function setTicks(ids, on) {
  const change = new Set(ids);
  const kept = store.selected.filter((x) => !change.has(x));
  setState({ selected: on ? [...kept, ...ids] : kept, preset: "" });
}

function tickShown() {
  const shown = store.list.ids.filter((id) => rows.has(id));
  setTicks(shown, !shown.every((id) => ticked.has(id)));
}

function openRun(id) {
  setState({ view: "run", runId: id, trial: null });
}
