// The Tunings tab: start a tuning (a variant, the space of fields to search, the objective, an optional
// effort budget and the lab condition, evaluations and seed; POST /api/tunings, docs/api.md), list the
// tunings, and show one: the best-so-far curve (the objective of each evaluation as a dot, infeasible ones
// open, failed ones as crosses below the lowest value since they have none, the lowest feasible value so far
// as a step line), the table of evaluations with their runs, and "Launch with these weights", which fills
// the launch panel with the tuning's base spec and the best evaluation's params. Live: polled while it runs.

import { api } from "./api.js";
import { el, fmt, fmtExact, plotLayout, PLOT_CONFIG, toast } from "./ui.js";
import { setState } from "./store.js";
import { fillForm } from "./launch.js";
import { evaluationKind as kind, rangeOf, setPath } from "./study-scores.js";
import { labCondition, labCheckText, clickable, errorFor, fieldRow, fieldsTable, openRun, paramsLink, paramText, readFields, showErrors,
  studyTab, variantSelect, verdict } from "./studies.js";

/** What each objective's value is, as the curve shows it (studies/objective.py: "final_mse" is told to Optuna
 * as log10 MSE, shown here as the MSE on a log axis; a weighted sum can be negative, so its axis is linear). */
const OBJECTIVES = {
  final_mse: { text: "final MSE", axis: "final MSE (m²)", log: true, shown: (v) => 10 ** v },
  trials_to_target: { text: "trials to target", axis: "trials to target", log: true, shown: (v) => v },
  weighted: { text: "weighted sum", axis: "a·log10 MSE + b·mean u² + c·trials", log: false, shown: (v) => v },
};
const WEIGHTED = [["final_mse", "a: log10 MSE", 1], ["mean_effort", "b: mean u²", 0.1], ["trials_to_target", "c: trials", 0]];
const KINDS = { ok: "complete", infeasible: "infeasible", failed: "failed", open: "open" };

let plot, table, summary, current = null; // the tuning shown, as GET /api/tunings/{id} gives it

export function buildTunings() {
  const root = document.getElementById("view-tunings");
  const list = el("div.table-wrap.sweep-list", { id: "tuning-list" });
  summary = el("div.sweep-summary", { id: "tuning-summary" });
  plot = el("div.plot.sweep-plot", { id: "tuning-curve", role: "figure", "aria-label": "objective against evaluation" });
  table = el("div.table-wrap.tuning-evals", { id: "tuning-evals" });
  const detail = el("div.sweep-detail", { id: "tuning-detail", hidden: true }, summary, plot, table);
  root.replaceChildren(el("div.sweep-top", {}, buildForm(), list), detail);
  studyTab({
    view: "tunings", noun: "tuning", key: "tuningId", unit: "evaluations", list, detail,
    api: { list: api.tunings, get: api.tuning, cancel: api.cancelTuning, remove: api.removeTuning },
    removal: () => "the runs of its evaluations",
    draw: (tuning) => { current = tuning; draw(); },
  });
}

// ---- the form ----

function numberInput(id, label, value, attrs = {}) {
  return el("input", { id, type: "number", step: "any", value, "aria-label": label, ...attrs });
}

