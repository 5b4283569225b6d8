// "What differs": every setting of each compared run as wire path -> text, and the settings that differ,
// each cell with its text and, where a setting does not apply to a run, why. Pure functions (no DOM),
// unit-tested under node --test; compare-tables.js draws the table.

import { sourceText } from "./measured.js";

/** Readable names of the spec's settings (the wire name is the row's tooltip). */
const LABELS = {
  kind: "Trials from", axes: "Axes", trials: "Trials", samples: "Samples per trial (N)", condition: "Condition",
  "scheme.family": "Family", "scheme.mode": "Mode", "scheme.models": "Internal models", "scheme.error_path": "Error path",
  "weights.q1": "q1: internal-model weight", "weights.q2": "q2: plant weight", "weights.r": "r: input weight",
  "observer.qo1": "Observer qo1", "observer.qo2": "Observer qo2", "observer.ro": "Observer ro",
  "noise.std": "Noise σ (m)", "noise.seed": "Noise seed",
  "true_plant.gain": "True plant: gain", "true_plant.pole_scale": "True plant: pole shift",
  plant: "Plant", reference: "Reference", disturbance: "Disturbance", rig: "Rig",
  weights: "LQR weights", observer: "Observer weights", learning: "Learning", noise: "Noise", true_plant: "True plant",
};

export function settingLabel(key) {
  if (LABELS[key]) return LABELS[key];
  const perAxis = /^axes\.([xyz])\.(.+)$/.exec(key);
  if (perAxis) return `${perAxis[1].toUpperCase()} axis: ${settingLabel(perAxis[2])}`;
  const [group, ...rest] = key.split(".");
  return LABELS[group] ? `${LABELS[group]}: ${rest.join(".").replace(/_/g, " ")}` : key.replace(/_/g, " ");
}

/** Rows in the launch panel's order: axes, condition and scheme first, per-axis overrides last. */
const ORDER = ["kind", "axes", "condition", "scheme.family", "scheme.mode", "scheme.models", "scheme.error_path", "trials",
  "samples", "learning", "weights.q1", "weights.q2", "weights.r", "observer", "noise", "true_plant", "rig", "disturbance", "plant",
  "reference", "axes."];
export const settingRank = (key) => {
  const i = ORDER.findLastIndex((p) => key === p || key.startsWith(p.endsWith(".") ? p : `${p}.`));
  return i < 0 ? ORDER.length - 1.5 : i;
};

export function flatten(obj, prefix = "", out = {}) {
  for (const [k, v] of Object.entries(obj || {})) {
    const path = prefix ? `${prefix}.${k}` : k;
    if (k === "rig" && v && typeof v === "object") flattenRig(v, path, out);
    else if (v && typeof v === "object" && !Array.isArray(v)) flatten(v, path, out);
    else out[path] = Array.isArray(v) && v.length > 6 ? `[${v.length} values]` : JSON.stringify(v);
  }
  return out;
}

/** A rig's effects: each one that is on as `rig.NAME: on` with its parameters under it (an effect left at its
 * defaults is `{}`, which would flatten to nothing), and the rig's seed. */
function flattenRig(rig, path, out) {
  for (const [name, params] of Object.entries(rig)) {
    if (name === "seed") out[`${path}.seed`] = JSON.stringify(params);
    else if (params !== null && params !== undefined) {
      out[`${path}.${name}`] = "on";
      flatten(params, `${path}.${name}`, out);
    }
  }
}

/** Every setting of a run as wire path -> text, from `spec` (the run's spec with its defaults filled in,
 * store.js effectiveSpec) and `axes` (the axes it simulated, "X Y Z"): where its trials come from, its condition, the axes by name, the
 * family, and each axis's own overrides under axes.<name>. (An empty axis entry {} flattens to nothing: its
 * name is what differs.) */
export function settingsOf(run, spec, axes) {
  const { axes: own, ...rest } = spec;
  const out = flatten(rest);
  out.axes = axes;
  out.kind = sourceText(run);
  out.condition = run.condition ?? "design model";
  const family = run.scheme.family;
  out["scheme.family"] = family || "internal-model";
  if (family) out["scheme.mode"] = run.scheme.mode; // the family's, which the spec leaves out
  for (const [name, settings] of Object.entries(own || {})) flatten(settings, `axes.${name}`, out);
  return out;
}

/** Why setting `key` does not apply to `run` (a classical baseline has no internal models and no LQR design,
 * the paper's designs no learning law), or "" if it does. */
export function notApplicable(run, key) {
  const family = run.scheme.family;
  const [group, name] = key.split(".");
  if (family && (key === "scheme.models" || key === "scheme.error_path" || group === "internal_model")) {
    return `does not apply: the classical baseline ${family} learns by its own law, with no internal models`
      + " and so no current or previous error path (docs/design.md §7)";
  }
  if (family && (group === "weights" || group === "observer")) {
    return `does not apply: the classical baseline ${family} is not designed by LQR; its parameters are the learning rows`;
  }
  if (!family && group === "learning") {
    return `does not apply: the paper's internal-model design has no learning parameter ${name ?? ""}; it is designed by LQR (the weights)`;
  }
  return "";
}

const EFFECT = /^((?:axes\.[a-z0-9_]+\.)?rig\.[a-z0-9_]+)(\.|$)/;

/** The text of setting `key` that a run's settings `flat` leave out: "off" for a rig effect it does not switch
 * on (and that effect's parameters), else "default" (the engine's, as the launch panel shows it). */
function absentText(flat, key) {
  const effect = EFFECT.exec(key);
  return effect && !effect[1].endsWith(".seed") && flat[effect[1]] === undefined ? "off" : "default";
}

/** The settings that differ between `runs` (with `settings`, each run's settingsOf), in the launch panel's
 * order, and per run a cell {text, why} for each: "—" with the reason where it does not apply. */
export function whatDiffers(runs, settings) {
  const keys = [...new Set(settings.flatMap(Object.keys))].sort((a, b) => settingRank(a) - settingRank(b) || a.localeCompare(b));
  const text = (v) => v.replace(/^"|"$/g, "");
  const cells = runs.map((r, i) => Object.fromEntries(keys.map((k) => {
    const value = settings[i][k];
    if (value !== undefined) return [k, { text: text(value), why: "" }];
    const why = notApplicable(r, k);
    return [k, why ? { text: "—", why } : { text: absentText(settings[i], k), why: "" }];
  })));
  const differ = keys.filter((k) => new Set(cells.map((c) => c[k].text)).size > 1);
  return { keys: differ, cells };
}
