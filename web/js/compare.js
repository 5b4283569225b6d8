// The compare view: MSE and effort per trial of the ticked runs, presets for the paper's three questions (the
// newest paper and classical sets, asked of the server: presets.js), and a table of only the parameters that
// differ. "Group by condition" compares the variants under each condition side by side: a line style per
// condition, one MSE panel and one pair-by-pair table per condition, and a table variant × condition. Its
// parts: compare-data.js (the runs and their metrics), compare-plots.js, compare-tables.js, compare-legend.js,
// compare-export.js. State lives in the URL (store.js).

import { api } from "./api.js";
import { el, throttle } from "./ui.js";
import { store, on, setState, isActive, watch, resolve, keepAll } from "./store.js";
import { PRESETS, SETS, missingText, presetCaption, presetRuns, setQuery, setsOf } from "./presets.js";
import { MEASURED_QUERY, NO_MEASURED, designIds, measuredVsSimulated } from "./measured.js";
import { CLIPS } from "./url.js";
import { conditionsOf, grouped, load, selectedRuns, stale } from "./compare-data.js";
import { conditionPanels, drawPlots, growLive, plotElements, plots } from "./compare-plots.js";
import { conditionTable, drawPairs, drawTable } from "./compare-tables.js";
import { drawLegend, legendElement } from "./compare-legend.js";
import { exportCsv, exportPlots } from "./compare-export.js";

let root, table, note, missing, pairs, groups;
const drawnStatus = new Map(); // run id -> the status it was drawn with

export function buildCompare() {
  root = document.getElementById("view-compare");
  const presetBar = el("div.group", { role: "group", "aria-label": "Presets" }, el("span.label", {}, "Presets"),
    ...Object.entries(PRESETS).map(([key, p]) => el("button", { type: "button", dataset: { preset: key },
      onclick: () => applyPreset(key) }, p.label)));
  const radios = (name, options, label) => el("div.group", { role: "radiogroup", "aria-label": label },
    el("span.label", {}, label),
    ...options.map(([value, text]) => el("label.seg", {},
      el("input", { type: "radio", name, value, onchange: () => setState({ [name]: value }) }), el("span", {}, text))));
  note = el("p.preset-note", { id: "preset-note" });
  missing = el("div.preset-missing", { id: "preset-missing", role: "status" });
  pairs = el("div.pairs", { id: "compare-pairs" });
  groups = el("div.compare-groups", { id: "compare-groups" });
  plotElements();
  table = el("div.table-wrap.params", { id: "compare-params" });
  const select = (id, options, title, key, parse = (v) => v) => el("select", { id, title,
    onchange: (e) => setState({ [key]: parse(e.target.value) }) }, ...options.map(([v, t]) => el("option", { value: v }, t)));
  const smooth = select("compare-smooth", [["0", "off"], ["0.6", "EMA α = 0.6"], ["0.9", "EMA α = 0.9"]],
    "exponential moving average of log10 MSE: s_k = α s_(k-1) + (1 - α) log10 MSE_k (the table keeps the raw values)", "smooth", Number);
  const target = select("compare-target", [["0", "off"], ...[0.1, 0.01, 0.001, 1e-4].map((f) => [String(f), `< ${f} × trial 1`])],
    "mark the first trial whose MSE is below this fraction of trial 1's", "target", Number);
  const clip = select("compare-clip", CLIPS.map((c) => [c, c === "" ? "auto (10 decades)" : c === "none" ? "none" : `< ${c}`]),
    "the log MSE axis's floor: a run far below the others (an inverse model at 1e-35) would stretch it over decades; "
    + "the clipped runs are named in the plot", "clip");
  const exportBar = el("div.group", { role: "group", "aria-label": "Export" }, el("span.label", {}, "Export"),
    el("button", { type: "button", id: "export-png", onclick: () => exportPlots(plots, "png"), title: "both plots as PNG, with legend and title" }, "PNG"),
    el("button", { type: "button", id: "export-svg", onclick: () => exportPlots(plots, "svg"), title: "both plots as SVG, with legend and title" }, "SVG"),
    el("button", { type: "button", id: "export-csv", onclick: exportCsv, title: "every curve of the comparison, one row per trial" }, "CSV"));
  root.replaceChildren(
    el("div.toolbar", {}, presetBar,
      radios("axis", [["all", "Overall"], ["x", "X"], ["y", "Y"], ["z", "Z"]], "Axis"),
      radios("scale", [["log", "log"], ["linear", "linear"]], "MSE scale")),
    el("div.toolbar", {}, el("label", {}, "Smoothing ", smooth), el("label", {}, "Trials to target ", target),
      el("label", {}, "Clip below ", clip),
      el("label.check", { title: "condition: the run's rig effects, true plant and noise (seeds aside)" },
        el("input", { type: "checkbox", id: "compare-group", onchange: (e) => setState({ group: e.target.checked ? "condition" : "" }) }),
        " Group by condition"),
      el("span.spacer"), exportBar),
    missing, note, legendElement(),
    el("div.compare-body", {}, el("div.compare-grid", {}, plots.mse, plots.effort), groups, pairs,
      el("h3", {}, "What differs"), table),
    el("p.empty", { id: "compare-empty" }, "Tick runs in the Runs table, or pick a preset above."));
  on("state", (patch) => {
    if ("preset" in patch || "selected" in patch) missing.replaceChildren();
    if (store.view === "compare") render();
  });
  on("runs", (ids) => { if (store.view === "compare" && ids.some((id) => store.selected.includes(id) && drawnStatus.get(id) !== store.runs.get(id)?.status)) render(); });
  const grow = throttle(() => {
    if (store.view !== "compare") return;
    drawLegend(selectedRuns());
    if (!growLive()) draw();
  }, 100);
  on("progress", ({ id }) => { if (store.selected.includes(id)) grow(); });
  on("run", (id) => { if (store.selected.includes(id)) load(id).then(draw); });
}

