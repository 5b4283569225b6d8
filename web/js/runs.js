// The runs table: live progress, sort, filter, edit (name, tags, notes), clone, cancel, delete, export.

import { api } from "./api.js";
import { el, fmt, schemeKey, schemeShort, schemeTiny, timeText, toast } from "./ui.js";
import { store, on, setState, upsert, forget, isActive, weightsText, axesText } from "./store.js";
import { cloneIntoForm } from "./launch.js";
import { measuredBadge } from "./measured.js";

// label: the header in words; wire: the field of the run (GET /api/runs) shown on hover with what it means
const COLUMNS = [
  { key: "id", label: "#", wire: "id", title: "run number", get: (r) => r.id, num: true },
  { key: "name", label: "Name", wire: "name", title: "name and tags", get: (r) => r.name.toLowerCase() },
  { key: "scheme", label: "Scheme", wire: "scheme", title: "mode · internal models · error path", get: (r) => schemeKey(r.scheme) },
  { key: "weights", label: "Weights q1/q2/r", wire: "spec.weights", title: "LQR weights (observer weights listed when not 1)", get: (r) => weightsText(r) },
  { key: "axes", label: "Axes", wire: "spec.axes", title: "the axes the run simulated", get: (r) => axesText(r) },
  { key: "status", label: "Status", wire: "status, progress", title: "state and trials done", get: (r) => r.status },
  { key: "final_mse", label: "Final MSE (m²)", wire: "summary.final_mse", title: "MSE of the last trial over the run's axes", get: (r) => r.summary?.final_mse, num: true },
  { key: "min_mse", label: "Min MSE (m²)", wire: "summary.min_mse", title: "lowest MSE of any trial", get: (r) => r.summary?.min_mse, num: true },
  { key: "mean_effort", label: "Effort (mean u²)", wire: "summary.mean_effort", title: "control effort: mean u² over all trials", get: (r) => r.summary?.mean_effort, num: true },
  { key: "created_at", label: "Created", wire: "created_at", title: "date and time of the launch", get: (r) => r.created_at },
];

const ui = { sort: "created_at", desc: true, scheme: "", tag: "", status: "" };
const rows = new Map(); // id -> {tr, sig}
let tbody, tagSelect, summary;

export function buildRuns() {
  const view = document.getElementById("view-runs");
  const schemeSelect = el("select", { id: "filter-scheme", onchange: (e) => { ui.scheme = e.target.value; render(); } },
    el("option", { value: "" }, "all schemes"),
    el("option", { value: "mode:ilc" }, "all ILC"),
    el("option", { value: "mode:rc" }, "all RC"),
    ...store.catalog.variants.map((v) => el("option", { value: v.key }, `${v.key} (Fig. ${v.figure})`)));
  tagSelect = el("select", { id: "filter-tag", onchange: (e) => { ui.tag = e.target.value; render(); } });
  const statusSelect = el("select", { id: "filter-status", onchange: (e) => { ui.status = e.target.value; render(); } },
    el("option", { value: "" }, "any status"),
    ...["queued", "running", "done", "failed", "cancelled"].map((s) => el("option", { value: s }, s)));
  summary = el("span.summary", { "aria-live": "polite" });
  const search = el("input", { type: "search", id: "runs-search", value: store.search, placeholder: "name, tags, notes",
    "aria-label": "search the runs by name, tags and notes", oninput: (e) => setState({ search: e.target.value }) });
  on("state", () => { if (search.value !== store.search) search.value = store.search; });
  const toolbar = el("div.toolbar", {},
    el("label", {}, "Search ", search),
    el("label", {}, "Scheme ", schemeSelect),
    el("label", {}, "Tag ", tagSelect),
    el("label", {}, "Status ", statusSelect),
    summary,
    el("span.spacer"),
    el("button", { type: "button", id: "compare-selected", onclick: () => setState({ view: "compare", preset: "" }) },
      "Compare ticked"),
    el("button", { type: "button", onclick: () => setState({ selected: [] }) }, "Untick all"),
    columnChooser());
  const head = el("tr", {}, el("th.sel", { scope: "col" }, el("span.sr", {}, "Compare")),
    ...COLUMNS.map((c) => el("th", { scope: "col", class: `${c.num ? "num " : ""}col-${c.key}`, "aria-sort": "none",
      title: `${c.wire}: ${c.title}`, dataset: { key: c.key } },
      el("button.sort", { type: "button", onclick: () => sortBy(c.key) }, c.label))),
    el("th", { scope: "col" }, "Actions"));
  tbody = el("tbody");
  view.replaceChildren(toolbar,
    el("div.table-wrap", {}, el("table.runs", { id: "runs-table" }, el("thead", {}, head), tbody)),
    el("p.empty", { id: "runs-empty", hidden: true },
      "No runs yet. Launch one on the left, or press ", el("strong", {}, "Run the paper set"),
      " to run all seven variants of the paper with their default weights."));
  on("runs", render);
  on("state", render);
  on("progress", ({ id }) => updateProgress(id));
  render();
}

