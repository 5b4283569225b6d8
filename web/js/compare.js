// The compare view: MSE and effort per trial of the ticked runs, presets for the paper's three
// questions, and a table of only the parameters that differ. "Group by condition" (condition.js) compares
// the variants under each condition side by side: colour by variant, line style by condition, one MSE panel
// and one pair-by-pair table per condition, and a table variant x condition. State lives in the URL (store.js).

import { api } from "./api.js";
import { el, fmt, schemeKey, schemeShort, throttle, plotLayout, PLOT_CONFIG } from "./ui.js";
import { store, on, setState, isActive, effectiveSpec, watch, axesOf, axesText } from "./store.js";
import { conditionOf } from "./condition.js";
import { NO_MEASURED, designOf, isMeasured, kindStyle, measuredVsSimulated, mixesKinds } from "./measured.js";

const PRESETS = {
  "ilc-rc": { label: "ILC vs RC", dim: "mode", values: { ilc: "ILC", rc: "RC" } },
  models: { label: "One vs two models", dim: "models", values: { 1: "1 model", 2: "2 models" } },
  "error-path": { label: "Current vs previous error", dim: "error_path", values: { current: "current", previous: "previous" } },
  paper: { label: "All seven", dim: null },
  classical: { label: "Paper vs classical", dim: null },
  measured: { label: "Measured vs simulated", dim: null },
};
const PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"];
const PAIR_COLORS = ["#1f5fb4", "#d0452a"];
const DASHES = ["solid", "dash", "dot", "dashdot"];
const PREFERRED = { done: 0, running: 1, queued: 2 };
// the modebar's own image button would save a plot without its legend (the chips): Export does it instead
const COMPARE_CONFIG = { ...PLOT_CONFIG, modeBarButtonsToRemove: [...PLOT_CONFIG.modeBarButtonsToRemove, "toImage"] };

const metrics = new Map(); // run id -> metrics body
const loadedWith = new Map(); // run id -> the run's status when its metrics were loaded
const liveDrawn = new Map(); // run id -> {index, n}: its MSE trace drawn from the SSE series, with n points
let root, plots, table, chips, note, pairs, groups;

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
  pairs = el("div.pairs", { id: "compare-pairs" });
  groups = el("div.compare-groups", { id: "compare-groups" });
  chips = el("div.chips", { id: "compare-chips" });
  plots = {
    mse: el("div.plot", { id: "compare-mse", role: "img", "aria-label": "MSE per trial of the ticked runs" }),
    effort: el("div.plot", { id: "compare-effort", role: "img", "aria-label": "control effort per trial" }),
  };
  table = el("div.table-wrap.params", { id: "compare-params" });
  const smooth = el("select", { id: "compare-smooth", onchange: (e) => setState({ smooth: Number(e.target.value) }),
    title: "exponential moving average of log10 MSE: s_k = α s_(k-1) + (1 - α) log10 MSE_k (the table keeps the raw values)" },
  el("option", { value: "0" }, "off"), el("option", { value: "0.6" }, "EMA α = 0.6"), el("option", { value: "0.9" }, "EMA α = 0.9"));
  const target = el("select", { id: "compare-target", onchange: (e) => setState({ target: Number(e.target.value) }),
    title: "mark the first trial whose MSE is below this fraction of trial 1's" },
  el("option", { value: "0" }, "off"), ...[0.1, 0.01, 0.001, 1e-4].map((f) => el("option", { value: String(f) }, `< ${f} × trial 1`)));
  const exportBar = el("div.group", { role: "group", "aria-label": "Export" }, el("span.label", {}, "Export"),
    el("button", { type: "button", id: "export-png", onclick: () => exportPlots("png"), title: "both plots as PNG, with legend and title" }, "PNG"),
    el("button", { type: "button", id: "export-svg", onclick: () => exportPlots("svg"), title: "both plots as SVG, with legend and title" }, "SVG"),
    el("button", { type: "button", id: "export-csv", onclick: exportCsv, title: "every curve of the comparison, one row per trial" }, "CSV"));
  root.replaceChildren(
    el("div.toolbar", {}, presetBar,
      radios("axis", [["all", "Overall"], ["x", "X"], ["y", "Y"], ["z", "Z"]], "Axis"),
      radios("scale", [["log", "log"], ["linear", "linear"]], "MSE scale")),
    el("div.toolbar", {}, el("label", {}, "Smoothing ", smooth), el("label", {}, "Trials to target ", target),
      el("label.check", { title: "condition: the run's rig effects, true plant and noise (seeds aside)" },
        el("input", { type: "checkbox", id: "compare-group", onchange: (e) => setState({ group: e.target.checked ? "condition" : "" }) }),
        " Group by condition"),
      el("span.spacer"), exportBar),
    note, chips,
    el("div.compare-body", {}, el("div.compare-grid", {}, plots.mse, plots.effort), groups, pairs,
      el("h3", {}, "What differs"), table),
    el("p.empty", { id: "compare-empty" }, "Tick runs in the Runs table, or pick a preset above."));
  on("state", () => { if (store.view === "compare") render(); });
  on("runs", () => { if (store.view === "compare") render(); });
  const grow = throttle(growLive, 100);
  on("progress", ({ id }) => { if (store.selected.includes(id)) grow(); });
  on("run", (id) => { if (store.selected.includes(id)) load(id).then(draw); });
}

