// Run detail: r and y, error and input of any trial (slider), MSE per trial, the error spectrum and the
// trial's rig signals (disturbance.js), the design analysis
// (closed-loop eigenvalues against the unit circle, slowest modes, ||H(e^jw)|| against 1), and the 3D view.

import { api } from "./api.js";
import { el, fmt, schemeShort, throttle, plotLayout, PLOT_CONFIG, AXIS_COLORS } from "./ui.js";
import { store, on, setState, isActive, weightsText } from "./store.js";
import { cloneIntoForm } from "./launch.js";
import { spectrumPart } from "./spectrum.js";
import { disturbancePart } from "./disturbance.js";
import { measuredBadge } from "./measured-badge.js";
import { measuredPart } from "./measured-detail.js";

/** Below the plot, under the axis title: a legend inside the axes hides the curves it names. */
const LEGEND_BELOW = { orientation: "h", x: 0, xanchor: "left", yref: "container", y: 0, yanchor: "bottom", font: { size: 10 } };
const analyses = new Map(); // run id -> {promise of the analysis report, stage, shows} (see analysisOf)
let root, parts, viewer = null, shownRun = null, metricsOf = null;
let unseenOf = {}; // axis -> the design analysis's unseen_input (ILC: the last samples, which no error of a trial sees)

export function buildDetail() {
  root = document.getElementById("view-run");
  on("state", (patch) => { if (store.view === "run" && ("runId" in patch || "view" in patch)) render(); });
  on("run", (id) => { if (store.view === "run" && id === store.runId) render(); });
  const refresh = throttle(() => refreshMetrics(), 1000);
  on("progress", ({ id }) => { if (store.view === "run" && id === store.runId) refresh(); });
  setInterval(syncViewer, VIEW_POLL_MS);
}

function skeleton(run) {
  const slider = el("input", { type: "range", id: "trial-slider", min: 1, max: 1, value: 1, step: 1,
    "aria-label": "trial", oninput: (e) => pickTrial(Number(e.target.value), false) });
  const step = (d, label) => el("button.small", { type: "button", "aria-label": label,
    onclick: () => pickTrial(Number(slider.value) + d, true) }, d < 0 ? "◀" : "▶");
  parts = {
    slider,
    trialText: el("output", { id: "trial-text", for: "trial-slider" }),
    tracking: el("div.plot", { id: "detail-tracking", role: "figure", "aria-label": "reference and output of the trial" }),
    error: el("div.plot.short", { id: "detail-error", role: "figure", "aria-label": "error of the trial" }),
    input: el("div.plot.short", { id: "detail-input", role: "figure", "aria-label": "input of the trial" }),
    mse: el("div.plot.short", { id: "detail-mse", role: "figure", "aria-label": "MSE per trial of this run" }),
    viewer: el("div.viewer", { id: "viewer-3d", "aria-label": "3D view of the gantry" }),
    viewerBar: el("div.viewer-bar", {},
      el("span.help", {}, "3D view · its Trial slider and this one move together"),
      el("span.spacer"),
      el("button.small", { type: "button", id: "viewer-larger", "aria-pressed": "false", title: "the 3D view across the page",
        onclick: (e) => setLarge(e.currentTarget.getAttribute("aria-pressed") !== "true") }, "Larger"),
      el("button.small", { type: "button", id: "viewer-fullscreen", title: "the 3D view on the whole screen (Esc to leave)",
        onclick: () => parts.viewer.requestFullscreen?.() }, "Full screen")),
    analysis: el("div.analysis", { id: "detail-analysis" }),
    spectrum: spectrumPart(),
    rig: disturbancePart(),
    measured: measuredPart(),
  };
  const s = run.summary || {};
  root.replaceChildren(
    el("div.detail-head", {},
      el("h2", {}, `#${run.id} ${run.name}`),
      el("span.status", { class: `status ${run.status}` }, run.status),
      measuredBadge(run),
      el("span", {}, schemeShort(run.scheme)),
      el("span.mono", {}, `${run.scheme.family ? "learning" : "q1/q2/r ="} ${weightsText(run)}`),
      el("span", {}, `final MSE ${fmt(s.final_mse)} · min ${fmt(s.min_mse)} · mean effort ${fmt(s.mean_effort)}`),
      run.notes ? el("span.help", {}, run.notes) : null,
      run.error ? el("span.field-error", {}, run.error) : null,
      el("span.spacer"),
      el("button.small", { type: "button", title: "copy the settings into the launch panel", onclick: () => cloneIntoForm(run) }, "Clone"),
      el("button.small", { type: "button", title: "tick this run and open the comparison",
        onclick: () => setState({ view: "compare", preset: "", selected: [...new Set([...store.selected, run.id])] }) }, "Compare")),
    el("div.trialbar", {}, el("label", { for: "trial-slider" }, "Trial"), step(-1, "previous trial"), slider,
      step(1, "next trial"), parts.trialText),
    el("div.detail-grid", {},
      el("div.signals", {}, parts.tracking, parts.error, parts.input, parts.measured.plot, parts.measured.caption),
      el("div.side", {}, parts.viewerBar, parts.viewer, parts.mse, parts.spectrum.plot, parts.spectrum.caption,
        parts.rig.picker, parts.rig.plot, parts.rig.caption)),
    el("h3", {}, "Design analysis"), parts.analysis);
}

