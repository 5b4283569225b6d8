// GET /api/schemes, read once at boot (main.js): the engine's choices with their labels, the lab conditions and
// the default weights by scheme, so that no module keeps a copy of them.

import { api } from "./api.js";

let catalog = null;

/** Fetch the catalog (once) and keep it for the accessors below. */
export async function loadSchemes() {
  catalog = catalog || (await api.schemes());
  return catalog;
}

/** The names of the scheme's choices: mode, models, error_path. */
export const choiceNames = () => Object.keys(catalog.labels);
/** "Mode", "Models", "Error path". */
export const choiceLabel = (name) => catalog.labels[name].label;
/** What a value of a choice is called ("ILC") and what it means. */
export const choiceText = (name, value) => catalog.labels[name].values[String(value)].text;
export const choiceHelp = (name, value) => catalog.labels[name].values[String(value)].help;

/** The lab conditions as spec fields (a fresh copy), and in words. */
export const labConditions = () => structuredClone(catalog.lab_conditions.spec);
export const labText = () => catalog.lab_conditions.text;

/** A rig effect's label ("Extra delay"; undefined for one this engine does not know). */
export const effectLabel = (name) => catalog?.rig?.[name]?.label;

/** The weights and observer weights a spec of scheme `key` is designed with when it gives none (undefined: none). */
export const defaultWeights = (key) => catalog.defaults.weights[key];
export const defaultObserver = (key) => catalog.defaults.observer[key];