// ---- presets ----

/** The run to stand for each scheme among `runs`: tagged "paper" first, then finished, then newest. */
function bestPerScheme(runs) {
  const best = new Map();
  const rank = (r) => [(r.tags || []).includes("paper") ? 0 : 1, PREFERRED[r.status] ?? 9, -r.id];
  const less = (a, b) => {
    const x = rank(a), y = rank(b);
    const i = x.findIndex((v, j) => v !== y[j]);
    return i >= 0 && x[i] < y[i];
  };
  for (const r of runs) {
    if (!(r.status in PREFERRED)) continue;
    const k = schemeKey(r.scheme) + (grouped() ? `|${conditionOf(r)}` : "");
    const cur = best.get(k);
    if (!cur || less(r, cur)) best.set(k, r);
  }
  return best;
}

/** The scheme's two choices other than `dim` (and, grouped, the condition), as a key: runs with equal keys
 * form a pair. */
const otherChoices = (run, dim) => ["mode", "models", "error_path"].filter((k) => k !== dim).map((k) => run.scheme[k]).join("/")
  + (grouped() ? `|${conditionOf(run)}` : "");
const grouped = () => store.group === "condition";
/** The distinct conditions of `runs`, in the order they first appear. */
const conditionsOf = (runs) => [...new Set(runs.map(conditionOf))];

/** Runs that come in pairs differing only in `dim` (all of them when dim is null). */
function presetRuns(key, candidates) {
  const { dim } = PRESETS[key];
  // the classical baselines (scheme.family) join the paper's runs in "Paper vs classical" only
  const runs = [...bestPerScheme(candidates).values()].filter((r) => key === "classical" || !r.scheme.family);
  if (!dim) return runs;
  const groups = new Map();
  for (const r of runs) {
    const other = otherChoices(r, dim);
    if (!groups.has(other)) groups.set(other, []);
    groups.get(other).push(r);
  }
  return [...groups.values()].filter((g) => new Set(g.map((r) => r.scheme[dim])).size > 1).flat();
}

/** Select the runs of a preset, from `candidates` (a fresh paper set) or from every run. */
export function applyPreset(key, candidates = [...store.runs.values()]) {
  const runs = key === "measured" ? measuredVsSimulated(candidates) : presetRuns(key, candidates.filter((r) => !isMeasured(r)));
  if (!runs.length) {
    note.textContent = key === "measured" ? NO_MEASURED
      : `No runs for this preset yet: press “Run the paper set”${key === "classical" ? " and “Run the classical set”" : ""} in the launch panel first.`;
    return;
  }
  runs.sort((a, b) => a.id - b.id);
  setState({ view: "compare", preset: key, selected: runs.map((r) => r.id) });
}

// ---- data ----

const requests = new Map(); // run id -> number of the latest metrics request (older answers are dropped)

async function load(id) {
  const status = store.runs.get(id)?.status;
  const n = (requests.get(id) || 0) + 1;
  requests.set(id, n);
  let body = null;
  try { body = await api.metrics(id); } catch { /* deleted: the run leaves the selection */ }
  if (requests.get(id) !== n) return;
  if (body) { metrics.set(id, body); loadedWith.set(id, status); } else metrics.delete(id);
}

/** Metrics are stale while the run is active, and once more after it finished. */
const stale = (id) => !metrics.has(id) || isActive(store.runs.get(id)) || loadedWith.get(id) !== store.runs.get(id)?.status;

async function render() {
  for (const input of root.querySelectorAll('input[name="axis"], input[name="scale"]')) {
    input.checked = store[input.name] === input.value;
  }
  document.getElementById("compare-smooth").value = String(store.smooth);
  document.getElementById("compare-target").value = String(store.target);
  document.getElementById("compare-group").checked = grouped();
  for (const b of root.querySelectorAll("button[data-preset]")) {
    b.setAttribute("aria-pressed", String(b.dataset.preset === store.preset));
  }
  for (const run of selectedRuns()) if (isActive(run)) watch(run.id);
  await Promise.all(store.selected.filter(stale).map(load));
  draw();
}

