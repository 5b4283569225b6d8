// The compare view's plots: MSE and effort per trial of the ticked runs (Plotly), the live MSE curves grown
// from the SSE series, one MSE panel per condition when grouped, and the log axis's floor ("clip below").

import { el, fmt, schemeKey, plotLayout, PLOT_CONFIG } from "./ui.js";
import { store } from "./store.js";
import { logAxis, smoothed, trialsToTarget } from "./curves.js";
import { DASHES } from "./colors.js";
import { axisText, conditionsOf, liveOf, metrics, runLabel, selectedRuns, series, styleOf } from "./compare-data.js";
import { axesOf, axesText } from "./store.js";

// the modebar's own image button would save a plot without its legend (the chips): Export does it instead
export const COMPARE_CONFIG = { ...PLOT_CONFIG, modeBarButtonsToRemove: [...PLOT_CONFIG.modeBarButtonsToRemove, "toImage"] };

const liveDrawn = new Map(); // run id -> {index, n}: its MSE trace drawn from the SSE series, with n points
export const plots = {};

export function plotElements() {
  plots.mse = el("div.plot", { id: "compare-mse", role: "figure", "aria-label": "MSE per trial of the ticked runs" });
  plots.effort = el("div.plot", { id: "compare-effort", role: "figure", "aria-label": "control effort per trial" });
  return plots;
}

function traces(what) {
  const out = [], marks = [];
  const unit = what === "mse" ? "m²" : "mean u²";
  for (const run of selectedRuns()) {
    const live = what === "mse" ? liveOf(run) : undefined;
    const raw = live ? [...live.y] : series(metrics.get(run.id), what);
    if (!raw || !raw.length) continue;
    const x = live ? [...live.x] : raw.map((_, k) => k + 1);
    const y = what === "mse" ? smoothed(raw, store.smooth) : raw;
    // a smoothed curve is redrawn whole: only the raw live curve grows in place
    if (live && !store.smooth) liveDrawn.set(run.id, { index: out.length, n: raw.length });
    const { color, dash } = styleOf(run);
    const name = runLabel(run);
    out.push({ x, y, type: "scatter", mode: "lines", name, line: { color, dash, width: 1.6 },
      hovertemplate: `${name}: %{y:.4e} ${unit}<extra></extra>` });
    const hit = what === "mse" && store.target && !live ? trialsToTarget(raw, store.target) : null;
    if (hit) {
      marks.push({ x: [hit], y: [y[hit - 1]], type: "scatter", mode: "markers", showlegend: false, hoverinfo: "skip",
        name: `${name}: target at trial ${hit}`, marker: { symbol: "diamond", size: 9, color, line: { color: "#fff", width: 1 } } });
    }
  }
  return [...out, ...marks];
}

/** Append the trials reported since the last redraw to the live MSE curves; false when a new live curve needs
 * the whole plot drawn again. */
export function growLive() {
  const runs = selectedRuns();
  if (runs.some((r) => !liveDrawn.has(r.id) && liveOf(r)?.x.length)) return false;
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
  return true;
}

/** The MSE axis: log with its floor ("clip below", curves.js), or linear; and the note naming clipped curves. */
function mseAxis(data) {
  if (store.scale !== "log") return { axis: { type: "linear" }, note: null };
  const { range, floor, below } = logAxis(data.filter((t) => t.mode === "lines"), store.clip);
  const note = below.length ? {
    text: `clipped below ${fmt(floor, 2)}: ${below.map((c) => `${c.name.split(" ")[0]} (to ${fmt(c.low, 2)})`).join(", ")}`,
    xref: "paper", yref: "paper", x: 0, y: 0, xanchor: "left", yanchor: "bottom", showarrow: false,
    font: { size: 10, color: "#a05a00" }, bgcolor: "rgba(255,255,255,0.85)" } : null;
  return { axis: { type: "log", ...(range ? { range, autorange: false } : { autorange: true }) }, note };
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

/** Both plots of the ticked runs `runs`, from scratch. */
export function drawPlots(runs) {
  const annotations = absenceNotes(runs);
  liveDrawn.clear();
  const extra = [store.smooth && `EMA α = ${store.smooth} on log MSE`, store.target && `◆ first MSE < ${store.target} × trial 1`]
    .filter(Boolean).join(" · ");
  const mse = traces("mse");
  const { axis, note } = mseAxis(mse);
  Plotly.react(plots.mse, mse, plotLayout({
    title: { text: `MSE per trial (${axisText()})${extra ? `<br><span style="font-size:10px">${extra}</span>` : ""}`,
      font: { size: 12 } }, hovermode: "x unified",
    xaxis: { title: { text: "trial" }, zeroline: false },
    yaxis: { title: { text: "MSE (m²)" }, exponentformat: "power", ...axis },
    showlegend: false, annotations: note ? [...annotations, note] : annotations,
    margin: { l: 62, r: 8, t: extra ? 40 : 28, b: 38 },
  }), COMPARE_CONFIG);
  Plotly.react(plots.effort, traces("effort"), plotLayout({
    title: { text: `Control effort per trial (${axisText()})`, font: { size: 12 } }, hovermode: "x unified",
    xaxis: { title: { text: "trial" }, zeroline: false },
    yaxis: { title: { text: "effort (mean u²)" }, exponentformat: "power" },
    showlegend: false, annotations,
    margin: { l: 62, r: 8, t: 28, b: 38 },
  }), COMPARE_CONFIG);
}

/** Grouped by condition: one MSE panel per condition, its runs in their own colours, a line style per
 * condition (the panels' elements, drawn once attached). */
export function conditionPanels(runs) {
  const conditions = conditionsOf(runs);
  const panels = conditions.map((c, i) => el("div.plot.panel", { id: `compare-condition-${i}`, role: "figure",
    "aria-label": `MSE per trial under ${c}`, dataset: { condition: c } }));
  const draw = () => conditions.forEach((c, i) => {
    const mine = runs.filter((r) => r.condition === c);
    const data = mine.map((r) => {
      const y = series(metrics.get(r.id), "mse") || [];
      return { x: y.map((_, k) => k + 1), y: smoothed(y, store.smooth), type: "scatter", mode: "lines", name: runLabel(r),
        line: { color: styleOf(r).color, width: 1.4, dash: DASHES[i % DASHES.length] },
        hovertemplate: `#${r.id} ${schemeKey(r.scheme)}: %{y:.4e} m²<extra></extra>` };
    });
    const { axis } = mseAxis(data);
    Plotly.react(panels[i], data, plotLayout({
      title: { text: `${c} (${mine.length} run${mine.length > 1 ? "s" : ""})`, font: { size: 11 } },
      xaxis: { title: { text: "trial" }, zeroline: false },
      yaxis: { title: { text: "MSE (m²)" }, exponentformat: "power", ...axis },
      showlegend: false, margin: { l: 58, r: 8, t: 26, b: 36 },
    }), COMPARE_CONFIG);
  });
  return { panels, draw };
}
