// What the Sweeps and Tunings tabs share (docs/api.md, /api/sweeps and /api/tunings): the variant selector,
// the rows of fields to sweep or search, a form's error line, the list of studies with cancel and delete, the
// tab's loop (list, one study, polled while it runs and its tab is shown), and opening a point's run.

import { fieldErrors } from "./api.js";
import { el, fmtExact, toast } from "./ui.js";
import { store, on, setState } from "./store.js";
import { labConditions, labText } from "./schemes.js";

export const FIELDS = ["weights.q1", "weights.q2", "weights.r", "observer.qo1", "observer.qo2", "observer.ro",
  "true_plant.gain", "true_plant.pole_scale", "noise.std", "trials"];
/** The lab conditions of GET /api/schemes as a study's condition, and the check box's text. */
export const labCondition = () => labConditions();
export const labCheckText = () => `also under lab conditions (${labText()}); score the worst case`;
const POLL_MS = 1000;

/** The variants of the catalog as a select; `.variant()` is the chosen one. */
export function variantSelect(id) {
  const variants = store.catalog.variants;
  const select = el("select", { id, "aria-label": "Variant" },
    ...variants.map((v) => el("option", { value: v.key }, `${v.key} (${v.figure ? `Fig. ${v.figure}` : v.section})`)));
  select.variant = () => variants.find((v) => v.key === select.value);
  return select;
}

/** A row of the fields table: the field, its range, the number of points (`points`: a sweep's grid), log spacing. */
export function fieldRow([path, lo, hi, n], { points = true } = {}) {
  const select = el("select", { "aria-label": "field" }, el("option", { value: "" }, "—"),
    ...FIELDS.map((p) => el("option", { value: p, selected: p === path }, p)));
  const num = (value, label, attrs = {}) => el("input", { type: "number", step: "any", value, "aria-label": label, ...attrs });
  const r = { path: select, lo: num(lo, "from"), hi: num(hi, "to"),
    n: points ? num(n, "points", { min: 1, max: 1000, step: 1 }) : null,
    log: el("input", { type: "checkbox", checked: true, "aria-label": "log spacing" }) };
  r.row = el("tr", {}, el("td", {}, r.path), el("td", {}, r.lo), el("td", {}, r.hi), r.n && el("td", {}, r.n),
    el("td", {}, r.log));
  return r;
}

/** The table of field rows, with their heads. */
export function fieldsTable(rows, { points = true } = {}) {
  const heads = ["field", "from", "to", ...(points ? ["points"] : []), "log"];
  return el("table.sweep-fields", {}, el("thead", {}, el("tr", {}, ...heads.map((h) => el("th", {}, h)))),
    el("tbody", {}, ...rows.map((r) => r.row)));
}

/** The rows with a field chosen, as `{path: {log | linear: [lo, hi], points?}}`. */
export function readFields(rows) {
  const out = {};
  for (const r of rows) {
    if (!r.path.value) continue;
    out[r.path.value] = { [r.log.checked ? "log" : "linear"]: [Number(r.lo.value), Number(r.hi.value)],
      ...(r.n ? { points: Number(r.n.value) } : {}) };
  }
  return out;
}

/** A refused submission as one line, each 422 message after its field. */
export const errorText = (err) =>
  fieldErrors(err.detail).map(({ field, msg }) => (field ? `${field}: ${msg}` : msg)).join("; ");

export const paramText = (p) => Object.entries(p.params).map(([k, v]) => `${k} = ${fmtExact(v)}`).join("<br>");

export function openRun(id) {
  if (id) setState({ view: "run", runId: id, trial: null });
}

/** Clicking a point of the plot opens the run in its customdata. */
export function clickable(div) {
  if (div.dataset.wired) return;
  div.dataset.wired = "1";
  div.on("plotly_click", (ev) => {
    const id = ev.points[0]?.customdata;
    if (id) openRun(id);
  });
}

/** A tab of studies of one kind. `noun` "sweep", `key` the store's id of the one shown, `api` {list, get,
 * cancel, remove}, `unit` the progress column's head, `removal(study)` what a delete takes with it, `draw(study)`
 * shows the one loaded. The list and the study are polled while it runs and the tab is shown. */
export function studyTab({ view, noun, key, api, unit, removal, list, detail, draw }) {
  let timer = null;
  const stop = () => { clearTimeout(timer); timer = null; };
  const title = noun[0].toUpperCase() + noun.slice(1);

  async function show() {
    stop();
    let page;
    try { page = await api.list(); } catch (err) { toast(`Could not load the ${noun}s: ${err.message}`, "error"); return; }
    renderList(page);
    const id = store[key] || page.data[0]?.id;
    if (!id) { detail.hidden = true; return; }
    await load(id);
  }

  async function load(id) {
    let study;
    try { study = await api.get(id); } catch (err) { toast(`Could not load ${noun} #${id}: ${err.message}`, "error"); return; }
    detail.hidden = false;
    draw(study);
    if (study.status === "running" && store.view === view) {
      timer = setTimeout(async () => {
        timer = null;
        try { renderList(await api.list()); } catch { /* the next poll retries */ }
        load(id);
      }, POLL_MS);
    }
  }

  async function act(call, message) {
    try { await call(); toast(message); } catch (err) { toast(err.message, "error"); }
    show();
  }

  function remove(study) {
    const dialog = document.getElementById("confirm-dialog");
    const head = document.getElementById("confirm-title");
    const runTitle = head.textContent;
    head.textContent = `Delete ${noun}?`;
    document.getElementById("confirm-text").textContent = `${title} #${study.id} "${study.name}" and ${removal(study)} will be deleted.`;
    dialog.addEventListener("close", () => {
      head.textContent = runTitle; // the dialog is the runs table's too
      if (dialog.returnValue !== "ok") return;
      if (store[key] === study.id) setState({ [key]: null });
      act(() => api.remove(study.id), `${title} #${study.id} deleted`);
    }, { once: true });
    dialog.showModal();
  }

  function renderList(page) {
    const rows = page.data.map((s) => el("tr", { dataset: { [noun]: s.id }, class: s.id === store[key] ? "selected" : "" },
      el("td.num", {}, `#${s.id}`),
      el("td", {}, el("button.link", { type: "button", onclick: () => setState({ [key]: s.id }) }, s.name)),
      el("td", {}, el("span", { class: `status ${s.status}` }, s.status)),
      el("td.num", {}, `${s.progress.done}/${s.progress.total}`),
      el("td", {}, s.status === "running"
        ? el("button.small", { type: "button", onclick: () => act(() => api.cancel(s.id), `${title} #${s.id} cancelled`) }, "Cancel")
        : null,
      el("button.small.danger", { type: "button", onclick: () => remove(s) }, "Delete"))));
    list.replaceChildren(el("table", {}, el("thead", {}, el("tr", {}, ...["", noun, "status", unit, ""].map((h) => el("th", {}, h)))),
      el("tbody", {}, ...rows)),
    page.data.length ? "" : el("p.empty", {}, `No ${noun}s yet: start one on the left.`));
  }

  on("state", () => { if (store.view === view) show(); else stop(); });
  return { show };
}