/** Colour and dash of a run's curve: grouped, by variant and condition; else by the preset's dimension, or
 * one colour per run. */
function styleOf(run, i) {
  if (mixesKinds(selectedRuns())) { // measured beside simulated: a colour per design, dotted when measured
    const runs = selectedRuns(), designs = [...new Set(runs.map(designOf))];
    return { color: PALETTE[designs.indexOf(designOf(run)) % PALETTE.length], dash: kindStyle(run, runs).dash };
  }
  if (grouped()) return { color: variantColor(run), dash: DASHES[conditionsOf(selectedRuns()).indexOf(conditionOf(run)) % DASHES.length] };
  const p = PRESETS[store.preset];
  if (!p || !p.dim) return { color: PALETTE[i % PALETTE.length], dash: run.scheme.family ? "dot" : "solid" };
  const values = Object.keys(p.values);
  const others = [...new Set(selectedRuns().map((r) => otherChoices(r, p.dim)))];
  return {
    color: PAIR_COLORS[values.indexOf(String(run.scheme[p.dim]))] || "#555",
    dash: DASHES[others.indexOf(otherChoices(run, p.dim)) % DASHES.length],
  };
}

/** One colour per scheme, the seven variants in the paper's order first, so a variant keeps its colour in every
 * condition. */
function variantColor(run) {
  const keys = [...new Set([...(store.catalog?.variants || []).map((v) => v.key), ...selectedRuns().map((r) => schemeKey(r.scheme))])];
  return PALETTE[keys.indexOf(schemeKey(run.scheme)) % PALETTE.length];
}

const selectedRuns = () => store.selected.map((id) => store.runs.get(id)).filter(Boolean);

function series(m, what) {
  if (!m) return null;
  if (store.axis === "all") return m[what];
  return m.axes?.[store.axis]?.[what] ?? null;
}

/** The SSE series that stands in for a run's overall MSE curve until its metrics are stored. */
const liveOf = (run) => (store.axis === "all" && !metrics.get(run.id)?.mse?.length ? store.live[run.id] : undefined);

/** Exponential moving average of log10 y (alpha = store.smooth), back in y's units. */
function smoothed(y) {
  const a = store.smooth;
  if (!a) return y;
  let s = Math.log10(y[0]);
  return y.map((v, k) => { s = k ? a * s + (1 - a) * Math.log10(v) : s; return 10 ** s; });
}

/** The first trial (1-based) whose MSE is below `fraction` of trial 1's, or null. */
export function trialsToTarget(mse, fraction) {
  const k = mse.findIndex((v) => v < fraction * mse[0]);
  return k < 0 ? null : k + 1;
}

function traces(what) {
  const out = [], marks = [];
  const unit = what === "mse" ? "m²" : "mean u²";
  selectedRuns().forEach((run, i) => {
    const live = what === "mse" ? liveOf(run) : undefined;
    const raw = live ? [...live.y] : series(metrics.get(run.id), what);
    if (!raw || !raw.length) return;
    const x = live ? [...live.x] : raw.map((_, k) => k + 1);
    const y = what === "mse" ? smoothed(raw) : raw;
    // a smoothed curve is redrawn whole: only the raw live curve grows in place
    if (live && !store.smooth) liveDrawn.set(run.id, { index: out.length, n: raw.length });
    const { color, dash } = styleOf(run, i);
    const name = `#${run.id} ${run.name}${mixesKinds(selectedRuns()) ? ` (${kindStyle(run).kind})` : ""}`;
    out.push({
      x, y, type: "scatter", mode: "lines", name, line: { color, dash, width: 1.6 },
      hovertemplate: `${name}: %{y:.3e} ${unit}<extra></extra>`,
    });
    const hit = what === "mse" && store.target && !live ? trialsToTarget(raw, store.target) : null;
    if (hit) {
      marks.push({ x: [hit], y: [y[hit - 1]], type: "scatter", mode: "markers", showlegend: false, hoverinfo: "skip",
        name: `${name}: target at trial ${hit}`, marker: { symbol: "diamond", size: 9, color, line: { color: "#fff", width: 1 } } });
    }
  });
  return [...out, ...marks];
}

/** Append the trials reported since the last redraw to the live MSE curves (a new live curve redraws all). */
function growLive() {
  if (store.view !== "compare") return;
  const runs = selectedRuns();
  if (runs.some((r) => !liveDrawn.has(r.id) && liveOf(r)?.x.length)) { draw(); return; }
  drawChips(runs);
  const update = { x: [], y: [] }, indices = [];
  for (const [id, drawn] of liveDrawn) {
    const live = store.live[id];
    if (live.x.length <= drawn.n) continue;
    update.x.push(live.x.slice(drawn.n));
    update.y.push(live.y.slice(drawn.n));
    indices.push(drawn.index);
    drawn.n = live.x.length;
  }
  if (indices.length) Plotly.extendTraces(plots.mse, update, indices);
}