async function render() {
  const id = store.runId;
  if (!id) {
    root.replaceChildren(el("p.empty", {}, "Open a run by clicking its name in the Runs table."));
    return;
  }
  let run = store.runs.get(id);
  try { run = await api.run(id); } catch (err) {
    if (!run) { root.replaceChildren(el("p.empty", {}, `Run #${id}: ${err.message}`)); return; }
  }
  skeleton(run);
  shownRun = run;
  unseenOf = {};
  if (store.view3d) mountViewer();
  else offerViewer();
  await refreshMetrics();
  if (run.status === "done") parts.spectrum.show(run);
  renderAnalysis(run);
}

async function refreshMetrics() {
  const run = shownRun;
  try { metricsOf = await api.metrics(run.id); } catch { return; }
  const done = metricsOf.trials_done;
  // a slider at the newest trial follows the run; elsewhere (or from the URL) it stays put
  const following = parts.tracking.data && Number(parts.slider.value) === Number(parts.slider.max);
  parts.slider.max = String(Math.max(done, 1));
  parts.slider.disabled = done === 0;
  const wanted = !following && store.trial && store.trial <= done ? store.trial : done;
  drawMse();
  if (done > 0 && (Number(parts.slider.value) !== wanted || !parts.tracking.data)) pickTrial(wanted, true);
  else if (done === 0) parts.trialText.textContent = isActive(run) ? "waiting for the first trial…" : "no trials";
}

const loadTrial = throttle(async (k, toViewer) => {
  const run = shownRun;
  let data;
  try { data = await api.trial(run.id, k); } catch (err) { parts.trialText.textContent = err.message; return; }
  if (run !== shownRun) return;
  drawSignals(data);
  parts.rig.show(run, k);
  parts.measured.show(run, k, data);
  if (toViewer) showInViewer(run, k);
}, 150);

/** Show trial k; `toViewer` false when the view chose it (it shows it already). */
function pickTrial(k, moveSlider, toViewer = true) {
  const max = Number(parts.slider.max);
  k = Math.min(Math.max(1, k), max);
  if (moveSlider) parts.slider.value = String(k);
  const mse = metricsOf?.mse?.[k - 1];
  parts.trialText.textContent = `${k} of ${max}${mse !== undefined ? ` · MSE ${fmt(mse)}` : ""}`;
  if (store.trial !== k) setState({ trial: k });
  drawMse();
  loadTrial(k, toViewer);
}

function signalTraces(data, key, withRef) {
  const traces = [];
  for (const [axis, sig] of Object.entries(data.axes)) {
    const color = AXIS_COLORS[axis] || "#555";
    const t = sig[key][0].map((_, i) => +(i * data.dt).toFixed(6));
    sig[key].forEach((y, c) => {
      const ch = sig[key].length > 1 ? `${c + 1}` : "";
      if (withRef) {
        traces.push({ x: t, y: sig.r[c], type: "scatter", mode: "lines", name: `${axis.toUpperCase()}${ch} r`,
          line: { color, dash: "dot", width: 1.2 }, opacity: 0.8 });
      }
      traces.push({ x: t, y, type: "scatter", mode: "lines", name: `${axis.toUpperCase()}${ch} ${key}`,
        line: { color, width: 1.5 } });
    });
  }
  return traces;
}