function sortBy(key) {
  if (ui.sort === key) ui.desc = !ui.desc;
  else { ui.sort = key; ui.desc = key === "created_at" || key === "id"; }
  render();
}

/** Every word of the search appears in the run's name, tags or notes (case-insensitive). */
function found(run) {
  const words = store.search.toLowerCase().split(/\s+/).filter(Boolean);
  const text = [run.name, ...(run.tags || []), run.notes || ""].join(" ").toLowerCase();
  return words.every((w) => text.includes(w));
}

function matches(run) {
  if (!found(run)) return false;
  if (ui.status && run.status !== ui.status) return false;
  if (ui.tag && !(run.tags || []).includes(ui.tag)) return false;
  if (ui.scheme.startsWith("mode:")) return run.scheme.mode === ui.scheme.slice(5);
  return !ui.scheme || schemeKey(run.scheme) === ui.scheme;
}

function sorted(runs) {
  const col = COLUMNS.find((c) => c.key === ui.sort);
  const sign = ui.desc ? -1 : 1;
  return runs.sort((a, b) => {
    const x = col.get(a), y = col.get(b);
    if (x === y) return b.id - a.id;
    if (x === undefined || x === null) return 1; // missing values last either way
    if (y === undefined || y === null) return -1;
    return (x < y ? -1 : 1) * sign;
  });
}

function renderTags() {
  const tags = [...new Set([...store.runs.values()].flatMap((r) => r.tags || []))].sort();
  const current = tagSelect.value;
  tagSelect.replaceChildren(el("option", { value: "" }, "any tag"), ...tags.map((t) => el("option", { value: t }, t)));
  tagSelect.value = tags.includes(current) ? current : "";
  ui.tag = tagSelect.value;
}