function buildForm() {
  const scheme = variantSelect("tuning-scheme");
  const rows = [["weights.q1", 0.1, 1000], ["weights.q2", 0.01, 1], ["", 0.5, 2]].map((r) => fieldRow(r, { points: false }));
  const objective = el("select", { id: "tuning-objective", "aria-label": "Objective" },
    ...Object.entries(OBJECTIVES).map(([value, o]) => el("option", { value }, o.text)));
  const weights = WEIGHTED.map(([metric, label, value]) => ({ metric, input: numberInput(`tuning-w-${metric}`, label, value) }));
  const weighted = el("div.tuning-weights", { id: "tuning-weighted", hidden: true },
    ...weights.map(({ metric, input }) => el("label", {}, `${WEIGHTED.find((w) => w[0] === metric)[1]} `, input)));
  objective.addEventListener("change", () => { weighted.hidden = objective.value !== "weighted"; });
  const budget = numberInput("tuning-budget", "Effort budget", "", { min: 0, placeholder: "none" });
  const lab = el("input", { id: "tuning-lab", type: "checkbox" });
  const evaluations = numberInput("tuning-evaluations", "Evaluations", 20, { min: 1, max: 200, step: 1 });
  const seed = numberInput("tuning-seed", "Seed", 0, { min: 0, step: 1 });
  const trials = numberInput("tuning-trials", "Trials", 200, { min: 1, max: 1000, step: 1 });
  const name = el("input", { id: "tuning-name", placeholder: "name (optional)", "aria-label": "Tuning name" });
  const error = el("p.field-error", { id: "tuning-error", role: "alert" });
  const start = el("button.primary", { id: "tuning-start", type: "submit" }, "Start tuning");
  const form = el("form.sweep-form", { id: "tuning-form", novalidate: true },
    el("h3", {}, "New tuning ", el("span.help", {}, "Optuna TPE, seeded; each evaluation is a run per condition")),
    el("label", {}, "Variant ", scheme),
    fieldsTable(rows, { points: false }),
    el("label", {}, "Minimise ", objective), weighted,
    el("label", { title: "feasible only if the worst case's mean effort is at most this" },
      "Effort budget (mean u²) ", budget, errorFor(budget)),
    el("label.check", {}, lab, ` ${labCheckText()}`),
    el("div.tuning-counts", {}, el("label", {}, "Evaluations ", evaluations, errorFor(evaluations)),
      el("label", {}, "Seed ", seed, errorFor(seed)), el("label", {}, "Trials ", trials, errorFor(trials))),
    name, error, start);
  const places = { key: "space", rows, inputs: { "budget.mean_effort": budget, evaluations, seed, trials }, line: error };
  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    showErrors(null, places);
    const body = {
      spec: { scheme: scheme.variant().scheme, trials: Number(trials.value) },
      space: readFields(rows),
      objective: objective.value !== "weighted" ? objective.value
        : Object.fromEntries(weights.filter(({ input }) => Number(input.value)).map(({ metric, input }) => [metric, Number(input.value)])),
      budget: budget.value.trim() ? { mean_effort: Number(budget.value) } : {},
      conditions: lab.checked ? [{}, labCondition()] : [],
      evaluations: Number(evaluations.value),
      seed: Number(seed.value),
      tags: ["tuning"],
    };
    if (name.value.trim()) body.name = name.value.trim();
    start.disabled = true;
    try {
      const tuning = await api.submitTuning(body);
      toast(`Tuning #${tuning.id} started: ${tuning.progress.total} evaluations`);
      setState({ view: "tunings", tuningId: tuning.id });
    } catch (err) {
      showErrors(err, places);
    } finally {
      start.disabled = false;
    }
  });
  return form;
}

// ---- the tuning shown ----

const objectiveOf = (request) => OBJECTIVES[typeof request.objective === "string" ? request.objective : "weighted"];

function scoredText(request) {
  if (request.scored_on !== null && request.scored_on !== undefined) return `condition ${request.scored_on}'s run`;
  return request.conditions.length > 1 ? "worst case over the conditions" : "";
}

function draw() {
  if (!current) return;
  const { progress, best } = current;
  const launch = el("button.primary", { type: "button", id: "tuning-launch", disabled: !best, onclick: launchBest,
    title: best ? "fill the launch panel with the tuning's base spec and the best evaluation's params" : "no feasible evaluation yet" },
  "Launch with these weights");
  const objective = objectiveOf(current.request);
  summary.replaceChildren(
    el("strong", {}, `#${current.id} ${current.name}`),
    ` · ${current.status} · ${progress.done}/${progress.total} evaluations · `,
    best
      ? el("span", { id: "tuning-best" }, `best: evaluation ${best.number + 1}, `, paramsLink(best.params, best.run_ids[0]),
        ` ${objective.text} ${fmt(objective.shown(best.value), 4)} `)
      : el("span", { id: "tuning-best" }, "best: none yet "),
    launch,
    // a weighted sum may be negative or zero: its spread as a ratio means nothing
    verdict(objective.log ? current.evaluations.filter((e) => kind(e) === "ok").map((e) => objective.shown(e.value)) : [], best,
      Object.fromEntries(current.fields.map((f) => [f, rangeOf(current.request.space[f])])), "evaluations"));
  drawCurve(objective);
  drawTable(objective);
}

