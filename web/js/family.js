// The scheme family in the launch panel: the paper's internal-model designs (the default) or a classical
// baseline (docs/design.md §7) with its learning parameters, and the "classical set" button. launch.js calls
// familyFieldset(), applyFamily(spec) and cloneFamily(spec); nothing else of the panel knows about families
// (the classical set's launch bodies are specs.js's).

import { el } from "./ui.js";
import { familySpec } from "./specs.js";

const PAPER = "internal-model";
const INNER_LOOP = "The plug-in RC runs on the documented stabilising feedback controller of each axis "
  + "(observer-based LQ regulator, docs/design.md §7.3), the inner loop of every baseline that needs one; "
  + "the lifted ILC families learn on the plant itself, reset every trial.";

let families = [], register = null, select = null, params = null;

/** The family selector and the selected family's parameters; `reg(path, input, container)` registers fields
 * so that the service's 422 messages land beside them. */
export function familyFieldset(catalog, reg) {
  families = catalog.families || [];
  register = reg;
  select = el("select", { id: "f-family", name: "family", onchange: onFamilyChange },
    el("option", { value: PAPER }, "internal model (the paper's)"),
    ...families.map((f) => el("option", { value: f.family }, `${f.family}: ${f.title}`)));
  params = el("div.family-params", { id: "family-params" });
  const fs = el("fieldset.family", {}, el("legend", {}, "Family"),
    el("div.row", {}, el("label", { for: "f-family" }, "family"), select),
    params, el("p.help", { id: "family-note", hidden: true }, INNER_LOOP));
  register("scheme.family", select, fs);
  return fs;
}

const selected = () => families.find((f) => f.family === select?.value);

function onFamilyChange() {
  const f = selected();
  params.replaceChildren();
  for (const [name, meta] of Object.entries(f?.parameters || {})) {
    const id = `f-learning-${name}`;
    const input = el("input.num", { id, name: `learning.${name}`, type: "text", inputmode: "decimal",
      autocomplete: "off", value: meta.default === null ? "" : String(meta.default) });
    const row = el("div.row", { dataset: { field: `learning.${name}` } },
      el("label", { for: id, title: meta.description }, name), input, el("span.help", {}, meta.description));
    register(`learning.${name}`, input, row);
    params.append(row);
  }
  document.getElementById("family-note").hidden = !f;
  // the paper's scheme, LQR weights and rig effects do not apply to a baseline (its simulation has no rig)
  const paperOnly = "#launch-form fieldset.scheme, #fs-weights, #fs-observer, #launch-form fieldset.rig";
  for (const fs of document.querySelectorAll(paperOnly)) {
    fs.hidden = Boolean(f);
  }
}

/** The spec for the selected family: unchanged for the paper's, else {scheme: {family}, learning} without weights
 * or rig. */
export function applyFamily(spec) {
  const f = selected();
  if (!f) return spec;
  // a select's "input" event comes before its "change", which builds the new family's fields
  const texts = Object.fromEntries(Object.keys(f.parameters).map((name) => [name, document.getElementById(`f-learning-${name}`)?.value ?? ""]));
  return familySpec(spec, f, texts);
}

/** Select a cloned run's family and fill in its parameters. */
export function cloneFamily(spec) {
  select.value = spec.scheme?.family || PAPER;
  onFamilyChange();
  for (const [name, val] of Object.entries(spec.learning || {})) {
    const input = document.getElementById(`f-learning-${name}`);
    if (input) input.value = val === null ? "" : String(val);
  }
}
