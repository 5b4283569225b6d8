// The run detail's panel of a measured run: per axis y and e of the shown trial minus the design run's trial of
// that number (measured.js differences), and the largest differences of y, e and u under it.

import { api } from "./api.js";
import { el, plotLayout, PLOT_CONFIG, AXIS_COLORS } from "./ui.js";
import { differenceText, differences, isMeasured } from "./measured.js";

export function measuredPart() {
  const plot = el("div.plot.short", { id: "detail-measured", role: "figure",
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
    draw(plot, caption, run, k, differences(measured, simulated));
  }
  return { plot, caption, show };
}

function draw(plot, caption, run, k, { curves, worst }) {
  const traces = curves.map((c) => ({ x: c.t, y: c.diff, type: "scatter", mode: "lines", name: c.name,
    line: { color: AXIS_COLORS[c.axis] || "#555", dash: c.signal === "e" ? "dot" : "solid", width: 1.3 } }));
  Plotly.react(plot, traces, plotLayout({
    title: { text: `Trial ${k}: measured − simulated (design run #${run.design_run_id})`, font: { size: 12 } },
    xaxis: { title: { text: "time (s)" }, zeroline: false },
    yaxis: { title: { text: "Δ (m)" }, exponentformat: "power" },
    legend: { orientation: "v", x: 1.01, y: 1, font: { size: 10 } },
    margin: { l: 62, r: 8, t: 28, b: 36 },
  }), PLOT_CONFIG);
  caption.dataset.worstY = String(worst.y);
  caption.textContent = differenceText(k, worst);
}
