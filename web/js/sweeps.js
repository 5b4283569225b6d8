// The Sweeps tab: start a sweep (a variant, up to three swept fields, optional lab condition), list the
// sweeps, and show one: a heat map over two fields (log axes, colour = final MSE or trials to target, the
// best point marked, hatched cells for failed designs and diverged runs), MSE against effort with its
// Pareto front, and parallel coordinates for three or more fields. Clicking a point opens its run.
// Plotly's basic bundle has no heatmap or parcoords trace: cells are square scatter markers and the
// coordinates are line traces over normalised axes. Live: polled while the sweep runs (docs/api.md).

import { api } from "./api.js";
import { el, fmt, plotLayout, PLOT_CONFIG, toast } from "./ui.js";
import { setState } from "./store.js";
import { axisType, FLAT, heatCells, pareto, percentText, pointKind as kind, rangeOf, spread } from "./study-scores.js";
import { labCondition, labCheckText, clickable, errorFor, fieldRow, fieldsTable, paramsLink, paramText, readFields, showErrors, studyTab,
  variantSelect, verdict } from "./studies.js";

const COLORSCALE = "Viridis";
const BAD = { failed: "failed design", diverged: "diverged" };

let root, list, detail, form, plots, summary, colorBy = "final_mse";
let current = null; // the sweep shown, as GET /api/sweeps/{id} gives it

export function buildSweeps() {
  root = document.getElementById("view-sweeps");
  form = buildForm();
  list = el("div.table-wrap.sweep-list", { id: "sweep-list" });
  summary = el("div.sweep-summary", { id: "sweep-summary" });
  plots = {
    heat: el("div.plot.sweep-plot", { id: "sweep-heat", role: "figure", "aria-label": "heat map of the sweep" }),
    front: el("div.plot.sweep-plot", { id: "sweep-front", role: "figure", "aria-label": "final MSE against effort" }),
    coords: el("div.plot.sweep-plot", { id: "sweep-coords", role: "figure", "aria-label": "parallel coordinates" }),
  };
  const colour = el("div.group", { role: "radiogroup", "aria-label": "Colour" }, el("span.label", {}, "Colour"),
    ...[["final_mse", "final MSE"], ["trials_to_target", "trials to target"]].map(([value, text]) =>
      el("label.seg", {}, el("input", { type: "radio", name: "sweep-colour", value, checked: value === colorBy,
        onchange: () => { colorBy = value; draw(); } }), el("span", {}, text))));
  detail = el("div.sweep-detail", { id: "sweep-detail", hidden: true },
    el("div.toolbar", {}, colour), summary,
    el("div.sweep-grid", {}, plots.heat, plots.front, plots.coords));
  root.replaceChildren(el("div.sweep-top", {}, form, list), detail);
  studyTab({
    view: "sweeps", noun: "sweep", key: "sweepId", unit: "points", list, detail,
    api: { list: api.sweeps, get: api.sweep, cancel: api.cancelSweep, remove: api.removeSweep },
    removal: (s) => `its ${s.progress.runs} runs`,
    draw: (sweep) => { current = sweep; draw(); },
  });
}

// ---- the form ----

function buildForm() {
  const scheme = variantSelect("sweep-scheme");
  const rows = [["weights.q1", 0.1, 1000, 10], ["weights.r", 0.1, 10, 10], ["", 0.5, 2, 3]].map((r) => fieldRow(r));
  const trials = el("input", { id: "sweep-trials", type: "number", min: 1, max: 1000, value: 200, "aria-label": "Trials" });
  const lab = el("input", { id: "sweep-lab", type: "checkbox" });
  const name = el("input", { id: "sweep-name", placeholder: "name (optional)", "aria-label": "Sweep name" });
  const error = el("p.field-error", { id: "sweep-error", role: "alert" });
  const start = el("button.primary", { id: "sweep-start", type: "submit" }, "Start sweep");
  const f = el("form.sweep-form", { id: "sweep-form", novalidate: true },
    el("h3", {}, "New sweep"),
    el("label", {}, "Variant ", scheme),
    fieldsTable(rows),
    el("label", {}, "Trials ", trials, errorFor(trials)),
    el("label.check", {}, lab, ` ${labCheckText()}`),
    name, error, start);
  const places = { key: "grid", rows, inputs: { trials }, line: error };
  f.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    showErrors(null, places);
    const body = { spec: { scheme: scheme.variant().scheme, trials: Number(trials.value) }, grid: readFields(rows),
      conditions: lab.checked ? [{}, labCondition()] : [], tags: ["sweep"] };
    if (name.value.trim()) body.name = name.value.trim();
    start.disabled = true;
    try {
      const sweep = await api.submitSweep(body);
      toast(`Sweep #${sweep.id} started: ${sweep.progress.total} points`);
      setState({ view: "sweeps", sweepId: sweep.id });
    } catch (err) {
      showErrors(err, places);
    } finally {
      start.disabled = false;
    }
  });
  return f;
}

