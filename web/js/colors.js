// A colour per run that is the same in every view and every preset: a function of the run alone. A run of the
// paper's or the classical set (tagged "paper" or "classical") takes its scheme's colour, as the paper's
// figures colour its variants, so a variant reads the same under every condition; any other run takes a hue
// from its id (the golden angle apart from the next id's, so neighbours differ and nothing repeats at 10).
// The line style says what the view compares (dashes). Pure functions (no DOM), unit-tested under node --test.

import { schemeKey } from "./format.js";

/** Thirteen well-separated colours: the paper's seven variants, then the classical families, in the catalog's order. */
export const SCHEME_PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b",
  "#e377c2", "#7f7f7f", "#bcbd22", "#393b79", "#843c39", "#637939"];
export const DASHES = ["solid", "dash", "dot", "dashdot"];
const GOLDEN_ANGLE = 137.508;

const isSetMember = (run) => (run.tags || []).some((t) => t === "paper" || t === "classical");

/** The run's colour; `order` is the catalog's scheme keys (variants, then families). */
export function runColor(run, order) {
  const i = order.indexOf(schemeKey(run.scheme));
  if (isSetMember(run) && i >= 0) return SCHEME_PALETTE[i % SCHEME_PALETTE.length];
  const hue = Math.round((run.id * GOLDEN_ANGLE) % 360);
  const light = [38, 50, 44][run.id % 3]; // three lightnesses: hues 137.5° apart come back near after 8 ids
  return `hsl(${hue}, 68%, ${light}%)`;
}

/** The catalog's scheme keys in colour order. */
export const colorOrder = (catalog) => [...(catalog?.variants || []).map((v) => v.key), ...(catalog?.families || []).map((f) => f.family)];

/** The line style of a run's curve: with a preset's dimension, its first value solid and its second dashed;
 * grouped by condition, one style per condition (`conditions` in order of appearance); else solid, and dotted
 * for a classical baseline. */
export function dashOf(run, { dim = null, values = [], grouped = false, conditions = [] } = {}) {
  if (grouped) return DASHES[Math.max(0, conditions.indexOf(run.condition)) % DASHES.length];
  if (dim) return DASHES[Math.max(0, values.indexOf(String(run.scheme[dim])))];
  return run.scheme.family ? "dot" : "solid";
}

/** A swatch's CSS border for a plotly dash. */
export const cssDash = (dash) => ({ solid: "solid", dash: "dashed", dot: "dotted" }[dash] || "dashed");