// ---- presets ----

/** Show preset `key`: the runs of the newest sets it draws from (asked of the server), and what they lack with
 * a button to make it. */
export async function applyPreset(key) {
  if (PRESETS[key]?.measured) return applyMeasured(key);
  const sets = {};
  try {
    for (const set of setsOf(key)) sets[set] = (await api.newest(setQuery(set, grouped()))).data;
  } catch (err) {
    missing.replaceChildren(`Could not ask for the preset's runs: ${err.message}`);
    return;
  }
  keepAll(Object.values(sets).flat());
  const runs = presetRuns(key, sets, grouped());
  const { text, make } = missingText(key, sets, store.catalog, runs.length);
  // an empty preset is not pressed: the ticked runs stay, and a bookmark of it (?preset=paper) asks only once
  setState(runs.length ? { view: "compare", preset: key, selected: runs.map((r) => r.id) } : { view: "compare", preset: "" });
  missing.replaceChildren(...(text ? [el("span", {}, text), ...make.map((set) => el("button.small", { type: "button",
    dataset: { make: set }, title: `${SETS[set].make} from the launch panel: the preset then shows it`,
    onclick: () => document.getElementById(SETS[set].button).click() }, SETS[set].make))] : []));
}

/** "Measured vs simulated": the newest finished measured runs, then the design runs they were measured against
 * (two questions to the server: measured.js). */
async function applyMeasured(key) {
  let runs;
  try {
    const measured = (await api.runs(MEASURED_QUERY)).data;
    const ids = designIds(measured);
    const designs = ids.length ? (await api.runs({ ids: ids.join(","), limit: ids.length })).data : [];
    runs = measuredVsSimulated(measured, designs);
  } catch (err) {
    missing.replaceChildren(`Could not ask for the preset's runs: ${err.message}`);
    return;
  }
  keepAll(runs);
  setState(runs.length ? { view: "compare", preset: key, selected: runs.map((r) => r.id) } : { view: "compare", preset: "" });
  missing.replaceChildren(...(runs.length ? [] : [el("span", {}, NO_MEASURED)]));
}

// ---- data ----

async function render() {
  for (const input of root.querySelectorAll('input[name="axis"], input[name="scale"]')) {
    input.checked = store[input.name] === input.value;
  }
  document.getElementById("compare-smooth").value = String(store.smooth);
  document.getElementById("compare-target").value = String(store.target);
  document.getElementById("compare-clip").value = store.clip;
  document.getElementById("compare-group").checked = grouped();
  for (const b of root.querySelectorAll("button[data-preset]")) {
    b.setAttribute("aria-pressed", String(b.dataset.preset === store.preset));
  }
  if (store.preset && !store.selected.length && PRESETS[store.preset]) { applyPreset(store.preset); return; } // ?preset=paper
  try { await resolve(store.selected); } catch { /* drawn with what is known; the note says which are missing */ }
  drawLegend(selectedRuns()); // at once: the metrics of 30 runs take a moment
  for (const run of selectedRuns()) if (isActive(run)) watch(run.id);
  await Promise.all(store.selected.filter((id) => store.runs.has(id) && stale(id)).map(load));
  draw();
}

function draw() {
  if (store.view !== "compare") return;
  const runs = selectedRuns();
  for (const r of runs) drawnStatus.set(r.id, r.status);
  document.getElementById("compare-empty").hidden = runs.length > 0;
  root.querySelector(".compare-body").hidden = runs.length === 0;
  drawNote(runs);
  drawLegend(runs);
  if (!runs.length) return;
  drawPlots(runs);
  if (grouped()) {
    const { panels, draw: drawPanels } = conditionPanels(runs);
    groups.replaceChildren(el("div.condition-panels", {}, ...panels), conditionTable(runs));
    drawPanels();
  } else {
    groups.replaceChildren();
  }
  drawPairs(pairs, runs);
  drawTable(table, runs);
}

function drawNote(runs) {
  const active = runs.filter(isActive).length;
  const until = store.axis === "all" ? "MSE curves grow live, effort curves appear when their run finishes"
    : "per-axis curves appear when their run finishes (the live MSE is over all axes only)";
  const waiting = active ? ` ${active} of ${store.selected.length} runs still going: ${until}.` : "";
  const gone = store.selected.filter((id) => !store.runs.has(id));
  const lost = gone.length ? ` Not found (deleted?): ${gone.map((id) => `#${id}`).join(", ")}.` : "";
  const by = grouped() ? ` Grouped by condition (${conditionsOf(runs).length}): line style = condition; `
    + `one MSE panel${PRESETS[store.preset]?.dim ? " and one pair table" : ""} per condition below.` : "";
  note.textContent = (presetCaption(store.preset, grouped()) + by + waiting + lost).trim();
}