// ---- the plots ----

const valueOf = (p) => p[colorBy];
const scaleOf = (field) => {
  const values = current.request.grid[field];
  return values && !Array.isArray(values) && values.log ? "log" : "linear";
};

function draw() {
  if (!current) return;
  const { fields, points, best, progress } = current;
  summary.replaceChildren(
    el("strong", {}, `#${current.id} ${current.name}`), ` · ${current.status} · ${progress.done}/${progress.total} points`,
    ` (${progress.runs} runs) · `,
    best
      ? el("span", { id: "sweep-best" }, "best: ", paramsLink(best.params, best.run_id),
        ` final MSE ${fmt(best.final_mse, 4)}, effort ${fmt(best.mean_effort, 4)}`)
      : el("span", { id: "sweep-best" }, "best: none yet"),
    verdict(points.filter((p) => kind(p) === "ok").map(valueOf), best,
      Object.fromEntries(fields.map((f) => [f, rangeOf(current.request.grid[f])])), "points"));
  drawHeat(fields, points, best);
  drawFront(points, best);
  drawCoords(fields, points, best);
}

function drawHeat(fields, points, best) {
  const show = fields.length >= 2 && current.request.sampling === "grid";
  plots.heat.hidden = !show;
  if (!show) return;
  const [fx, fy] = fields;
  // one cell per (x, y): the best (lowest) value over the other fields, if there are any
  const cells = heatCells(points, fx, fy, valueOf);
  const all = [...cells.values()];
  const ok = all.filter((p) => kind(p) === "ok" && valueOf(p) !== null);
  const toZ = (v) => (colorBy === "final_mse" ? Math.log10(v) : v);
  const z = ok.map((p) => toZ(valueOf(p)));
  // the colour bar says its spread, and a flat landscape stays flat: the scale spans FLAT at the least
  const s = spread(ok.map(valueOf));
  const span = s ? { cmin: toZ(s.lo), cmax: toZ(Math.max(s.hi, s.lo * (1 + FLAT))) } : {};
  const xs = [...new Set(points.map((p) => p.params[fx]))].length;
  const ys = [...new Set(points.map((p) => p.params[fy]))].length;
  const size = Math.max(6, Math.min(40, 300 / Math.max(xs, ys)));
  const trace = (subset, marker, name, extra = {}) => ({
    type: "scatter", mode: "markers", name, x: subset.map((p) => p.params[fx]), y: subset.map((p) => p.params[fy]),
    customdata: subset.map((p) => p.run_id), text: subset.map((p) => `${paramText(p)}<br>${p.status}${p.error ? `: ${p.error}` : ""}`),
    hovertemplate: "%{text}<extra></extra>", marker: { symbol: "square", size, ...marker }, ...extra });
  const traces = [
    trace(ok, { color: z, colorscale: COLORSCALE, showscale: true, line: { width: 0 }, ...span,
      colorbar: { title: { text: `${colorBy === "final_mse" ? "log10 MSE" : "trials"}${s ? `<br>spread ${percentText(s.relative)}` : ""}`,
        side: "right" }, thickness: 12, tickformat: ".4r" } },
    colorBy === "final_mse" ? "final MSE" : "trials to target",
    { text: ok.map((p) => `${paramText(p)}<br>final MSE ${fmt(p.final_mse, 4)}<br>trials to target ${p.trials_to_target ?? "–"}`) }),
    ...Object.entries(BAD).map(([k, label]) => trace(all.filter((p) => kind(p) === k),
      { symbol: "square-x-open", color: k === "failed" ? "#b3261e" : "#a05a00", line: { width: 1.5 } }, label)),
    trace(all.filter((p) => kind(p) === "ok" && valueOf(p) === null),
      { symbol: "square-open", color: "#5d6b7a" }, "target not reached"),
    trace(all.filter((p) => kind(p) === "open"), { symbol: "square-open", color: "#b9c3cf" }, "not finished"),
  ];
  if (best && cells.get(JSON.stringify([best.params[fx], best.params[fy]]))) {
    traces.push(trace([best], { symbol: "star", size: Math.max(12, size * 0.6), color: "#fff", line: { color: "#d0452a", width: 2 } },
      "best", { legendgroup: "best" }));
  }
  Plotly.react(plots.heat, traces, plotLayout({
    title: { text: fields.length > 2 ? `${fy} against ${fx} (best over the other fields)` : `${fy} against ${fx}`, font: { size: 12 } },
    xaxis: { title: { text: fx }, type: scaleOf(fx) }, yaxis: { title: { text: fy }, type: scaleOf(fy) },
    legend: { orientation: "h", y: -0.25, font: { size: 10 } },
  }), PLOT_CONFIG);
  clickable(plots.heat);
}