function drawSignals(data) {
  const layout = (title, ytitle, extra = {}) => plotLayout({
    title: { text: title, font: { size: 12 } },
    xaxis: { title: { text: "time (s)" }, zeroline: false },
    yaxis: { title: { text: ytitle }, exponentformat: "power" },
    legend: { orientation: "v", x: 1.01, y: 1, font: { size: 10 } },
    margin: { l: 62, r: 8, t: 28, b: 36 }, ...extra,
  });
  Plotly.react(parts.tracking, signalTraces(data, "y", true), layout(`Trial ${data.trial}: reference r (dotted) and output y`, "position (m)"), PLOT_CONFIG);
  Plotly.react(parts.error, signalTraces(data, "e", false), layout("error e = r − y", "e (m)"), PLOT_CONFIG);
  Plotly.react(parts.input, signalTraces(data, "u", false), layout(`input u${unseenText(data)}`, "u"), PLOT_CONFIG);
  parts.lastTrial = data;
}

/** ILC's drift on the input samples no error sees, against the rig's saturation default (docs/design.md 4.3). */
function unseenText(data) {
  const seen = Object.entries(data.axes).filter(([a]) => unseenOf[a]?.samples > 0).map(([a, sig]) =>
    `${a.toUpperCase()} ${fmt(Math.max(...sig.u.flatMap((c) => c.slice(-unseenOf[a].samples).map(Math.abs))), 3)}`);
  const limit = Object.values(unseenOf)[0]?.saturation_limit;
  return seen.length ? ` · |u| on the last sample${unseenOf[Object.keys(unseenOf)[0]].samples > 1 ? "s" : ""}, ` +
    `which no error sees: ${seen.join(", ")} (rig saturation ±${limit})` : "";
}

function drawMse() {
  if (!metricsOf || !metricsOf.mse.length) return;
  const k = Number(parts.slider.value);
  const x = metricsOf.mse.map((_, i) => i + 1);
  const traces = [{ x, y: metricsOf.mse, type: "scatter", mode: "lines", name: "all axes", line: { color: "#333", width: 1.6 } },
    ...Object.entries(metricsOf.axes || {}).map(([a, m]) => ({ x, y: m.mse, type: "scatter", mode: "lines",
      name: a.toUpperCase(), line: { color: AXIS_COLORS[a], width: 1, dash: "dot" } })),
    { x: [k], y: [metricsOf.mse[k - 1]], type: "scatter", mode: "markers", name: `trial ${k}`,
      marker: { color: "#e67e22", size: 9, symbol: "diamond" }, hoverinfo: "skip" }];
  Plotly.react(parts.mse, traces, plotLayout({
    title: { text: "MSE per trial (click to pick a trial)", font: { size: 12 } },
    xaxis: { title: { text: "trial" } }, yaxis: { title: { text: "MSE (m²)" }, type: "log", exponentformat: "power" },
    margin: { l: 54, r: 8, t: 28, b: 66 }, legend: LEGEND_BELOW,
  }), PLOT_CONFIG);
  if (!parts.mse.dataset.clickable) {
    parts.mse.dataset.clickable = "1";
    parts.mse.on("plotly_click", (ev) => pickTrial(Math.round(ev.points[0].x), true));
  }
}

// ---- 3D view (web/viewer.js, from the viewer) ----

/** The 3D view is loaded when asked for (it takes about a core while it plays): a button in its place until
 * then; once asked, the state (URL `3d=1`) keeps it for the next run's detail too. */
function offerViewer() {
  viewer = null;
  parts.viewerBar.hidden = true;
  parts.viewer.classList.add("asleep");
  parts.viewer.replaceChildren(el("p.viewer-offer", {},
    el("button", { type: "button", id: "viewer-show", onclick: showViewer }, "Show the 3D view"),
    el("span.help", {}, " animates the gantry through the trial shown; it takes about a processor core while it plays")));
}

function showViewer() {
  setState({ view3d: true });
  mountViewer();
  const k = Number(parts.slider.value);
  if (shownRun && !parts.slider.disabled) showInViewer(shownRun, k);
}

function mountViewer() {
  parts.viewerBar.hidden = false;
  parts.viewer.classList.remove("asleep");
  const api3d = window.ilcrcViewer;
  const port = store.health?.viewer?.port;
  if (!api3d || typeof api3d.mount !== "function" || !port) {
    parts.viewer.replaceChildren(el("p.unavailable", { id: "viewer-unavailable" },
      "3D view unavailable", el("br"), el("span.help", {}, port ? "the viewer script did not load" : "the service runs no 3D viewer")));
    viewer = null;
    return;
  }
  try {
    viewer = api3d.mount(parts.viewer, { port, url: store.health?.viewer?.url || null }) || api3d;
  } catch (err) {
    parts.viewer.replaceChildren(el("p.unavailable", {}, `3D view unavailable: ${err.message}`));
    viewer = null;
  }
}