function draw() {
  if (store.view !== "compare") return;
  const runs = selectedRuns();
  document.getElementById("compare-empty").hidden = runs.length > 0;
  root.querySelector(".compare-body").hidden = runs.length === 0;
  drawNote();
  drawChips(runs);
  if (!runs.length) return;
  const axisText = store.axis === "all" ? "all axes" : `axis ${store.axis.toUpperCase()}`;
  const annotations = absenceNotes(runs);
  liveDrawn.clear();
  const extra = [store.smooth && `EMA α = ${store.smooth} on log MSE`, store.target && `◆ first MSE < ${store.target} × trial 1`]
    .filter(Boolean).join(" · ");
  Plotly.react(plots.mse, traces("mse"), plotLayout({
    title: { text: `MSE per trial (${axisText})${extra ? `<br><span style="font-size:10px">${extra}</span>` : ""}`,
      font: { size: 12 } }, hovermode: "x unified",
    xaxis: { title: { text: "trial" }, zeroline: false },
    yaxis: { title: { text: "MSE (m²)" }, type: store.scale, exponentformat: "power" },
    showlegend: false, annotations,
    margin: { l: 62, r: 8, t: extra ? 40 : 28, b: 38 },
  }), COMPARE_CONFIG);
  Plotly.react(plots.effort, traces("effort"), plotLayout({
    title: { text: `Control effort per trial (${axisText})`, font: { size: 12 } }, hovermode: "x unified",
    xaxis: { title: { text: "trial" }, zeroline: false },
    yaxis: { title: { text: "effort (mean u²)" }, exponentformat: "power" },
    showlegend: false, annotations,
    margin: { l: 62, r: 8, t: 28, b: 38 },
  }), COMPARE_CONFIG);
  drawGroups(runs);
  drawPairs(runs);
  drawTable(runs);
}

/** Grouped by condition: one MSE panel per condition (its runs coloured by variant), and a table of the final
 * MSE of each variant under each condition (lowest per condition in green). */
function drawGroups(runs) {
  if (!grouped()) { groups.replaceChildren(); return; }
  const conditions = conditionsOf(runs);
  const panels = conditions.map((c, i) => el("div.plot.panel", { id: `compare-condition-${i}`, role: "img",
    "aria-label": `MSE per trial under ${c}`, dataset: { condition: c } }));
  const schemes = [...new Set(runs.map((r) => schemeKey(r.scheme)))];
  const final = (r) => series(metrics.get(r.id), "mse")?.at(-1);
  const cell = new Map(runs.map((r) => [`${schemeKey(r.scheme)}|${conditionOf(r)}`, r]));
  const bestOf = conditions.map((c) => Math.min(...runs.filter((r) => conditionOf(r) === c).map(final).filter((v) => typeof v === "number")));
  const axisText = store.axis === "all" ? "all axes" : `axis ${store.axis.toUpperCase()}`;
  const byCondition = el("table.params", { id: "compare-by-condition" },
    el("caption", {}, `Final MSE (m², ${axisText}) of each variant under each condition`),
    el("thead", {}, el("tr", {}, el("th", { scope: "col" }, "variant"), ...conditions.map((c) => el("th", { scope: "col" }, c)))),
    el("tbody", {}, ...schemes.map((k) => {
      const any = runs.find((r) => schemeKey(r.scheme) === k);
      return el("tr", {}, el("th", { scope: "row" }, el("span.swatch", { style: `border-top: 2.5px solid ${variantColor(any)}` }), schemeShort(any.scheme)),
        ...conditions.map((c, j) => {
          const r = cell.get(`${k}|${c}`);
          const v = r ? final(r) : undefined;
          return el(`td.num${v !== undefined && v === bestOf[j] ? ".best" : ""}`, { dataset: { condition: c, run: r?.id ?? "" } },
            r ? fmt(v) : "–");
        }));
    })));
  groups.replaceChildren(el("div.condition-panels", {}, ...panels), byCondition);
  conditions.forEach((c, i) => {
    const mine = runs.filter((r) => conditionOf(r) === c);
    const data = mine.map((r) => {
      const y = series(metrics.get(r.id), "mse") || [];
      return { x: y.map((_, k) => k + 1), y: smoothed(y), type: "scatter", mode: "lines", name: `#${r.id} ${r.name}`,
        line: { color: variantColor(r), width: 1.4, dash: DASHES[i % DASHES.length] },
        hovertemplate: `#${r.id} ${schemeKey(r.scheme)}: %{y:.3e} m²<extra></extra>` };
    });
    Plotly.react(panels[i], data, plotLayout({
      title: { text: `${c} (${mine.length} run${mine.length > 1 ? "s" : ""})`, font: { size: 11 } },
      xaxis: { title: { text: "trial" }, zeroline: false },
      yaxis: { title: { text: "MSE (m²)" }, type: store.scale, exponentformat: "power" },
      showlegend: false, margin: { l: 58, r: 8, t: 26, b: 36 },
    }), COMPARE_CONFIG);
  });
}