function drawFront(points, best) {
  const ok = points.filter((p) => kind(p) === "ok");
  const diverged = points.filter((p) => kind(p) === "diverged");
  const front = pareto(ok);
  const pts = (subset, name, marker, mode = "markers") => ({
    type: "scatter", mode, name, x: subset.map((p) => p.mean_effort), y: subset.map((p) => p.final_mse),
    customdata: subset.map((p) => p.run_id), text: subset.map(paramText),
    hovertemplate: "%{text}<br>effort %{x:.4g}, final MSE %{y:.4g}<extra></extra>", marker });
  const traces = [pts(ok, "points", { color: "#1f5fb4", size: 7, opacity: 0.7 }),
    pts(front, "Pareto front", { color: "#d0452a", size: 8 }, "lines+markers"),
    pts(diverged, "diverged", { symbol: "x", color: "#a05a00", size: 8 })];
  if (best) traces.push(pts([best], "best", { symbol: "star", size: 14, color: "#fff", line: { color: "#d0452a", width: 2 } }));
  Plotly.react(plots.front, traces, plotLayout({
    title: { text: "final MSE against mean effort", font: { size: 12 } },
    xaxis: { title: { text: "mean effort (mean u²)" }, type: axisType(ok.map((p) => p.mean_effort)) },
    yaxis: { title: { text: "final MSE" }, type: "log", exponentformat: "power", automargin: true },
    margin: { l: 80, r: 12, t: 28, b: 38 },
  }), PLOT_CONFIG);
  clickable(plots.front);
}

function drawCoords(fields, points, best) {
  plots.coords.hidden = fields.length < 3;
  if (fields.length < 3) return;
  const ok = points.filter((p) => kind(p) === "ok" && p.final_mse > 0);
  const axes = [...fields, "final_mse"];
  const scale = (f) => (f === "final_mse" ? "log" : scaleOf(f));
  const value = (p, f) => (f === "final_mse" ? p.final_mse : p.params[f]);
  const ranges = axes.map((f) => {
    const vs = ok.map((p) => value(p, f)).filter((v) => typeof v === "number").map((v) => (scale(f) === "log" ? Math.log10(v) : v));
    return [Math.min(...vs), Math.max(...vs)];
  });
  const norm = (p, i) => {
    let v = value(p, axes[i]);
    if (scale(axes[i]) === "log") v = Math.log10(v);
    const [lo, hi] = ranges[i];
    return hi > lo ? (v - lo) / (hi - lo) : 0.5;
  };
  // lines in 6 colour bands of log10 MSE (a scatter line has one colour): a trace per band, points NaN-separated
  const bands = 6, colors = ["#440154", "#414487", "#2a788e", "#22a884", "#7ad151", "#fde725"];
  const [mlo, mhi] = ranges.at(-1);
  const traces = [];
  for (let b = 0; b < bands; b++) {
    const members = ok.filter((p) => Math.min(bands - 1, Math.floor(((Math.log10(p.final_mse) - mlo) / ((mhi - mlo) || 1)) * bands)) === b);
    traces.push({ type: "scatter", mode: "lines", name: `band ${b + 1}`, showlegend: false, hoverinfo: "skip",
      x: members.flatMap(() => [...axes.keys(), null]), y: members.flatMap((p) => [...axes.map((_, i) => norm(p, i)), null]),
      line: { color: colors[bands - 1 - b], width: 1.2 }, opacity: 0.6 });
  }
  if (best && kind(best) === "ok") {
    traces.push({ type: "scatter", mode: "lines+markers", name: "best", x: [...axes.keys()], y: axes.map((_, i) => norm(best, i)),
      customdata: axes.map(() => best.run_id), line: { color: "#d0452a", width: 3 }, hovertemplate: `${paramText(best)}<extra>best</extra>` });
  }
  const ticks = axes.map((f, i) => `${f}<br>${fmt(scale(f) === "log" ? 10 ** ranges[i][0] : ranges[i][0])}–${fmt(scale(f) === "log" ? 10 ** ranges[i][1] : ranges[i][1])}`);
  Plotly.react(plots.coords, traces, plotLayout({
    title: { text: "parallel coordinates (colour: final MSE, dark = low)", font: { size: 12 } },
    xaxis: { tickvals: [...axes.keys()], ticktext: ticks, showgrid: true, zeroline: false },
    yaxis: { showticklabels: false, range: [-0.05, 1.05], zeroline: false },
    margin: { l: 20, r: 20, t: 28, b: 60 },
  }), PLOT_CONFIG);
  clickable(plots.coords);
}
