// Launch bodies and specs built from the catalog and the form's text: the paper set, the classical set, a
// classical family's spec. Pure functions (no DOM), unit-tested under node --test.

/** A number where the text is one; otherwise the text (trimmed), so that the service names the problem. */
export const parseNumber = (text) => (text.trim() !== "" && Number.isFinite(Number(text)) ? Number(text) : text.trim());

/** The seven variants of the paper with their default weights, as launch bodies tagged "paper". */
export const paperSet = (catalog) => catalog.variants.map((v) => ({
  spec: { scheme: v.scheme, weights: v.weights, observer: v.observer, trials: catalog.defaults.trials },
  name: `fig${v.figure} ${v.key}`, tags: ["paper"], notes: `§${v.section}, Fig. ${v.figure}: ${v.title}`,
}));

/** Each baseline family with its defaults, as launch bodies tagged "classical". */
export const classicalSet = (catalog) => (catalog.families || []).map((f) => ({
  spec: { scheme: { family: f.family }, trials: catalog.defaults.trials }, name: f.family, tags: ["classical"], notes: f.title,
}));

/** `spec` for classical `family` (its name and parameters, from the catalog): its learning parameters from
 * `texts` (name -> the field's text; an empty one is left out, the family's default), without the paper's
 * weights and rig, which a baseline does not use. */
export function familySpec(spec, family, texts) {
  const learning = {};
  for (const name of Object.keys(family.parameters)) {
    const text = (texts[name] ?? "").trim();
    if (text !== "") learning[name] = parseNumber(text);
  }
  const { weights, observer, rig, ...rest } = spec;
  return { ...rest, scheme: { family: family.family }, learning };
}
