// The run detail's error spectrum over the last trials (GET /api/runs/{id}/spectrum): per axis, the part
// that repeats from trial to trial (solid: a learning controller can still remove it) and the part that
// does not (dotted: noise, random disturbances, reset errors).

import { api } from "./api.js";
import { el, plotLayout, PLOT_CONFIG, AXIS_COLORS } from "./ui.js";

/** A plot node and a caption; `show(run)` fills them once the run has two trials stored. */
export function spectrumPart() {
  const plot = el("div.plot.short", { id: "detail-spectrum", role: "figure",
    "aria-label": "error spectrum: repeating and non-repeating parts" });
  const caption = el("p.help", { id: "spectrum-caption" });
  async function show(run) {
    let data;
    try { data = await api.spectrum(run.id); } catch (err) { caption.textContent = `error spectrum: ${err.message}`; return; }
    const traces = [];
    const shares = [];
    for (const [axis, s] of Object.entries(data.axes)) {
      s.repeating.forEach((amp, c) => {
        const name = s.repeating.length > 1 ? `${axis}${c + 1}` : axis;
        traces.push({ x: s.frequency_hz, y: amp, name: `${name} repeating`, mode: "lines",
          line: { color: AXIS_COLORS[axis], width: 1.4 } });
        traces.push({ x: s.frequency_hz, y: s.non_repeating[c], name: `${name} non-repeating`, mode: "lines",
          line: { color: AXIS_COLORS[axis], width: 1, dash: "dot" } });
        shares.push(`${name} ${(100 * s.repeating_share[c]).toFixed(0)} %`);
      });
    }
    Plotly.react(plot, traces, plotLayout({
      title: { text: `error spectrum, trials ${data.trials[0]}–${data.trials[1]}`, font: { size: 11 } },
      xaxis: { title: { text: "frequency (Hz)" } }, yaxis: { title: { text: "|E(f)| (m)" }, type: "log" },
      legend: { orientation: "h", y: -0.45, font: { size: 10 } }, margin: { l: 58, r: 12, t: 28, b: 86 },
    }), PLOT_CONFIG);
    caption.textContent = `Share of the MSE that repeats (learnable): ${shares.join(", ")}.`;
  }
  return { plot, caption, show };
}