/** Show trial k in the view: a new run (re)loads it; the same run moves it through the service, no reload. */
function showInViewer(run, k) {
  if (!viewer || run.status !== "done") return;
  let reloads = true;
  try { reloads = window.ilcrcViewer.show(run.id, k); } catch { return; /* the viewer reports its own state */ }
  if (!reloads && viewTab.open && viewTab.run === run.id && viewTab.trial !== k) moveViewer(run.id, k);
}

// One trial control: the view's Trial slider and this page's move together. Every VIEW_POLL_MS the page asks
// the service what its view shows (GET /api/viewer/tabs/{tab}); when the view's own slider moved (`moves`
// grew) the page follows it, otherwise the page's trial is the one the view is moved to.
const VIEW_POLL_MS = 500;
const viewTab = { open: false, view: null, run: null, trial: null, moves: 0 };
const moveViewer = throttle(async (run, k) => {
  try {
    Object.assign(viewTab, await api.moveViewer(window.ilcrcViewer.tab, run, k));
  } catch {
    // the view closed meanwhile, or this service wants its API token for the move: load the trial instead
    viewTab.open = false;
    if (shownRun?.id === run) window.ilcrcViewer.show(run, k, true);
  }
}, 150);

async function syncViewer() {
  const run = shownRun;
  if (store.view !== "run" || !viewer || !run || run.status !== "done" || document.hidden) return;
  let now;
  try { now = await api.viewerTab(window.ilcrcViewer.tab); } catch { return; }
  if (run !== shownRun) return;
  const moved = now.view === viewTab.view && now.moves > viewTab.moves;
  Object.assign(viewTab, now);
  if (!now.open || now.run !== run.id) return;
  const mine = Number(parts.slider.value);
  parts.viewer.dataset.trial = String(now.trial);
  if (moved && now.trial !== mine) pickTrial(now.trial, true, false);
  else if (!moved && now.trial !== mine) moveViewer(run.id, mine);
}

function setLarge(large) {
  root.querySelector(".detail-grid").classList.toggle("viewer-large", large);
  document.getElementById("viewer-larger").setAttribute("aria-pressed", String(large));
  document.getElementById("viewer-larger").textContent = large ? "Smaller" : "Larger";
  window.dispatchEvent(new Event("resize")); // the plots take their new widths
}

// ---- design analysis ----

const ANALYSIS_STAGES = {
  asking: "Reading the design analysis…",
  computing: "Designing and analysing the controller (once per run, then stored: about a second at N = 200)…",
  busy: "Waiting for a free design slot: other designs are being computed…",
};
const COMPUTING_AFTER_MS = 300; // a stored analysis answers well within this; a longer wait is a computation

/** The analysis request of a run, shared by every render of it: its promise, its stage, who shows the stage. */
function analysisOf(id) {
  let entry = analyses.get(id);
  if (!entry) {
    entry = { stage: "asking", shows: new Set() };
    const setStage = (stage) => { entry.stage = stage; entry.shows.forEach((show) => show(stage)); };
    entry.promise = api.analysis(id, setStage);
    const timer = setTimeout(() => { if (entry.stage === "asking") setStage("computing"); }, COMPUTING_AFTER_MS);
    entry.promise.finally(() => clearTimeout(timer)).catch(() => {});
    analyses.set(id, entry);
  }
  return entry;
}

function renderAnalysis(run) {
  const entry = analysisOf(run.id);
  const stage = el("span.stage", {});
  const show = (s) => { stage.textContent = ANALYSIS_STAGES[s]; };
  show(entry.stage);
  parts.analysis.replaceChildren(el("p.loading", { role: "status", "aria-live": "polite" },
    el("span.spinner", { "aria-hidden": "true" }), stage));
  entry.shows.add(show);
  entry.promise.then((report) => {
    if (run === shownRun) drawAnalysis(report);
  }, (err) => {
    analyses.delete(run.id);
    if (run === shownRun) parts.analysis.replaceChildren(el("p.field-error", {}, `Design analysis failed: ${err.message}`));
  }).finally(() => entry.shows.delete(show));
}

