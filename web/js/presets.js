// The compare view's presets: which runs each one shows, from the sets the server keeps (GET /api/runs/newest:
// the newest run of each scheme tagged "paper", and of each family tagged "classical"), and what an empty or
// partial preset lacks. Pure functions (no DOM), unit-tested under node --test.

import { plural, schemeKey } from "./format.js";
import { MEASURED_CAPTION } from "./measured.js";

export const PRESETS = {
  "ilc-rc": { label: "ILC vs RC", dim: "mode", values: { ilc: "ILC", rc: "RC" } },
  models: { label: "One vs two models", dim: "models", values: { 1: "1 model", 2: "2 models" } },
  "error-path": { label: "Current vs previous error", dim: "error_path", values: { current: "current", previous: "previous" } },
  paper: { label: "All seven", dim: null },
  classical: { label: "Paper vs classical", dim: null },
  measured: { label: "Measured vs simulated", dim: null, measured: true }, // its runs: measured.js
};

/** The tag of each set and the launch button that makes it. */
export const SETS = {
  paper: { tag: "paper", button: "paper-btn", make: "Run the paper set" },
  classical: { tag: "classical", button: "classical-btn", make: "Run the classical set" },
};

/** The sets preset `key` draws from. */
export const setsOf = (key) => (key === "classical" ? ["paper", "classical"] : ["paper"]);

/** GET /api/runs/newest parameters of a set (grouped: the newest of each scheme under each condition). */
export const setQuery = (set, grouped) => ({ tag: SETS[set].tag, ...(grouped ? { by_condition: true } : {}) });

/** A set's runs that are what its caption says: the paper's variants are internal-model runs, the classical
 * baselines runs of a family (a run tagged "paper" that is a baseline is neither). */
export const members = (set, runs) => runs.filter((r) => (set === "paper" ? !r.scheme.family : Boolean(r.scheme.family)));

/** The scheme's two choices other than `dim`, and the condition when grouped: runs with equal keys are a pair. */
export const otherChoices = (run, dim, grouped = false) => ["mode", "models", "error_path"].filter((k) => k !== dim)
  .map((k) => run.scheme[k]).join("/") + (grouped ? `|${run.condition}` : "");

/** The runs preset `key` shows of `sets` ({paper: runs, classical: runs}, each the newest of its schemes): every
 * member for "All seven" and "Paper vs classical", else the pairs of paper runs that differ only in the
 * preset's dimension. In id order. */
export function presetRuns(key, sets, grouped = false) {
  const { dim } = PRESETS[key];
  const paper = members("paper", sets.paper || []);
  const runs = key === "classical" ? [...paper, ...members("classical", sets.classical || [])] : paper;
  if (!dim) return runs.sort((a, b) => a.id - b.id);
  const pairs = new Map();
  for (const r of runs) {
    const other = otherChoices(r, dim, grouped);
    if (!pairs.has(other)) pairs.set(other, []);
    pairs.get(other).push(r);
  }
  return [...pairs.values()].filter((g) => new Set(g.map((r) => r.scheme[dim])).size > 1).flat().sort((a, b) => a.id - b.id);
}

/** What each set of preset `key` lacks: the variants (keys) or families the catalog offers that the set has no
 * run of (under any condition). */
export function missingOf(key, sets, catalog) {
  const expected = { paper: catalog.variants.map((v) => v.key), classical: (catalog.families || []).map((f) => f.family) };
  const out = {};
  for (const set of setsOf(key)) {
    const have = new Set(members(set, sets[set] || []).map((r) => schemeKey(r.scheme)));
    out[set] = expected[set].filter((k) => !have.has(k));
  }
  return out;
}

/** The line under the presets when preset `key` lacks runs ("" when it lacks none), and the sets to offer to make.
 * `shown`: how many runs the preset shows. */
export function missingText(key, sets, catalog, shown) {
  const missing = missingOf(key, sets, catalog);
  const lacking = setsOf(key).filter((set) => missing[set].length);
  if (!lacking.length) return { text: "", make: [] };
  const what = lacking.map((set) => {
    const total = set === "paper" ? catalog.variants.length : (catalog.families || []).length;
    const has = total - missing[set].length;
    return has === 0 ? `no run is tagged “${SETS[set].tag}” yet`
      : `the “${SETS[set].tag}” runs have ${has} of the ${total}, without ${missing[set].join(", ")} (not run, or failed)`;
  }).join("; ");
  const head = shown ? `${PRESETS[key].label} shows the ${plural(shown, "run")} it has: ` : "No runs for this preset yet: ";
  return { text: `${head}${what}.`, make: lacking };
}

/** What the preset's runs are, said above the plots. */
export function presetCaption(key, grouped) {
  const p = PRESETS[key];
  if (!p) return "";
  if (p.measured) return MEASURED_CAPTION;
  const style = grouped ? "" : p.dim
    ? ` Line: ${Object.values(p.values).map((v, i) => `${v} ${i ? "dashed" : "solid"}`).join(", ")}; colour: the run.`
    : "";
  if (p.dim) return `${p.label}: pairs from the newest paper set that differ only in ${p.dim.replace("_", " ")}.${style}`;
  return key === "classical"
    ? "The newest paper set's variants (solid) beside the newest classical set's baselines with their defaults (dotted)."
    : "The newest paper set: all seven variants of Figures 15–21.";
}