/** What a plot leaves out or mixes, said in the plot: a run without the chosen axis has no curve, and over
 * all axes a run of fewer axes averages over those only. */
function absenceNotes(runs) {
  const lines = store.axis !== "all"
    ? runs.filter((r) => !axesOf(r).includes(store.axis)).map((r) => `run #${r.id}: no ${store.axis.toUpperCase()} axis`)
    : new Set(runs.map(axesText)).size > 1 ? runs.map((r) => `run #${r.id}: ${axesText(r)}`) : [];
  if (!lines.length) return [];
  return [{ text: lines.join("<br>"), xref: "paper", yref: "paper", x: 1, y: 1, xanchor: "right", yanchor: "top",
    align: "right", showarrow: false, font: { size: 11, color: "#a05a00" }, bgcolor: "rgba(255,255,255,0.85)" }];
}

/** One line per pair of the preset: which of the two reached the lower MSE, and at what effort. */
function drawPairs(runs) {
  const p = PRESETS[store.preset];
  if (!p || !p.dim) { pairs.replaceChildren(); return; }
  const [first, second] = Object.keys(p.values);
  const byPair = new Map();
  for (const r of runs) {
    const key = otherChoices(r, p.dim);
    byPair.set(key, { ...byPair.get(key), [String(r.scheme[p.dim])]: r });
  }
  const last = (r, what) => series(metrics.get(r.id), what)?.at(-1);
  const mean = (r) => { const e = series(metrics.get(r.id), "effort") || []; return e.length ? e.reduce((a, b) => a + b, 0) / e.length : undefined; };
  const label = (r) => schemeShort(r.scheme).split(" · ").filter((_, i) => i !== ["mode", "models", "error_path"].indexOf(p.dim)).join(" · ");
  const rowOf = (g) => {
    const a = last(g[first], "mse"), b = last(g[second], "mse");
    const winner = axesText(g[first]) !== axesText(g[second]) ? "not comparable: different axes"
      : a === undefined || b === undefined ? "–"
      : a < b ? `${p.values[first]}, ${fmt(b / a, 2)}× lower` : `${p.values[second]}, ${fmt(a / b, 2)}× lower`;
    return el("tr", {}, el("th", { scope: "row" }, label(g[first])),
      el("td.num", {}, fmt(a)), el("td.num", {}, fmt(b)), el("td", {}, winner),
      el("td.num", {}, fmt(mean(g[first]))), el("td.num", {}, fmt(mean(g[second]))));
  };
  const complete = [...byPair.values()].filter((g) => g[first] && g[second]);
  const v1 = p.values[first], v2 = p.values[second];
  const axisText = store.axis === "all" ? "all axes" : `axis ${store.axis.toUpperCase()}`;
  const tableOf = (list, condition) => el("table.params", { dataset: condition === undefined ? {} : { condition } },
    el("caption", {}, `${p.label}, pair by pair${condition === undefined ? "" : ` under ${condition}`} (latest trial, ${axisText})`),
    el("thead", {}, el("tr", {}, ...["pair", `${v1} MSE`, `${v2} MSE`, "lower MSE", `${v1} mean u²`, `${v2} mean u²`]
      .map((t) => el("th", { scope: "col" }, t)))),
    el("tbody", {}, list.map(rowOf)));
  pairs.replaceChildren(...(grouped()
    ? conditionsOf(complete.map((g) => g[first])).map((c) => tableOf(complete.filter((g) => conditionOf(g[first]) === c), c))
    : [tableOf(complete)]));
}

function drawNote() {
  const p = PRESETS[store.preset];
  const active = selectedRuns().filter(isActive).length;
  const until = store.axis === "all" ? "MSE curves grow live, effort curves appear when their run finishes"
    : "per-axis curves appear when their run finishes (the live MSE is over all axes only)";
  const waiting = active ? ` ${active} of ${store.selected.length} runs still going: ${until}.` : "";
  const by = grouped() ? ` Grouped by condition (${conditionsOf(selectedRuns()).length}): colour = variant, line style = condition; `
    + `one MSE panel${p?.dim ? " and one pair table" : ""} per condition below.` : "";
  if (!p) { note.textContent = (by + waiting).trim(); return; }
  if (store.preset === "measured") {
    note.textContent = "Measured runs (dotted; a second and a third of one design dashed and dash-dot) beside the"
      + ` simulated runs of the same spec (solid), a colour per design: the simulation is the model, the measurement the rig.${waiting}`;
    return;
  }
  const colours = grouped() || !p.dim ? "" : ` Colour: ${Object.values(p.values).map((v, i) => `${v} ${i ? "red" : "blue"}`).join(", ")}; line style: the pair.`;
  note.textContent = (p.dim
    ? `${p.label}: pairs that differ only in ${p.dim.replace("_", " ")}.${colours}`
    : store.preset === "classical"
      ? "The paper's variants (solid) beside the classical ILC/RC baselines with their defaults (dotted)."
      : "All seven variants of Figures 15–21.") + by + waiting;
}

