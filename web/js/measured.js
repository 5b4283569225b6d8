// Measured runs in the dashboard (issue 29): trials from a rig (streamed by `ilcrc rig bridge`, or an uploaded file),
// measured against the design of a simulated run (docs/api.md, "Measured runs"). This module holds what the other
// views ask of them: the runs table's mark, the compare view's "Measured vs simulated" preset and the style that
// sets measured curves apart, and the run detail's panel of a measured trial minus the simulation of that trial.

import { api } from "./api.js";
import { el, fmt, plotLayout, PLOT_CONFIG, AXIS_COLORS } from "./ui.js";

export const isMeasured = (run) => run?.kind === "measured";

/** The runs table's mark of a measured run: "measured" and its design run, its source on hover. */
export function measuredBadge(run) {
  if (!isMeasured(run)) return null;
  const m = run.measurement || {};
  const source = m.source?.tool === "upload" ? `an uploaded ${m.source.format?.toUpperCase() || ""} file`
    : m.source?.tool ? `${m.source.tool}${m.source.controller ? ` (${m.source.controller} controller)` : ""}` : "a rig";
  const design = run.design_run_id ? `run #${run.design_run_id}'s design` : "a design run since deleted";
  const ended = m.ended ? `; ended: ${m.ended}` : "";
  return el("span.tag.measured", { title: `trials measured against ${design}, from ${source}${ended}`,
    dataset: { design: run.design_run_id ?? "" } }, run.design_run_id ? `measured · #${run.design_run_id}` : "measured");
}

/** The spec as canonical JSON (keys sorted at every level): runs of one spec are the same design (a measured run
 * holds its design run's spec). */
export function specKey(run) {
  const canonical = (v) => (Array.isArray(v) ? v.map(canonical)
    : v && typeof v === "object" ? Object.fromEntries(Object.keys(v).sort().map((k) => [k, canonical(v[k])])) : v);
  return JSON.stringify(canonical(run.spec ?? {}));
}

/** "Measured vs simulated": the newest finished measured run, its design run and the other simulated runs of the
 * same spec; every other measured run of that spec too. */
export function measuredVsSimulated(candidates) {
  const measured = candidates.filter((r) => isMeasured(r) && r.status === "done").sort((a, b) => b.id - a.id);
  if (!measured.length) return [];
  const newest = measured[0];
  const design = candidates.find((r) => r.id === newest.design_run_id);
  const key = specKey(design || newest);
  return candidates.filter((r) => (r.id === newest.design_run_id || specKey(r) === key)
    && (isMeasured(r) ? r.status === "done" : ["done", "running"].includes(r.status)));
}

export const NO_MEASURED = "No measured run yet: stream one from a rig with `ilcrc rig bridge`, or upload a file of "
  + "measured trials (`ilcrc import FILE --design RUN`; README, “On the rig”).";

/** Whether the comparison shows measured and simulated runs together (then every curve says which it is). */
export const mixesKinds = (runs) => runs.some(isMeasured) && runs.some((r) => !isMeasured(r));

const MEASURED_DASHES = ["dot", "dash", "dashdot"];

/** A run's line among `runs`: a simulated run's solid; a measured run's dotted, or dashed, dash-dot for the second and
 * third measured run of one design (in the order of their ids), in its design's colour. */
export function kindStyle(run, runs = [run]) {
  if (!isMeasured(run)) return { dash: "solid", kind: "simulated" };
  const siblings = runs.filter((r) => isMeasured(r) && designOf(r) === designOf(run)).map((r) => r.id).sort((a, b) => a - b);
  return { dash: MEASURED_DASHES[Math.max(0, siblings.indexOf(run.id)) % MEASURED_DASHES.length], kind: "measured" };
}

/** The colour key of a run in a measured-vs-simulated comparison: its design (a measured run's design run). */
export const designOf = (run) => (isMeasured(run) && run.design_run_id ? run.design_run_id : run.id);

// ---- the run detail: a measured trial against the simulation ----

/** The run detail's panel: per axis y, u and e of the measured trial minus the design run's trial of that number. */
export function measuredPart() {
  const plot = el("div.plot.short", { id: "detail-measured", role: "img",
    "aria-label": "the measured trial minus the simulated trial of the design run", hidden: true });
  const caption = el("p.help", { id: "measured-caption", hidden: true });
  let asked = 0;
  async function show(run, k, measured) {
    const mine = ++asked;
    plot.hidden = caption.hidden = !isMeasured(run);
    if (!isMeasured(run)) return;
    if (!run.design_run_id) {
      caption.textContent = "Measured against a design run that has since been deleted: no simulation to compare with.";
      Plotly.purge(plot);
      plot.hidden = true;
      return;
    }
    let simulated;
    try { simulated = await api.trial(run.design_run_id, k); } catch (err) {
      if (mine !== asked) return;
      caption.textContent = `Trial ${k} of design run #${run.design_run_id}: ${err.message}`;
      plot.hidden = true;
      return;
    }
    if (mine !== asked) return;
    drawDifference(plot, caption, run, k, measured, simulated);
  }
  return { plot, caption, show };
}

/** max |x| (a loop: spreading a long trial into Math.max can exceed the engine's argument limit). */
function largest(x) {
  let m = 0;
  for (const v of x) m = Math.max(m, Math.abs(v));
  return m;
}

function drawDifference(plot, caption, run, k, measured, simulated) {
  const traces = [], worst = {};
  for (const [axis, sig] of Object.entries(measured.axes)) {
    const sim = simulated.axes[axis];
    if (!sim) continue;
    const t = sig.y[0].map((_, i) => +(i * measured.dt).toFixed(6));
    for (const [name, dash] of [["y", "solid"], ["e", "dot"]]) {
      sig[name].forEach((values, c) => {
        const diff = values.map((v, i) => v - sim[name][c][i]);
        worst[name] = Math.max(worst[name] || 0, largest(diff));
        const ch = sig[name].length > 1 ? `${c + 1}` : "";
        traces.push({ x: t, y: diff, type: "scatter", mode: "lines", name: `${axis.toUpperCase()}${ch} Δ${name}`,
          line: { color: AXIS_COLORS[axis] || "#555", dash, width: 1.3 } });
      });
    }
    sig.u.forEach((values, c) => { worst.u = Math.max(worst.u || 0, largest(values.map((v, i) => v - sim.u[c][i]))); });
  }
  Plotly.react(plot, traces, plotLayout({
    title: { text: `Trial ${k}: measured − simulated (design run #${run.design_run_id})`, font: { size: 12 } },
    xaxis: { title: { text: "time (s)" }, zeroline: false },
    yaxis: { title: { text: "Δ (m)" }, exponentformat: "power" },
    legend: { orientation: "v", x: 1.01, y: 1, font: { size: 10 } },
    margin: { l: 62, r: 8, t: 28, b: 36 },
  }), PLOT_CONFIG);
  caption.dataset.worstY = String(worst.y ?? "");
  caption.textContent = `Largest |measured − simulated| in trial ${k}: y ${fmt(worst.y)} m, e ${fmt(worst.e)} m, `
    + `u ${fmt(worst.u)} V (the simulation is the design run's own trial ${k}: the model, not the rig).`;
}