function drawAnalysis(report) {
  const names = Object.keys(report.axes || {});
  const pick = el("div.group", { role: "radiogroup", "aria-label": "axis of the analysis" }, el("span.label", {}, "Axis"),
    ...names.map((a, i) => el("label.seg", {}, el("input", { type: "radio", name: "analysis-axis", value: a, checked: i === 0,
      onchange: () => drawAxis(report.axes[a]) }), el("span", {}, a.toUpperCase()))));
  parts.eig = el("div.plot.square", { id: "analysis-eigs", role: "figure", "aria-label": "closed-loop eigenvalues and the unit circle" });
  parts.hplot = el("div.plot.short", { id: "analysis-h", role: "figure", "aria-label": "gain of H against 1" });
  parts.facts = el("div.facts", {});
  parts.modes = el("div.table-wrap", {});
  parts.analysis.replaceChildren(pick,
    el("div.analysis-grid", {}, parts.eig, el("div", {}, parts.hplot, parts.facts), parts.modes));
  if (names.length) drawAxis(report.axes[names[0]]);
  unseenOf = Object.fromEntries(names.filter((a) => report.axes[a].unseen_input).map((a) => [a, report.axes[a].unseen_input]));
  if (parts.lastTrial) drawSignals(parts.lastTrial);
}

/** A mode's frequency with the eigenvalue solver's round-off removed: a real mode is 0 Hz, not 2.6e-45 Hz. */
const hz = (f) => (Math.abs(f) < 1e-9 ? 0 : f);

function fact(label, value, ok) {
  return el("div.fact", { class: ok === undefined ? "fact" : ok ? "fact ok" : "fact bad" },
    el("span.label", {}, label), el("span.value", {}, value));
}

function drawAxis(a) {
  const cond = a.condition; // a classical baseline's convergence condition (docs/design.md §7)
  // a baseline has no H (condition (18) is the paper's design) and no slowest closed-loop modes; its
  // eigenvalues are those of the map it iterates, when the analysis has them (stored before it had)
  parts.hplot.hidden = parts.modes.hidden = Boolean(cond);
  parts.eig.hidden = Boolean(cond) && !a.eigenvalues?.length;
  if (!parts.eig.hidden) drawEigenvalues(a, cond);
  if (!cond) drawH(a.h);
  drawFacts(a, cond);
  if (!cond) drawModes(a);
}

function drawEigenvalues(a, cond) {
  const circle = Array.from({ length: 361 }, (_, i) => (i * Math.PI) / 180);
  const pairs = (list) => ({ x: list.map((p) => p[0]), y: list.map((p) => p[1]) });
  const eigs = pairs(a.eigenvalues || []);
  const slow = a.slowest_modes || [];
  const what = cond ? `eigenvalues of ${cond.map.replace(/ - /g, " − ").replace("gamma", "γ")}` : "closed-loop eigenvalues";
  parts.eig.setAttribute("aria-label", `${what} and the unit circle`);
  Plotly.react(parts.eig, [
    { x: circle.map(Math.cos), y: circle.map(Math.sin), type: "scatter", mode: "lines", name: "|z| = 1",
      line: { color: "#999", width: 1 }, hoverinfo: "skip" },
    { ...eigs, type: "scatter", mode: "markers", name: what,
      marker: { size: 4, color: "#1f5fb4", opacity: 0.7 }, hovertemplate: "%{x:.5f} %{y:+.5f}j<extra></extra>" },
    { x: slow.map((m) => m.re), y: slow.map((m) => m.im), type: "scatter", mode: "markers", name: "slowest modes",
      marker: { size: 9, color: "rgba(0,0,0,0)", line: { color: "#d0452a", width: 1.5 } },
      hovertemplate: "|z| = %{customdata[0]:.7f}<br>%{customdata[1]:.2f} Hz<extra></extra>",
      customdata: slow.map((m) => [m.abs, hz(m.frequency_hz)]) },
  ], plotLayout({
    title: { text: `${what[0].toUpperCase()}${what.slice(1)} (${(a.eigenvalues || []).length})`, font: { size: 12 } },
    xaxis: { title: { text: "Re z", standoff: 6 }, automargin: true, range: [-1.15, 1.15], zeroline: true, zerolinecolor: "#ddd" },
    yaxis: { title: { text: "Im z" }, range: [-1.15, 1.15], scaleanchor: "x", zeroline: true, zerolinecolor: "#ddd" },
    margin: { l: 48, r: 8, t: 28, b: 80 }, legend: LEGEND_BELOW,
  }), PLOT_CONFIG);
}

