// The launch preview: what the design in the form predicts before anything runs (POST /api/designs/preview,
// docs/design.md 4.5). One request at a time, DEBOUNCE_MS after the last edit; an edit aborts the request in
// flight (AbortController), and the form is never blocked.

import { api, ApiError, fieldErrors } from "./api.js";
import { el, fmt, fmtExact, plotLayout, PLOT_CONFIG } from "./ui.js";

const DEBOUNCE_MS = 350;
const BUSY_RETRY_MS = 1000;

let box, body, status, plot, readSpec, variantWeights;
let timer = null;
let inFlight = null; // AbortController of the request on its way
let inFlightKey = ""; // the spec (JSON) it asks about
let shownFor = ""; // the spec (JSON) whose preview is shown
/** Previews answered (read by the tests) and the last answer. */
export const previewState = { answered: 0, aborted: 0, last: null };

let onVerdict = () => {}; // told the reason the spec cannot be designed, or "" once it can or has changed

/** The preview box, to be placed in the launch form; `read` gives the form's spec, `defaults` the chosen
 * variant's default weights (q1, q2, r), `verdict(reason)` is told when the service says the spec as it
 * stands cannot be designed (its DesignError's words), and "" when that no longer holds. */
export function buildPreview(read, defaults, verdict) {
  readSpec = read;
  variantWeights = defaults;
  onVerdict = verdict;
  status = el("span.preview-status", { id: "preview-status", role: "status" });
  body = el("div.preview-body", { id: "preview-body" });
  plot = el("div.preview-plot", { id: "preview-mse", role: "figure", "aria-label": "predicted MSE per trial" });
  box = el("fieldset.preview", { id: "launch-preview", "aria-live": "polite" },
    el("legend", {}, "Preview ", el("span.help", {}, "the design, before anything runs")), status, body, plot);
  return box;
}

/** Ask again DEBOUNCE_MS after the latest edit; an answer for an older spec is no longer wanted. */
export function schedulePreview() {
  const key = JSON.stringify(readSpec());
  if (key === (inFlight ? inFlightKey : shownFor)) return; // a label edit: the spec is the same
  clearTimeout(timer);
  timer = setTimeout(send, DEBOUNCE_MS);
  onVerdict(""); // the spec changed: what was said of the older one no longer holds
  if (inFlight) { inFlight.abort(); inFlight = null; previewState.aborted += 1; }
  setStatus("waiting", "");
}

function setStatus(kind, text) {
  status.className = `preview-status ${kind}`;
  status.replaceChildren(...(kind === "computing" ? [el("span.spinner", { "aria-hidden": "true" })] : []), text);
  box.dataset.state = kind;
}

async function send() {
  const spec = readSpec();
  const key = JSON.stringify(spec);
  if (key === shownFor) { setStatus("done", ""); return; }
  const controller = new AbortController();
  inFlight = controller;
  inFlightKey = key;
  setStatus("computing", "designing…");
  try {
    const answer = await api.preview(spec, controller.signal);
    if (inFlight !== controller) return;
    inFlight = null;
    shownFor = key;
    previewState.answered += 1;
    previewState.last = answer;
    setStatus("done", "");
    onVerdict("");
    show(answer, spec);
  } catch (err) {
    if (inFlight !== controller) return; // aborted by a newer edit
    inFlight = null;
    if (err instanceof ApiError && err.status === 429) {
      setStatus("busy", "the service is busy with other previews; trying again…");
      timer = setTimeout(send, BUSY_RETRY_MS);
      return;
    }
    shownFor = "";
    if (err instanceof ApiError && err.status === 401) {
      document.addEventListener("ilcrc:token", schedulePreview, { once: true });
    }
    body.replaceChildren();
    Plotly.purge(plot);
    plot.hidden = true;
    const said = err instanceof ApiError && err.status === 401
      ? "this service asks for its API token; the preview follows once it is given (at the first launch)"
      : err instanceof ApiError && err.status === 422
      ? fieldErrors(err.detail).slice(0, 2).map(({ field, msg }) => `${field}: ${msg.replace(/^Value error, /, "")}`).join("; ")
      : err.message;
    setStatus("error", `No preview: ${said}`);
    // the engine refused the design itself (not a field out of range): a run of it would only fail
    const design = err instanceof ApiError && err.status === 422 && Array.isArray(err.detail)
      ? err.detail.find((d) => d.type === "DesignError") : null;
    if (design) onVerdict(design.msg);
  }
}

/** Axes with the same design read as one group ("X Y Z"). */
function groups(axes) {
  const out = new Map();
  for (const [name, a] of Object.entries(axes)) {
    const key = JSON.stringify(a);
    if (!out.has(key)) out.set(key, { names: [], a });
    out.get(key).names.push(name.toUpperCase());
  }
  return [...out.values()];
}

const hz = (f) => (f < 1e-6 ? "0 Hz" : `${fmt(f)} Hz`);
const pct = (x) => `${Math.round(100 * x)} %`;

function ruleLine({ rule, n_samples: n }) {
  if (rule.contraction === null || rule.why_not) {
    return el("li", { dataset: { line: "rule" } },
      `Learning modes: median ×${fmt(rule.measured)} per trial (computed poles). `,
      el("span.help", {}, `The q1·N/r rule does not apply: ${rule.why_not}.`));
  }
  const agree = rule.share_on_circle >= 0.5;
  return el("li", { dataset: { line: "rule" } },
    `Learning modes contract ×${fmt(rule.contraction)} per trial: w₋ at c = q1·N/r = ${fmtExact(rule.c)} (N = ${n}); `,
    `computed median ×${fmt(rule.measured)}, ${pct(rule.share_on_circle)} of the poles on that circle`,
    agree ? "." : el("span.warn", {}, " (q2 is not small beside q1: read the computed value)."));
}