/** A short line in the curve's colour and dash: the chips and the table are the plot's legend. */
function swatchStyle(run, i) {
  const { color, dash } = styleOf(run, i);
  return `border-top: 2.5px ${{ solid: "solid", dash: "dashed", dot: "dotted" }[dash] || "dashed"} ${color}`;
}

function drawChips(runs) {
  chips.replaceChildren(...runs.map((r, i) => {
    const { color } = styleOf(r, i);
    const progress = isActive(r) ? ` · ${r.status} ${r.progress?.trial ?? 0}/${r.progress?.trials ?? "?"}` : "";
    const absent = store.axis !== "all" && !axesOf(r).includes(store.axis);
    const kind = mixesKinds(runs) ? ` · ${kindStyle(r).kind}` : "";
    const note = `${kind}${absent ? ` · no ${store.axis.toUpperCase()} axis` : ""}`;
    return el("span.chip", { style: `border-color:${color}`, class: absent ? "chip absent" : "chip",
      title: `axes ${axesText(r)}` },
      el("span.swatch", { style: swatchStyle(r, i) }), `#${r.id} ${r.name}${note}${progress}`,
      el("button.x", { type: "button", "aria-label": `remove run ${r.id} from the comparison`,
        onclick: () => setState({ selected: store.selected.filter((x) => x !== r.id), preset: "" }) }, "×"));
  }));
}

// ---- the parameter table ----

/** Readable names of the spec's settings (the wire name is the row's tooltip). */
const LABELS = {
  kind: "Trials from", axes: "Axes", trials: "Trials", samples: "Samples per trial (N)",
  "scheme.family": "Family", "scheme.mode": "Mode", "scheme.models": "Internal models", "scheme.error_path": "Error path",
  "weights.q1": "q1: internal-model weight", "weights.q2": "q2: plant weight", "weights.r": "r: input weight",
  "observer.qo1": "Observer qo1", "observer.qo2": "Observer qo2", "observer.ro": "Observer ro",
  "noise.std": "Noise σ (m)", "noise.seed": "Noise seed",
  "true_plant.gain": "True plant: gain", "true_plant.pole_scale": "True plant: pole shift",
  plant: "Plant", reference: "Reference", disturbance: "Disturbance",
  weights: "LQR weights", observer: "Observer weights", noise: "Noise", true_plant: "True plant",
};

function settingLabel(key) {
  if (LABELS[key]) return LABELS[key];
  const perAxis = /^axes\.([xyz])\.(.+)$/.exec(key);
  if (perAxis) return `${perAxis[1].toUpperCase()} axis: ${settingLabel(perAxis[2])}`;
  const [group, ...rest] = key.split(".");
  return LABELS[group] ? `${LABELS[group]}: ${rest.join(".").replace(/_/g, " ")}` : key.replace(/_/g, " ");
}

/** Rows in the launch panel's order: axes and scheme first, per-axis overrides last. */
const ORDER = ["kind", "axes", "scheme.family", "scheme.mode", "scheme.models", "scheme.error_path", "trials", "samples", "weights.q1", "weights.q2",
  "weights.r", "observer", "noise", "true_plant", "disturbance", "plant", "reference", "axes."];
const settingRank = (key) => {
  const i = ORDER.findLastIndex((p) => key === p || key.startsWith(p.endsWith(".") ? p : `${p}.`));
  return i < 0 ? ORDER.length - 1.5 : i;
};

function flatten(obj, prefix = "", out = {}) {
  for (const [k, v] of Object.entries(obj || {})) {
    const path = prefix ? `${prefix}.${k}` : k;
    if (v && typeof v === "object" && !Array.isArray(v)) flatten(v, path, out);
    else out[path] = Array.isArray(v) && v.length > 6 ? `[${v.length} values]` : JSON.stringify(v);
  }
  return out;
}

/** Every setting of a run as wire path -> text: where its trials come from (`kind`), the spec with its defaults,
 * the axes it simulated by name, and each axis's own overrides under axes.<name>. (An empty axis entry {}
 * flattens to nothing: its name is what differs.) */