function drawCurve(objective) {
  const { evaluations, best, best_so_far: bestSoFar, request } = current;
  const x = (e) => e.number + 1;
  const dots = (subset, name, marker, extra = {}) => ({
    type: "scatter", mode: "markers", name, x: subset.map(x), y: subset.map((e) => objective.shown(e.value)),
    customdata: subset.map((e) => e.run_ids[0]), text: subset.map((e) => `evaluation ${x(e)}<br>${paramText(e)}`),
    hovertemplate: `%{text}<br>${objective.text} %{y:.4g}<extra>${name}</extra>`, marker, ...extra });
  const failed = evaluations.filter((e) => kind(e) === "failed");
  // a failed evaluation has no value: a cross below the lowest value plotted, its reason on hover
  const values = evaluations.filter((e) => e.value !== null).map((e) => objective.shown(e.value)).filter((v) => !objective.log || v > 0);
  const [lo, hi] = values.length ? [Math.min(...values), Math.max(...values)] : [objective.log ? 1 : 0, objective.log ? 1 : 0];
  const bottom = objective.log ? lo / 3 : lo - 0.08 * (hi - lo || Math.abs(lo) || 1);
  const traces = [
    { type: "scatter", mode: "lines", name: "best so far", x: evaluations.map(x),
      y: bestSoFar.map((v) => (v === null ? null : objective.shown(v))), line: { shape: "hv", color: "#d0452a", width: 2 },
      hoverinfo: "skip" },
    dots(evaluations.filter((e) => kind(e) === "ok"), "evaluations", { color: "#1f5fb4", size: 8 }),
    dots(evaluations.filter((e) => kind(e) === "infeasible"), "infeasible", { symbol: "circle-open", color: "#a05a00", size: 9, line: { width: 1.5 } }),
    { type: "scatter", mode: "markers", name: "failed", x: failed.map(x), y: failed.map(() => bottom),
      customdata: failed.map((e) => e.run_ids[0]), text: failed.map((e) => `evaluation ${x(e)}<br>${paramText(e)}<br>${e.error ?? "failed"}`),
      hovertemplate: "%{text}<extra>failed</extra>", marker: { symbol: "x-thin-open", color: "#b3261e", size: 10, line: { width: 2 } } },
  ];
  if (best) traces.push(dots([best], "best", { symbol: "star", size: 15, color: "#fff", line: { color: "#d0452a", width: 2 } }));
  const scored = scoredText(request);
  Plotly.react(plot, traces, plotLayout({
    title: { text: `${objective.text} of each evaluation and the best so far${scored ? ` (${scored})` : ""}`, font: { size: 12 } },
    xaxis: { title: { text: "evaluation" }, range: [0.5, current.progress.total + 0.5], zeroline: false },
    yaxis: { title: { text: objective.axis }, type: objective.log ? "log" : "linear", exponentformat: "power", automargin: true,
      ...(objective.log ? {} : { tickformat: ".4g" }) },
    legend: { orientation: "h", y: -0.22, font: { size: 10 } },
  }), PLOT_CONFIG);
  clickable(plot);
}

function drawTable(objective) {
  const { evaluations, best, fields } = current;
  const head = ["#", ...fields, `objective: ${objective.text}`, "final MSE (m²)", "mean effort (mean u²)", "trials to target", "state", "runs"];
  const runLinks = (e) => e.run_ids.map((id) => (id === null ? el("span.help", {}, "deleted ")
    : el("button.link", { type: "button", dataset: { run: id }, onclick: () => openRun(id) }, `#${id} `)));
  const rows = evaluations.map((e) => el("tr", { dataset: { evaluation: e.number }, class: best?.number === e.number ? "best" : "" },
    el("td.num", {}, String(e.number + 1)),
    ...fields.map((f) => el("td.num.mono", { title: fmtExact(e.params[f]) }, typeof e.params[f] === "number" ? fmt(e.params[f], 4) : fmtExact(e.params[f]))),
    el("td.num", {}, e.value === null ? "–" : fmt(objective.shown(e.value), 4)),
    el("td.num", {}, fmt(e.final_mse)),
    el("td.num", {}, fmt(e.mean_effort)),
    el("td.num", {}, e.trials_to_target ?? "–"),
    el("td", { title: e.error ?? (kind(e) === "infeasible" ? "outside a constraint: unstable, diverged or over the budget" : "") },
      el("span", { class: `status ${kind(e) === "ok" ? "done" : kind(e) === "open" ? "running" : kind(e) === "failed" ? "failed" : "cancelled"}` },
        KINDS[kind(e)])),
    el("td", {}, ...runLinks(e))));
  const scrolled = table.scrollTop; // redrawn on every poll: the reader keeps their place
  table.replaceChildren(el("table", {}, el("thead", {}, el("tr", {}, ...head.map((h) => el("th", {}, h)))), el("tbody", {}, ...rows)),
    evaluations.length ? "" : el("p.empty", {}, "No evaluations yet."));
  table.scrollTop = scrolled;
}

// ---- launch with these weights ----

function launchBest() {
  const { request, best } = current;
  if (!best) return;
  const spec = structuredClone(request.spec);
  for (const [path, value] of Object.entries(best.params)) setPath(spec, path, value);
  fillForm(spec, { scheme: request.scheme, name: `${current.name} best`, tags: request.tags.filter((t) => t !== "tuning"),
    note: `Tuning #${current.id}'s best evaluation (${best.number + 1}) on its base spec: review, then launch. ` });
  toast(`The best weights of tuning #${current.id} are in the launch panel: review and launch`);
}