function render() {
  renderTags();
  const all = [...store.runs.values()];
  const shown = sorted(all.filter(matches));
  const keep = new Set();
  for (const run of shown) {
    const sig = JSON.stringify([run, store.selected.includes(run.id)]);
    let entry = rows.get(run.id);
    if (!entry || entry.sig !== sig) {
      const tr = row(run);
      if (entry) entry.tr.replaceWith(tr);
      entry = { tr, sig };
      rows.set(run.id, entry);
    }
    keep.add(run.id);
    tbody.append(entry.tr); // appending an attached row moves it: this orders the table
  }
  for (const [id, entry] of rows) if (!keep.has(id)) { entry.tr.remove(); rows.delete(id); }
  for (const th of document.querySelectorAll("#runs-table th[data-key]")) {
    th.setAttribute("aria-sort", th.dataset.key === ui.sort ? (ui.desc ? "descending" : "ascending") : "none");
  }
  document.getElementById("runs-empty").hidden = all.length > 0;
  const more = store.count > all.length ? ` (newest ${all.length} of ${store.count} loaded)` : "";
  summary.textContent = `${shown.length} of ${all.length} runs shown${more} · ${store.selected.length} ticked`;
  document.getElementById("compare-selected").disabled = store.selected.length === 0;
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

function row(run) {
  const s = run.summary || {};
  const selected = store.selected.includes(run.id);
  const check = el("input", { type: "checkbox", checked: selected, "aria-label": `tick run ${run.id} for comparison`,
    onchange: (e) => toggle(run.id, e.target.checked) });
  const name = el("td.name", {},
    el("button.link", { type: "button", title: run.notes || "open the run detail", onclick: () => openRun(run.id) }, run.name),
    measuredBadge(run), ...(run.tags || []).map((t) => el("span.tag", {}, t)));
  const tr = el("tr", { dataset: { id: run.id }, class: selected ? "selected" : "" },
    el("td.sel", {}, check),
    el("td.num", {}, String(run.id)),
    name,
    el("td.scheme", { title: schemeShort(run.scheme) }, schemeTiny(run.scheme)),
    el("td.mono.weights", {}, ...weightsText(run).split("/").flatMap((w, i) => (i ? ["/", el("wbr"), w] : [w]))),
    el("td.axes", {}, axesText(run)),
    el("td", {}, progressCell(run)),
    el("td.num", {}, fmt(s.final_mse)),
    el("td.num", {}, fmt(s.min_mse)),
    el("td.num", {}, fmt(s.mean_effort)),
    el("td.time", { title: run.created_at }, ...timeText(run.created_at).flatMap((t, i) => (i ? [" ", el("span", {}, t)] : [el("span", {}, t)]))),
    el("td", {}, el("div.actions", {}, actions(run))));
  COLUMNS.forEach((c, i) => tr.children[i + 1].classList.add(`col-${c.key}`));
  return tr;
}

// ---- the column chooser (remembered in this browser) ----

const COLUMNS_KEY = "ilcrc.runs-hidden-columns";
const ALWAYS = new Set(["id", "name"]);

function hiddenColumns() {
  try { return new Set(JSON.parse(localStorage.getItem(COLUMNS_KEY) || "[]")); } catch { return new Set(); }
}

/** Hide the columns in `hidden` (one style rule each) and remember them. */
function showColumns(hidden) {
  const style = document.getElementById("runs-columns-style") || document.head.appendChild(el("style", { id: "runs-columns-style" }));
  style.textContent = [...hidden].map((k) => `#runs-table .col-${k} { display: none; }`).join("\n");
  try { localStorage.setItem(COLUMNS_KEY, JSON.stringify([...hidden])); } catch { /* storage off: not remembered */ }
}

function columnChooser() {
  const hidden = hiddenColumns();
  showColumns(hidden);
  const boxes = COLUMNS.filter((c) => !ALWAYS.has(c.key)).map((c) => el("label.check", {},
    el("input", { type: "checkbox", name: "column", value: c.key, checked: !hidden.has(c.key), onchange: (e) => {
      if (e.target.checked) hidden.delete(c.key); else hidden.add(c.key);
      showColumns(hidden);
    } }), c.label));
  return el("details.menu.columns", { id: "runs-columns" },
    el("summary", { title: "choose the columns of the table (remembered in this browser)" }, "Columns"),
    el("div.menu-items", {}, boxes));
}

function actions(run) {
  const b = (label, title, fn, cls = "") => el(`button.small${cls}`, { type: "button", title, onclick: fn }, label);
  const exp = (format) => el("a", { href: api.exportUrl(run.id, format), download: `run-${run.id}.${format}`,
    title: `download the per-trial metrics as ${format.toUpperCase()}` }, format.toUpperCase());
  const exports = el("details.menu", {}, el("summary", { "aria-label": `export run ${run.id}`, title: "export the per-trial metrics" }, "⤓"),
    el("div.menu-items", {}, exp("csv"), exp("json")));
  return [
    b("Edit", "rename, tag or annotate", () => editRun(run)),
    b("Clone", "copy the settings into the launch panel", () => cloneIntoForm(run)),
    isActive(run) ? b("Cancel", "stop this run", () => cancelRun(run)) : b("Delete", "delete this run", () => deleteRun(run), ".danger"),
    exports,
  ];
}

function toggle(id, on) {
  const selected = store.selected.filter((x) => x !== id);
  if (on) selected.push(id);
  setState({ selected, preset: "" });
}

function openRun(id) {
  setState({ view: "run", runId: id, trial: null });
}

function editRun(run) {
  const dialog = document.getElementById("edit-dialog");
  document.getElementById("edit-title").textContent = `Edit run #${run.id}`;
  document.getElementById("edit-name").value = run.name;
  document.getElementById("edit-tags").value = (run.tags || []).join(", ");
  document.getElementById("edit-notes").value = run.notes || "";
  document.getElementById("edit-error").textContent = "";
  dialog.onclose = async () => {
    if (dialog.returnValue !== "save") return;
    const body = {
      name: document.getElementById("edit-name").value.trim(),
      tags: document.getElementById("edit-tags").value.split(",").map((t) => t.trim()).filter(Boolean),
      notes: document.getElementById("edit-notes").value,
    };
    try {
      upsert(await api.patch(run.id, body));
      toast(`Run #${run.id} saved`);
    } catch (err) {
      toast(`Could not save run #${run.id}: ${err.message}`, "error");
    }
  };
  dialog.returnValue = "";
  dialog.showModal();
}

async function cancelRun(run) {
  try {
    upsert(await api.cancel(run.id));
    toast(`Run #${run.id} cancelled`);
  } catch (err) {
    toast(`Could not cancel run #${run.id}: ${err.message}`, "error");
  }
}

function deleteRun(run) {
  const dialog = document.getElementById("confirm-dialog");
  document.getElementById("confirm-text").textContent =
    `Run #${run.id} "${run.name}" and all its trials will be deleted. This cannot be undone.`;
  dialog.onclose = async () => {
    if (dialog.returnValue !== "ok") return;
    try {
      await api.remove(run.id);
      forget(run.id);
      toast(`Run #${run.id} deleted`);
    } catch (err) {
      toast(`Could not delete run #${run.id}: ${err.message}`, "error");
    }
  };
  dialog.returnValue = "";
  dialog.showModal();
  dialog.querySelector("[data-close]").focus(); // Enter keeps the run: deleting takes a deliberate click
}