function settingsOf(run) {
  const { axes, ...rest } = effectiveSpec(run);
  const out = flatten(rest);
  out.axes = axesText(run);
  out.kind = isMeasured(run) ? "a rig (measured)" : "the model (simulated)";
  const family = run.scheme.family;
  out["scheme.family"] = family || "internal-model";
  if (family) out["scheme.mode"] = run.scheme.mode; // the family's, which the spec leaves out
  for (const [name, own] of Object.entries(axes || {})) flatten(own, `axes.${name}`, out);
  return out;
}

/** Why setting `key` does not apply to `run` (a classical baseline has no internal models and no LQR design,
 * the paper's designs no learning law), or "" if it does. */
function notApplicable(run, key) {
  const family = run.scheme.family;
  const [group, name] = key.split(".");
  if (family && (key === "scheme.models" || key === "scheme.error_path" || group === "internal_model")) {
    return `does not apply: the classical baseline ${family} learns by its own law, with no internal models`
      + " and so no current or previous error path (docs/design.md §7)";
  }
  if (family && (group === "weights" || group === "observer")) {
    return `does not apply: the classical baseline ${family} is not designed by LQR; its parameters are the learning rows`;
  }
  if (!family && group === "learning") {
    return `does not apply: the paper's internal-model design has no learning parameter ${name ?? ""}; it is designed by LQR (the weights)`;
  }
  return "";
}

const METRICS = [
  { key: "final_mse", label: "final MSE", unit: "m²", ranked: true, of: (s) => s.at(-1), series: "mse" },
  { key: "min_mse", label: "min MSE", unit: "m²", of: (s) => Math.min(...s), series: "mse" },
  { key: "first_mse", label: "first MSE", unit: "m²", of: (s) => s[0], series: "mse" },
  { key: "mean_effort", label: "mean effort", unit: "mean u²", of: (s) => s.reduce((a, b) => a + b, 0) / s.length, series: "effort" },
];

/** A run's metric on the chosen axis; null when the run did not simulate that axis. */
function metricOf(run, m) {
  if (store.axis === "all") return run.summary?.[m.key];
  if (!axesOf(run).includes(store.axis)) return null;
  const s = metrics.get(run.id)?.axes?.[store.axis]?.[m.series];
  return s && s.length ? m.of(s) : undefined;
}

/** Which runs may be ranked against each other, and if not all, why. */
function comparability(runs) {
  const axis = store.axis;
  if (axis !== "all") {
    const absent = runs.filter((r) => !axesOf(r).includes(axis));
    const present = runs.filter((r) => axesOf(r).includes(axis));
    const why = absent.length ? `${absent.map((r) => `#${r.id}`).join(", ")} did not simulate the ${axis.toUpperCase()} axis.` : "";
    return { ranked: present.length > 1 ? present : [], why };
  }
  const sets = new Set(runs.map(axesText));
  if (sets.size <= 1) return { ranked: runs, why: "" };
  return { ranked: [], why: `No best marked: the runs cover different axes (${runs.map((r) => `#${r.id} ${axesText(r)}`).join(", ")}), `
    + "so their MSE and effort over all axes are not comparable. Pick an axis above to compare them axis by axis." };
}

