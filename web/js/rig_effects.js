// The launch panel's rig effects: one switch per effect of GET /api/schemes' `rig`, its parameters under it
// (defaults from the engine); an effect is sent only when switched on, so the spec says exactly what is on.

import { el } from "./ui.js";
import { parseNumber } from "./specs.js";

let effects = {}; // name -> {box, inputs: {field: input}}

/** The fieldset; `register(path, input, row)` lets 422 messages (loc rig.saturation.limit) land by the field. */
export function rigFieldset(rig, register) {
  effects = {};
  const fs = el("fieldset.rig", {}, el("legend", {}, "Lab conditions: rig effects"));
  for (const [name, meta] of Object.entries(rig)) {
    const id = `f-rig-${name}`;
    const box = el("input", { type: "checkbox", id, name: `rig.${name}` });
    const head = el("div.row", { dataset: { field: `rig.${name}` } },
      el("label.check", { for: id, title: meta.description }, box, ` ${meta.label}`));
    register(`rig.${name}`, box, head);
    const params = el("div.rig-params", { hidden: true });
    const inputs = {};
    for (const [field, value] of Object.entries(meta.defaults)) {
      const path = `rig.${name}.${field}`;
      const pid = `f-${path.replace(/\./g, "-")}`;
      const input = el("input.num", { id: pid, name: path, type: "text", inputmode: "decimal", autocomplete: "off",
        value: String(value) });
      const row = el("div.row", { dataset: { field: path } }, el("label", { for: pid }, field), input);
      register(path, input, row);
      inputs[field] = input;
      params.append(row);
    }
    box.addEventListener("change", () => { params.hidden = !box.checked; });
    effects[name] = { box, inputs, params, defaults: meta.defaults };
    fs.append(head, params);
  }
  return fs;
}


/** The spec's `rig` from the switches that are on, or undefined when none is. */
export function readRig() {
  const rig = {};
  for (const [name, { box, inputs }] of Object.entries(effects)) {
    if (box.checked) rig[name] = Object.fromEntries(Object.entries(inputs).map(([f, i]) => [f, parseNumber(i.value)]));
  }
  return Object.keys(rig).length ? rig : undefined;
}

/** Set the switches and values from a spec's `rig` (a cloned run); effects it does not name are off. */
export function fillRig(rig) {
  for (const [name, { box, inputs, params, defaults }] of Object.entries(effects)) {
    const given = rig ? rig[name] : undefined;
    box.checked = given !== undefined && given !== null;
    params.hidden = !box.checked;
    for (const [field, input] of Object.entries(inputs)) input.value = String(given?.[field] ?? defaults[field]);
  }
}
