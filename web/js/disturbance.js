// The run detail's rig signals of the shown trial (GET /api/runs/{id}/rig/{k}, regenerated from the spec's
// seeds and the stored signals), one axis at a time: what acts on it beside the drive (the repeating and random
// input disturbances, friction; left axis, input units), the measurement noise (white, coloured, the encoder's
// rounding; right axis, µm), the samples at which the drive saturated, and ILC's reset error. A disturbance
// that changes from trial to trial is what no internal model learns; the spectrum beside it says how much of
// the error that leaves.

import { api } from "./api.js";
import { el, fmt, plotLayout, PLOT_CONFIG, AXIS_COLORS } from "./ui.js";

const INPUT = [ // [key, label, dash]: signals in input units (after the drive)
  ["disturbance", "d (repeating)", "solid"], ["random_disturbance", "random d", "dot"], ["friction", "friction", "dash"]];
const rms = (xs) => Math.sqrt(xs.reduce((s, x) => s + x * x, 0) / (xs.length || 1));
const nonzero = (rows) => rows.some((row) => row.some((x) => x !== 0));

/** A picker, a plot node and a caption; `show(run, k)` fills them for trial k (stored). */
export function disturbancePart() {
  const plot = el("div.plot", { id: "detail-rig", role: "figure",
    "aria-label": "rig signals of the trial: disturbances, friction, measurement noise, saturation" });
  const picker = el("div.group", { id: "rig-axis", role: "radiogroup", "aria-label": "axis of the rig signals", hidden: true });
  const caption = el("p.help", { id: "rig-caption" });
  let asked = null, data = null, axis = null;
  async function show(run, k) {
    asked = `${run.id}/${k}`;
    let body;
    try { body = await api.rig(run.id, k); } catch (err) { caption.textContent = `rig signals: ${err.message}`; return; }
    if (asked !== `${run.id}/${k}`) return; // a newer trial was asked meanwhile
    data = body;
    const names = Object.keys(data.axes);
    plot.hidden = picker.hidden = !names.length;
    if (!names.length) {
      caption.textContent = data.measured
        ? "Measured on a rig: what acted on it there is not known here (only its y, u and e are stored)."
        : "No rig effects: nothing acts on this run beside its reference and its spec's disturbance.";
      return;
    }
    if (!names.includes(axis)) axis = names.includes("y") ? "y" : names[0];
    picker.replaceChildren(el("span.label", {}, "Rig signals of axis"), ...names.map((a) => el("label.seg", {},
      el("input", { type: "radio", name: "rig-axis", value: a, checked: a === axis, onchange: () => { axis = a; draw(); } }),
      el("span", {}, a.toUpperCase()))));
    draw();
  }
  function draw() {
    const s = data.axes[axis];
    const color = AXIS_COLORS[axis] || "#555";
    const t = s.noise[0].map((_, i) => +(i * data.dt).toFixed(6));
    const name = (c, n) => `${axis.toUpperCase()}${n > 1 ? c + 1 : ""}`;
    const traces = [];
    for (const [key, label, dash] of INPUT) {
      if (!s[key] || !nonzero(s[key])) continue;
      s[key].forEach((y, c) => traces.push({ x: t, y, type: "scatter", mode: "lines", name: `${name(c, s[key].length)} ${label}`,
        line: { color: key === "friction" ? "#8c564b" : color, dash, width: key === "random_disturbance" ? 1.6 : 1.2 } }));
    }
    s.noise.forEach((_, c) => {
      const y = s.noise[c].map((v, i) => 1e6 * (v + s.coloured_noise[c][i] + (s.quantisation ? s.quantisation[c][i] : 0)));
      if (y.some((v) => v !== 0)) {
        traces.push({ x: t, y, type: "scatter", mode: "lines", name: `${name(c, s.noise.length)} noise (µm)`, yaxis: "y2",
          line: { color: "#7f7f7f", width: 0.8 }, opacity: 0.6 });
      }
    });
    const sat = s.saturated ? s.saturated[0].map((_, i) => s.saturated.some((row) => row[i])) : [];
    const at = t.filter((_, i) => sat[i]);
    if (at.length) {
      traces.push({ x: at, y: at.map(() => 0), type: "scatter", mode: "markers", name: `${axis.toUpperCase()} saturated`,
        marker: { color: "#d0452a", symbol: "line-ns-open", size: 12 } });
    }
    const notes = [];
    if (s.random_disturbance && nonzero(s.random_disturbance)) notes.push(`random d rms ${fmt(rms(s.random_disturbance.flat()))}`);
    if (s.friction) notes.push(`friction rms ${fmt(rms(s.friction.flat()))}`);
    if (s.saturated) notes.push(`saturated at ${at.length} of ${t.length} samples`);
    if (s.reset_error) {
      notes.push(`reset error ${s.reset_error.position.map((p) => `${fmt(p * 1e6)} µm`).join(", ")}, `
        + `${s.reset_error.velocity.map((v) => `${fmt(v * 1e3)} mm/s`).join(", ")}`);
    }
    Plotly.react(plot, traces, plotLayout({
      title: { text: `rig signals, trial ${data.trial}`, font: { size: 11 } },
      xaxis: { title: { text: "time (s)" } }, yaxis: { title: { text: "input units" }, exponentformat: "power" },
      yaxis2: { title: { text: "noise (µm)" }, overlaying: "y", side: "right", showgrid: false, zeroline: false },
      legend: { orientation: "h", x: 0, xanchor: "left", yref: "container", y: 0, yanchor: "bottom", font: { size: 10 } },
      margin: { l: 58, r: 50, t: 28, b: 112 },
    }), PLOT_CONFIG);
    caption.textContent = `${axis.toUpperCase()}: ${notes.join(" · ") || "measurement only"}. `
      + "Dotted: the disturbance that changes every trial (not learnable).";
  }
  return { picker, plot, caption, show };
}