function drawTable(runs) {
  const flat = runs.map(settingsOf);
  const keys = [...new Set(flat.flatMap(Object.keys))].sort((a, b) => settingRank(a) - settingRank(b) || a.localeCompare(b));
  const text = (v) => (v ?? "default").replace(/^"|"$/g, "");
  // a setting the run has no use for is an em dash, its reason on hover; one it left out has its default
  const cells = runs.map((r, i) => Object.fromEntries(keys.map((k) => {
    const why = flat[i][k] === undefined ? notApplicable(r, k) : "";
    return [k, why ? { text: "—", why } : { text: text(flat[i][k]), why: "" }];
  })));
  const differ = keys.filter((k) => new Set(cells.map((c) => c[k].text)).size > 1);
  const { ranked, why } = comparability(runs);
  const axisText = store.axis === "all" ? "all axes" : `axis ${store.axis.toUpperCase()}`;
  const showStatus = runs.some((r) => r.status !== "done");
  const head = el("tr", {}, el("th.corner", { scope: "col" }, "setting"),
    ...runs.map((r, i) => el("th.run", { scope: "col", dataset: { run: r.id } },
      el("span.swatch", { style: swatchStyle(r, i) }), `#${r.id} `, el("span.run-name", {}, r.name))));
  const settingRows = differ.map((k) => el("tr", {},
    el("th.diff", { scope: "row", title: k, dataset: { key: k } }, settingLabel(k)),
    ...runs.map((r, i) => el(`td.mono.diff${cells[i][k].why ? ".na" : ""}`, { dataset: { key: k, run: r.id }, title: cells[i][k].why || null },
      cells[i][k].text))));
  const metricRows = METRICS.map((m) => {
    const values = runs.map((r) => metricOf(r, m));
    const pool = ranked.map((r) => values[runs.indexOf(r)]).filter((v) => typeof v === "number");
    const best = m.ranked && pool.length > 1 ? Math.min(...pool) : undefined;
    return el("tr.metric", {},
      el("th", { scope: "row", title: store.axis === "all" ? `summary.${m.key}` : `${m.key} of metrics axes.${store.axis}.${m.series}` },
        `${m.label} (${m.unit}, ${axisText})`),
      ...runs.map((r, i) => values[i] === null
        ? el("td.num.absent", { dataset: { run: r.id } }, `no ${store.axis.toUpperCase()} axis`)
        : el(`td.num${values[i] === best && ranked.includes(r) ? ".best" : ""}`, { dataset: { run: r.id } }, fmt(values[i]))));
  });
  const targetRow = store.target ? el("tr.metric", {},
    el("th", { scope: "row", title: "first trial k with MSE_k < target × MSE_1 (raw, not smoothed)" },
      `trials to MSE < ${store.target} × trial 1 (${axisText})`),
    ...runs.map((r) => {
      const mse = series(metrics.get(r.id), "mse");
      if (store.axis !== "all" && !axesOf(r).includes(store.axis)) return el("td.num.absent", {}, `no ${store.axis.toUpperCase()} axis`);
      const hit = mse?.length ? trialsToTarget(mse, store.target) : undefined;
      return el("td.num", { dataset: { run: r.id, target: hit ?? "" } }, hit ? String(hit) : mse?.length ? `not in ${mse.length}` : "–");
    })) : null;
  const statusRow = showStatus ? el("tr", {}, el("th", { scope: "row" }, "status"),
    ...runs.map((r) => el("td", {}, el("span", { class: `status ${r.status}` }, r.status)))) : null;
  const said = differ.length
    ? `Shaded rows: the ${differ.length} settings that differ between the ticked runs (hover a name for its field in the spec); all other settings are equal.`
    : "The ticked runs have identical settings.";
  const bestNote = ranked.length > 1 && !why ? " Lowest final MSE in green." : ranked.length > 1 ? ` Lowest final MSE in green among the others.` : "";
  table.replaceChildren(
    el("table.params.diff-table", {}, el("thead", {}, head), el("tbody", {}, statusRow, settingRows, metricRows, targetRow)),
    el("p.help", {}, `${said}${bestNote} ${why}`.trim()));
}

// ---- export ----

const stamp = () => new Date().toISOString().slice(0, 16).replace(":", "");
const axisName = () => (store.axis === "all" ? "all-axes" : `axis-${store.axis}`);

function download(blob, filename) {
  const a = el("a", { href: URL.createObjectURL(blob), download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

/** Each plot as an image file that carries its legend (the run names, in the curves' colours) and title. */
async function exportPlots(format) {
  for (const [what, gd] of Object.entries(plots)) {
    if (!gd.data?.length) continue;
    const layout = { ...gd.layout, showlegend: true, annotations: gd.layout.annotations || [],
      legend: { orientation: "h", x: 0, y: -0.2, yanchor: "top", font: { size: 11 } },
      margin: { l: 70, r: 20, t: 50, b: 60 + 22 * Math.ceil(gd.data.length / 3) },
      title: { ...gd.layout.title, text: `${gd.layout.title.text} · ilcrc ${stamp()}` } };
    await Plotly.downloadImage({ data: gd.data, layout }, { format, width: 1100, height: 560 + 22 * Math.ceil(gd.data.length / 3),
      filename: `compare-${what}-${axisName()}` });
  }
}

const csvCell = (v) => (/[",\n]/.test(v) ? `"${v.replace(/"/g, '""')}"` : v);

/** Every curve of the comparison on the chosen axis, raw (not smoothed): one row per trial, a column per run
 * and metric, empty where a run has no such trial or axis. */
function exportCsv() {
  const runs = selectedRuns();
  const cols = runs.flatMap((r) => ["mse", "effort"].map((what) => ({ head: `${what} #${r.id} ${r.name}`,
    y: series(metrics.get(r.id), what) || (what === "mse" ? liveOf(r)?.y : null) || [] })));
  const n = Math.max(0, ...cols.map((c) => c.y.length));
  const lines = [["trial", ...cols.map((c) => c.head)].map(csvCell).join(",")];
  for (let k = 0; k < n; k++) lines.push([k + 1, ...cols.map((c) => (k < c.y.length ? String(c.y[k]) : ""))].join(","));
  download(new Blob([lines.join("\n") + "\n"], { type: "text/csv" }), `compare-${axisName()}-${stamp()}.csv`);
}