function drawH(h = { frequency_hz: [], gain: [] }) {
  const fmax = h.frequency_hz.at(-1) || 1;
  Plotly.react(parts.hplot, [
    { x: h.frequency_hz, y: h.gain, type: "scatter", mode: "lines", name: "‖H(e<sup>jω</sup>)‖", line: { color: "#1f5fb4", width: 1.6 } },
    { x: [0, fmax], y: [1, 1], type: "scatter", mode: "lines", name: "1 (condition (18))", line: { color: "#d0452a", dash: "dash", width: 1 } },
  ], plotLayout({
    title: { text: "‖H(e<sup>jω</sup>)‖ against 1", font: { size: 12 } },
    xaxis: { title: { text: "frequency (Hz)" } }, yaxis: { title: { text: "gain" }, rangemode: "tozero" },
    margin: { l: 48, r: 8, t: 28, b: 66 }, legend: LEGEND_BELOW,
  }), PLOT_CONFIG);
}

function drawFacts(a, cond) {
  const h = a.h || {};
  const lifted = a.lifted;
  const hFacts = h.skipped ? [fact("‖H‖∞", `not analysed: ${h.skipped}`)] : cond ? [] : [
    fact("‖H‖∞", `${fmt(h.hinf, 4)} at ${fmt(h.at_hz, 3)} Hz`, h.holds ? true : undefined),
    // sufficient, not necessary: the paper's own default weights miss it on the gantry and converge
    fact("condition (18): ‖H‖∞ < 1, sufficient for convergence", h.holds ? "holds"
      : "does not hold: it is sufficient, not necessary (the paper's own default weights miss it too); "
        + "the MSE per trial and, for ILC, the lifted trial map below say whether the error converges", h.holds ? true : undefined)];
  parts.facts.replaceChildren(
    ...(cond ? [
      fact(`iterated map ${cond.map}: ρ, ‖·‖`, `${fmt(cond.q_spectral_radius ?? cond.spectral_radius, 6)}, ${fmt(cond.q_norm ?? cond.norm, 4)}`, cond.converges),
      fact("converges / monotonically", `${cond.converges ? "yes" : "no"} / ${cond.monotonic ? "yes" : "no"}`, cond.converges),
    ] : []),
    ...(a.spectral_radius === undefined ? [] : [
      fact("spectral radius of the closed loop", a.spectral_radius.toFixed(7), a.spectral_radius < 1)]),
    ...hFacts,
    ...(lifted && lifted.skipped ? [fact("lifted trial map", `not analysed: ${lifted.skipped}`)] : []),
    ...(lifted && !lifted.skipped ? [
      fact("lifted trial map: spectral radius (seen by e)", fmt(lifted.error_spectral_radius, 6), lifted.converges),
      fact("lifted error map: 2-norm", fmt(lifted.error_map_norm, 6), lifted.monotonic),
      fact("error converges / monotonically", `${lifted.converges ? "yes" : "no"} / ${lifted.monotonic ? "yes" : "no"}`, lifted.converges),
    ] : []),
    ...(a.states ? [fact("states: plant / controller / closed loop", `${a.states.plant} / ${a.states.controller} / ${a.states.closed_loop}`)] : []));
}

function drawModes(a) {
  const slow = a.slowest_modes || [];
  parts.modes.replaceChildren(el("table.modes", {},
    el("caption", {}, "Slowest closed-loop modes"),
    el("thead", {}, el("tr", {}, ...[["|z|"], ["Hz", "frequency of the mode"],
      ["1/e in trials", "trials (periods of N samples) for the mode to decay by a factor e"],
      ["part", "state feedback or estimator: by separation the closed loop's poles are both"]]
      .map(([t, title]) => el("th.num", { scope: "col", title }, t)))),
    el("tbody", {}, ...slow.map((m) => el("tr", {},
      el("td.num", {}, m.abs.toFixed(7)), el("td.num", {}, fmt(hz(m.frequency_hz), 4)),
      el("td.num", {}, Number.isFinite(m.decay_samples) ? fmt(m.decay_samples / (a.n_samples || 1)) : "never"),
      el("td.num", {}, m.part === "feedback" ? "state feedback" : m.part ?? "–"))))),
    el("p.help", {}, "Modes with |z| close to 1 decay slowly: they set how many trials learning takes."));
}