const PART = { feedback: "state feedback", estimator: "estimator" };

/** The analysis's slowest closed-loop mode (engine: analysis.closed_loop_modes), the part it is in, and what
 * it means for learning. */
function slowestLine({ slowest: s }, spec) {
  const trials = Number.isFinite(s.decay_trials) ? `${fmt(s.decay_trials)} trials to decay by 1/e` : "it does not decay";
  const reset = s.abs >= 1 && spec.scheme?.mode === "ilc"
    ? el("span.help", {}, " On the unit circle: ILC resets the plant and its estimate every trial, so this mode does not"
      + " carry over; the run's lifted trial map says whether the error converges.") : null;
  return el("li", { dataset: { line: "slowest" } },
    `Slowest closed-loop mode: |z| = ${s.abs.toFixed(7)} at ${hz(s.frequency_hz)} (${PART[s.part] ?? s.part}), `,
    `×${fmt(s.per_trial)} per trial: ${trials}. `,
    el("span.help", {}, "The run's design analysis reports the same mode (state-feedback and estimator poles together)."),
    reset);
}

const sameWeights = (given, defaults) => Boolean(defaults) && ["q1", "q2", "r"].every((k) => given?.[k] === defaults[k]);

/** ‖H‖∞ against 1. Condition (18) is sufficient, not necessary: the paper's own default weights do not meet it
 * on the gantry and converge, so a miss is a warning only where the predicted MSE does not fall either. */
function hLine({ h }, spec, defaults) {
  const head = `‖H‖∞ = ${fmt(h.hinf)} at ${hz(h.at_hz)}: `;
  if (h.holds) return el("li", { dataset: { line: "hinf" }, class: "ok" }, head, "< 1, the sufficient condition (18) holds: the error converges.");
  const paper = sameWeights(spec.weights, defaults) ? " The paper's own default weights of this variant are such a case." : "";
  const said = { falls: `the predicted MSE below falls over the ${spec.trials} trials.`,
    "does not fall": `and the predicted MSE below does not fall over the ${spec.trials} trials: this design may not converge.`,
  }[h.predicted] ?? "launch the run to see whether it converges.";
  return el("li", { dataset: { line: "hinf", predicted: h.predicted ?? "" }, class: h.predicted === "does not fall" ? "warn" : "note" },
    head, "≥ 1, condition (18) does not hold. ",
    el("span.help", {}, `It is sufficient, not necessary, so this does not mean divergence;${paper} Here ${said}`));
}

/** A classical family's convergence condition (engine: baselines, docs/design.md §7): ρ and the 2-norm of the
 * map it iterates, I − GL (8) for the lifted ILC laws (ρ < 1 converges (9), the norm < 1 monotonically), or
 * Hara's norm and the closed loop's spectral radius for the plug-in RC. */
function conditionLines({ condition: c, n_samples: n }) {
  const lifted = c.map !== "Q(I - gamma z^lead T)";
  const map = c.map.replace(/ - /g, " − ").replace("gamma", "γ");
  const rho = c.q_spectral_radius ?? c.spectral_radius, norm = c.q_norm ?? c.norm;
  const verdict = c.monotonic ? "converges monotonically" : c.converges ? "converges, not monotonically" : "does not converge";
  return [
    el("li", { dataset: { line: "rho" }, class: (lifted ? rho < 1 : c.converges) ? "ok" : "warn" },
      lifted ? `ρ(${map}) = ${fmt(rho, 6)} (N = ${n}): ${rho < 1 ? "< 1, the error converges (9)" : "≥ 1, the error does not converge (9)"}.`
        : `Closed loop: spectral radius ${fmt(c.spectral_radius, 6)}${c.spectral_radius < 1 ? " < 1, stable" : " ≥ 1, unstable"}.`),
    el("li", { dataset: { line: "norm" }, class: c.monotonic ? "ok" : "note" },
      lifted ? `‖${map}‖₂ = ${fmt(norm, 4)}: ${norm < 1 ? "< 1, the error falls every trial" : "≥ 1, the error may grow for a while before it falls"}.`
        : `Hara's condition ‖${map}‖∞ = ${fmt(norm, 4)} at ${hz(c.at_hz)}: ${norm < 1 ? "< 1" : "≥ 1"}; the family ${verdict}.`),
  ];
}

function show(answer, spec) {
  const defaults = variantWeights();
  body.replaceChildren(...groups(answer.axes).map(({ names, a }) => el("div.preview-axis", {},
    el("strong", {}, names.length === 3 ? "Axes X Y Z" : `Axis ${names.join(" ")}`),
    el("ul", {}, ...(a.condition ? conditionLines(a) : [ruleLine(a), slowestLine(a, spec), hLine(a, spec, defaults)])))));
  if (!answer.mse) {
    Plotly.purge(plot);
    plot.hidden = true;
    body.append(el("p.help", {}, `No predicted MSE curve: ${answer.mse_skipped}.`));
    return;
  }
  plot.hidden = false;
  const y = answer.mse;
  Plotly.react(plot, [{ x: y.map((_, k) => k + 1), y, type: "scatter", mode: "lines", name: "predicted MSE",
    line: { color: "#1f5fb4", width: 1.5 }, hovertemplate: "trial %{x}: %{y:.3e} m²<extra></extra>" }],
  plotLayout({
    title: { text: `Predicted MSE (${spec.trials} trials, the run as set)`, font: { size: 11 } },
    xaxis: { title: { text: "trial" } },
    yaxis: { title: { text: "MSE (m²)" }, type: "log", exponentformat: "power" },
    margin: { l: 50, r: 6, t: 22, b: 32 }, showlegend: false,
  }), { ...PLOT_CONFIG, displayModeBar: false });
}
