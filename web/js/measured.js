// Measured runs (issue 29): trials from a rig (streamed by `ilcrc rig bridge`, or an uploaded file), measured
// against the design of a simulated run (docs/api.md, "Measured runs"). What the views ask of them: the mark's
// words, the "Measured vs simulated" preset's queries and runs, the line style that sets measured curves apart,
// and a measured trial minus the simulation of that trial. Pure functions (no DOM), unit-tested under node --test.

import { fmt } from "./format.js";

export const isMeasured = (run) => run?.kind === "measured";

/** The words of a measured run's mark (null for a simulated run): "measured · #design", and on hover where the
 * trials came from and why the run ended. */
export function markOf(run) {
  if (!isMeasured(run)) return null;
  const m = run.measurement || {};
  const source = m.source?.tool === "upload" ? `an uploaded ${m.source.format?.toUpperCase() || ""} file`
    : m.source?.tool ? `${m.source.tool}${m.source.controller ? ` (${m.source.controller} controller)` : ""}` : "a rig";
  const design = run.design_run_id ? `run #${run.design_run_id}'s design` : "a design run since deleted";
  const ended = m.ended ? `; ended: ${m.ended}` : "";
  return { text: run.design_run_id ? `measured · #${run.design_run_id}` : "measured",
    title: `trials measured against ${design}, from ${source}${ended}` };
}

/** Where a run's trials come from, as the compare view's "What differs" says it. */
export const sourceText = (run) => (isMeasured(run) ? "a rig (measured)" : "the model (simulated)");

// ---- the compare preset "Measured vs simulated" ----

export const MEASURED_SHOWN = 6;

/** GET /api/runs parameters of the preset's first question: the newest finished measured runs. */
export const MEASURED_QUERY = { kind: "measured", status: "done", sort: "-id", limit: MEASURED_SHOWN };

/** The design runs the measured runs were measured against (those not deleted), as GET /api/runs `ids`. */
export const designIds = (measured) => [...new Set(measured.map((r) => r.design_run_id).filter(Boolean))].sort((a, b) => a - b);

/** The preset's runs: each measured run and its design run (the simulated run of the same spec), in id order. */
export function measuredVsSimulated(measured, designs) {
  const runs = new Map([...measured.filter(isMeasured), ...designs.filter((r) => !isMeasured(r))].map((r) => [r.id, r]));
  return [...runs.values()].sort((a, b) => a.id - b.id);
}

export const NO_MEASURED = "No measured run yet: stream one from a rig with `ilcrc rig bridge`, or upload a file of "
  + "measured trials (`ilcrc import FILE --design RUN`; README, “On the rig”).";

export const MEASURED_CAPTION = "The newest measured runs (dotted; a second and a third of one design dashed and "
  + "dash-dot) beside the simulated runs of their designs (solid), a colour per design: the simulation is the "
  + "model, the measurement the rig.";

// ---- the line style ----

/** Whether a comparison shows measured and simulated runs together (then every curve says which it is). */
export const mixesKinds = (runs) => runs.some(isMeasured) && runs.some((r) => !isMeasured(r));

/** The run whose colour a run takes in such a comparison: its design (a measured run's design run). */
export const designOf = (run) => (isMeasured(run) && run.design_run_id ? run.design_run_id : run.id);

const MEASURED_DASHES = ["dot", "dash", "dashdot"];

/** A run's line among `runs`: a simulated run's solid; a measured run's dotted, or dashed, dash-dot for the
 * second and third measured run of one design (in the order of their ids). */
export function kindStyle(run, runs = [run]) {
  if (!isMeasured(run)) return { dash: "solid", kind: "simulated" };
  const siblings = runs.filter((r) => isMeasured(r) && designOf(r) === designOf(run)).map((r) => r.id).sort((a, b) => a - b);
  return { dash: MEASURED_DASHES[Math.max(0, siblings.indexOf(run.id)) % MEASURED_DASHES.length], kind: "measured" };
}

// ---- a measured trial minus the simulation ----

/** max |x| (a loop: spreading a long trial into Math.max can exceed the engine's argument limit). */
function largest(x) {
  let m = 0;
  for (const v of x) m = Math.max(m, Math.abs(v));
  return m;
}

/** Trial `measured` minus trial `simulated` (GET /api/runs/{id}/trials/{k} bodies), per axis of both: a curve
 * per channel of Δy and Δe ({axis, signal, name, t, diff}), and the largest |Δ| of y, e and u. */
export function differences(measured, simulated) {
  const curves = [], worst = { y: 0, e: 0, u: 0 };
  for (const [axis, sig] of Object.entries(measured.axes)) {
    const sim = simulated.axes[axis];
    if (!sim) continue;
    const t = sig.y[0].map((_, i) => +(i * measured.dt).toFixed(6));
    for (const name of ["y", "e", "u"]) {
      sig[name].forEach((values, c) => {
        const diff = values.map((v, i) => v - sim[name][c][i]);
        worst[name] = Math.max(worst[name], largest(diff));
        if (name === "u") return;
        const ch = sig[name].length > 1 ? `${c + 1}` : "";
        curves.push({ axis, signal: name, name: `${axis.toUpperCase()}${ch} Δ${name}`, t, diff });
      });
    }
  }
  return { curves, worst };
}

/** The sentence under the difference panel. */
export const differenceText = (k, worst) => `Largest |measured − simulated| in trial ${k}: y ${fmt(worst.y)} m, `
  + `e ${fmt(worst.e)} m, u ${fmt(worst.u)} V (the simulation is the design run's own trial ${k}: the model, not the rig).`;
