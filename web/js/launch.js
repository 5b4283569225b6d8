// The launch panel, built from GET /api/schemes; the service's 422 messages land beside their fields.

import { api, ApiError, fieldErrors } from "./api.js";
import { el, fmt, schemeKey, toast } from "./ui.js";
import { upsert, watch } from "./store.js";
import { applyPreset } from "./compare.js";
import { applyFamily, cloneFamily, familyFieldset } from "./family.js";
import { classicalSet, paperSet, parseNumber } from "./specs.js";
import { fillRig, readRig, rigFieldset } from "./rig_effects.js";
import { buildPreview, schedulePreview } from "./preview.js";
import { choiceHelp, choiceLabel, choiceNames, choiceText } from "./schemes.js";

const LOG_MIN = -6, LOG_MAX = 6;

let form, catalog;
const fields = new Map(); // wire path ("weights.q1") -> {input, error}
let cloneBase = null; // spec of a cloned run: fields the form does not show are kept

export function buildLaunch(cat) {
  catalog = cat;
  form = document.getElementById("launch-form");
  form.replaceChildren(
    el("p.form-error", { id: "form-error", role: "alert", tabindex: "-1" }),
    familyFieldset(catalog, register),
    schemeFieldset(),
    weightsFieldset("weights", "LQR weights", ["q1", "q2", "r"]),
    buildPreview(readSpec, () => variantOf(currentScheme())?.weights),
    weightsFieldset("observer", "Observer weights", ["qo1", "qo2", "ro"]),
    simulationFieldset(),
    rigFieldset(catalog.rig, register),
    labelFieldset(),
    el("p.clone-note", { id: "clone-note", hidden: true }),
    el("div.buttons",
      {},
      el("button.primary", { type: "submit", id: "launch-btn" }, "Launch run"),
      el("button", { type: "button", id: "paper-btn", onclick: launchPaperSet,
        title: "Launch the seven variants of Figures 15–21 with their default weights, then compare them" },
      "Run the paper set (7)"),
      el("button", { type: "button", id: "classical-btn", onclick: launchClassicalSet,
        title: "Launch the classical ILC/RC baselines with their defaults, then compare them with the paper's runs" },
      "Run the classical set (6)")),
  );
  wireToggle();
  form.addEventListener("submit", (ev) => { ev.preventDefault(); launchOne(); });
  form.addEventListener("change", (ev) => { if (choiceNames().includes(ev.target.name)) onSchemeChange(true); });
  form.addEventListener("input", schedulePreview);
  form.addEventListener("change", schedulePreview);
  onSchemeChange(true);
  schedulePreview();
}

// ---- collapsing (remembered in this browser) ----

const COLLAPSED_KEY = "ilcrc.launch-collapsed";

/** Collapse or open the panel; `remember` keeps the choice for the next visit. */
function setCollapsed(collapsed, remember = false) {
  const toggle = document.getElementById("launch-toggle");
  document.querySelector(".layout").classList.toggle("launch-collapsed", collapsed);
  toggle.setAttribute("aria-expanded", String(!collapsed));
  toggle.textContent = collapsed ? "»" : "«";
  toggle.title = collapsed ? "show the launch panel" : "hide the launch panel";
  if (remember) {
    try { localStorage.setItem(COLLAPSED_KEY, collapsed ? "1" : "0"); } catch { /* storage off: not remembered */ }
  }
  window.dispatchEvent(new Event("resize")); // the plots take the width
}

function wireToggle() {
  let stored = null;
  try { stored = localStorage.getItem(COLLAPSED_KEY); } catch { /* storage off */ }
  setCollapsed(stored === "1");
  const toggle = document.getElementById("launch-toggle");
  toggle.addEventListener("click", () => setCollapsed(toggle.getAttribute("aria-expanded") === "true", true));
}

// ---- building ----

function register(path, input, container) {
  const error = el("p.field-error", { id: `err-${path.replace(/\./g, "-")}`, role: "alert" });
  container.append(error);
  if (input) input.setAttribute("aria-describedby", error.id);
  fields.set(path, { input, error });
}

function schemeFieldset() {
  const fs = el("fieldset.scheme", {}, el("legend", {}, "Scheme"));
  const first = catalog.variants[0].scheme;
  for (const [name, options] of Object.entries(catalog.choices)) {
    const group = el("div.choice", { role: "radiogroup", "aria-label": choiceLabel(name) },
      el("span.choice-label", {}, choiceLabel(name)));
    options.forEach((value) => {
      const id = `f-${name}-${value}`;
      group.append(el("label.seg", { for: id, title: choiceHelp(name, value) },
        el("input", { type: "radio", name, id, value: String(value), checked: value === first[name] }),
        el("span", {}, choiceText(name, value))));
    });
    fs.append(group);
  }
  fs.append(el("p.variant", { id: "variant-line", "aria-live": "polite" }));
  register("scheme", fs.querySelector("input"), fs);
  return fs;
}

function logInput(group, name) {
  const meta = catalog.parameters[name] || {};
  const id = `f-${group}-${name}`;
  const text = el("input.num", { id, name: `${group}.${name}`, type: "text", inputmode: "decimal",
    autocomplete: "off", spellcheck: "false" });
  const slider = el("input.slider", { type: "range", min: LOG_MIN, max: LOG_MAX, step: 0.1,
    "aria-label": `${name}, log10 scale`, tabindex: "-1" });
  slider.addEventListener("input", () => { text.value = fmt(10 ** Number(slider.value), 3); });
  text.addEventListener("input", () => syncSlider(text, slider));
  text.slider = slider;
  const row = el("div.row.log", { dataset: { field: `${group}.${name}` } },
    el("label", { for: id, title: meta.description }, name),
    slider, text,
    el("span.help", {}, meta.description || ""));
  register(`${group}.${name}`, text, row);
  return row;
}

function syncSlider(text, slider) {
  const v = Number(text.value);
  if (v > 0) slider.value = String(Math.log10(v));
}

function setLog(path, value) {
  const { input } = fields.get(path);
  input.value = String(value);
  syncSlider(input, input.slider);
}

function weightsFieldset(group, title, names) {
  const fs = el("fieldset", { id: `fs-${group}` },
    el("legend", {}, title, " ", el("span.help", {}, "log scale, > 0")));
  for (const n of names) fs.append(logInput(group, n));
  if (group === "weights") {
    fs.append(el("button.link", { type: "button", onclick: () => applyDefaults() }, "reset to the variant's defaults"));
  }
  return fs;
}

function plainInput(path, label, attrs, help = "") {
  const id = `f-${path.replace(/\./g, "-")}`;
  const input = el("input.num", { id, name: path, type: "text", inputmode: "decimal", autocomplete: "off", ...attrs });
  const row = el("div.row", { dataset: { field: path } }, el("label", { for: id }, label), input,
    help ? el("span.help", {}, help) : null);
  register(path, input, row);
  return row;
}

function simulationFieldset() {
  const d = catalog.defaults;
  const axes = el("div.row", { dataset: { field: "axes" }, role: "group", "aria-label": "Axes" },
    el("span.label", {}, "Axes"),
    ...["x", "y", "z"].map((a) => el("label.check", {},
      el("input", { type: "checkbox", name: "axes", value: a, checked: d.axes.includes(a) }), a.toUpperCase())));
  register("axes", axes.querySelector("input"), axes);
  return el("fieldset", {}, el("legend", {}, "Simulation"),
    plainInput("trials", "Trials", { value: String(d.trials), inputmode: "numeric" }, `1 … ${catalog.limits.trials}`),
    axes,
    plainInput("noise.std", "Noise σ", { value: String(d.noise.std) }, "measurement noise on y (m)"),
    plainInput("noise.seed", "Noise seed", { value: String(d.noise.seed), inputmode: "numeric" }),
    plainInput("true_plant.gain", "Plant gain", { value: String(d.true_plant.gain) }, "true C, D = gain × model"),
    plainInput("true_plant.pole_scale", "Pole shift", { value: String(d.true_plant.pole_scale) }, "true poles × (1 + shift)"),
    el("p.help", { id: "plant-states-note" }, "q2 and qo2 weigh the model's states as it was entered: num/den (and the " +
      "gantry) by tf2ss, zeros/poles/gain in their continuous canonical form, a/b/c/d as given. The same plant " +
      "entered two ways can learn 10⁴–10¹⁰× differently (docs/api.md)."));
}

function labelFieldset() {
  return el("fieldset", {}, el("legend", {}, "Label"),
    plainInput("name", "Name", { inputmode: "text", placeholder: "defaults to the scheme" }),
    plainInput("tags", "Tags", { inputmode: "text", placeholder: "comma-separated" }));
}

// ---- scheme and defaults ----

function currentScheme() {
  const v = (name) => form.querySelector(`input[name="${name}"]:checked`)?.value;
  return { mode: v("mode"), models: Number(v("models")), error_path: v("error_path") };
}

const variantOf = (scheme) => catalog.variants.find((x) => x.key === schemeKey(scheme));

function isImpossible(s) {
  return catalog.impossible.some((x) => x.mode === s.mode && x.models === s.models && x.error_path === s.error_path);
}

function onSchemeChange(resetWeights) {
  const s = currentScheme();
  // the impossible combination is not offered: disable it and move to the possible one
  for (const ep of catalog.choices.error_path) {
    const radio = form.querySelector(`#f-error_path-${ep}`);
    const impossible = isImpossible({ ...s, error_path: ep });
    radio.disabled = impossible;
    radio.closest("label").title = impossible
      ? "RC with one model is the explicit current-error loop of §4.1: previous-error is not possible"
      : choiceHelp("error_path", ep);
    if (impossible && radio.checked) form.querySelector(`#f-error_path-current`).checked = true;
  }
  const v = variantOf(currentScheme());
  document.getElementById("variant-line").textContent = v ? `§${v.section} · Fig. ${v.figure}: ${v.title}` : "";
  for (const name of ["qo1", "qo2", "ro"]) {
    const used = v && v.uses_observer.includes(name);
    const { input } = fields.get(`observer.${name}`);
    input.disabled = !used;
    input.slider.disabled = !used;
    input.closest(".row").classList.toggle("unused", !used);
    input.title = used ? "" : "not used by this scheme's design";
  }
  if (resetWeights) applyDefaults();
}

function applyDefaults() {
  const v = variantOf(currentScheme());
  if (!v) return;
  for (const [k, val] of Object.entries(v.weights)) setLog(`weights.${k}`, val);
  for (const [k, val] of Object.entries(v.observer)) setLog(`observer.${k}`, val);
  schedulePreview();
}

// ---- reading the form ----

const value = (path) => parseNumber(fields.get(path).input.value);

function readSpec() {
  const scheme = currentScheme();
  const v = variantOf(scheme);
  const spec = structuredClone(cloneBase || {});
  spec.scheme = scheme;
  spec.weights = Object.fromEntries(["q1", "q2", "r"].map((k) => [k, value(`weights.${k}`)]));
  spec.observer = Object.fromEntries(["qo1", "qo2", "ro"].map((k) =>
    [k, v && v.uses_observer.includes(k) ? value(`observer.${k}`) : v ? v.observer[k] : 1]));
  spec.trials = value("trials");
  spec.noise = { std: value("noise.std"), seed: value("noise.seed") };
  spec.true_plant = { gain: value("true_plant.gain"), pole_scale: value("true_plant.pole_scale") };
  const rig = readRig();
  if (rig) spec.rig = { ...(cloneBase?.rig?.seed !== undefined ? { seed: cloneBase.rig.seed } : {}), ...rig };
  else delete spec.rig;
  const axes = [...form.querySelectorAll('input[name="axes"]:checked')].map((x) => x.value);
  if (axes.length === 3 && !(cloneBase && cloneBase.axes)) delete spec.axes;
  else spec.axes = Object.fromEntries(axes.map((a) => [a, (cloneBase?.axes || {})[a] || {}]));
  return applyFamily(spec);
}

function readLabel() {
  const name = fields.get("name").input.value.trim();
  const tags = fields.get("tags").input.value.split(",").map((t) => t.trim()).filter(Boolean);
  return { ...(name ? { name } : {}), tags };
}

// ---- errors ----

function clearErrors() {
  for (const { input, error } of fields.values()) {
    error.textContent = "";
    input?.removeAttribute("aria-invalid");
  }
  document.getElementById("form-error").textContent = "";
}

/** The registered field whose path is the longest prefix of `path` (per-axis paths fall back to the run's). */
function fieldFor(path) {
  const parts = path.split(".").filter(Boolean);
  const candidates = [parts];
  if (parts[0] === "axes" && parts.length > 2) candidates.push(parts.slice(2));
  for (const p of candidates) {
    for (let n = p.length; n > 0; n--) {
      const key = p.slice(0, n).join(".");
      if (fields.has(key)) return { key, rest: p.slice(n).join(".") };
    }
  }
  return null;
}

/** The field and message of a 422 entry. A check of the spec as a whole (loc names no field) states its
 * field at the start of the message, as in "Value error, axes: give at least one of x, y, z". */
function locate({ field, msg }) {
  const text = msg.replace(/^Value error, /, "");
  const named = !field && /^([a-z_]+(?:\.[a-z0-9_]+)*): (.+)$/s.exec(text);
  if (named && fieldFor(named[1])) return { field: named[1], msg: named[2] };
  return { field, msg: text };
}

function showErrors(err) {
  setCollapsed(false); // the messages are in the panel
  const formError = document.getElementById("form-error");
  let first = null;
  if (!(err instanceof ApiError) || err.status !== 422) formError.textContent = err.message || String(err);
  else {
    for (const { field, msg } of fieldErrors(err.detail).map(locate)) {
      const hit = fieldFor(field);
      if (!hit) {
        formError.append(`${field || "request"}: ${msg}. `);
        continue;
      }
      const f = fields.get(hit.key);
      // a union (number or list) reports one message per branch: keep the first per field
      if (!f.error.textContent) f.error.textContent = msg;
      f.input?.setAttribute("aria-invalid", "true");
      first = first || f;
    }
  }
  // the first field error in sight and focused; otherwise the form's own error at the top of the panel
  if (first) {
    first.error.scrollIntoView({ block: "center" });
    first.input?.focus({ preventScroll: true });
  } else if (formError.textContent) {
    formError.scrollIntoView({ block: "nearest" });
    formError.focus({ preventScroll: true });
  }
}

// ---- launching ----

async function launchOne() {
  clearErrors();
  const btn = document.getElementById("launch-btn");
  btn.disabled = true;
  try {
    const run = await api.launch({ spec: readSpec(), ...readLabel() });
    upsert(run);
    watch(run.id, true);
    toast(`Launched run #${run.id} ${run.name}`);
  } catch (err) {
    showErrors(err);
  } finally {
    btn.disabled = false;
  }
}

/** Launch `bodies` one after the other, then show preset `preset` (of the newest sets: these among them). */
async function launchSet(buttonId, bodies, preset, what) {
  clearErrors();
  const btn = document.getElementById(buttonId);
  btn.disabled = true;
  try {
    const runs = [];
    for (const body of bodies) {
      const run = await api.launch(body);
      upsert(run);
      watch(run.id);
      runs.push(run);
    }
    toast(`Launched ${what}: runs #${runs[0].id}–#${runs.at(-1).id}. Curves fill in live.`);
    await applyPreset(preset);
  } catch (err) {
    showErrors(err);
  } finally {
    btn.disabled = false;
  }
}

const launchPaperSet = () => launchSet("paper-btn", paperSet(catalog), "ilc-rc", "the paper set");
const launchClassicalSet = () => launchSet("classical-btn", classicalSet(catalog), "classical", "the classical set");

// ---- cloning ----

/** Fill the panel from a run; fields the panel does not show (plant, reference…) are kept as they were. */
export function cloneIntoForm(run) {
  fillForm(run.spec || {}, { scheme: run.scheme, name: `${run.name} (clone)`, tags: run.tags || [],
    note: `Cloned from run #${run.id}; its other settings are kept. ` });
  toast(`Run #${run.id} copied into the launch panel: edit and launch`);
}

/** Open the panel and fill it from `spec` (its scheme, else `scheme`), named `name` and tagged `tags`, with
 * `note` above the buttons; what the panel does not show is kept and sent with the launch. */
export function fillForm(spec, { scheme, name, tags, note }) {
  clearErrors();
  setCollapsed(false);
  cloneBase = structuredClone(spec);
  const s = spec.scheme || scheme;
  for (const choice of choiceNames()) {
    const radio = form.querySelector(`#f-${choice}-${s[choice]}`);
    if (radio) radio.checked = true;
  }
  onSchemeChange(true);
  cloneFamily(spec);
  for (const [k, val] of Object.entries(spec.weights || {})) if (typeof val === "number") setLog(`weights.${k}`, val);
  for (const [k, val] of Object.entries(spec.observer || {})) if (typeof val === "number") setLog(`observer.${k}`, val);
  const set = (path, val) => { if (val !== undefined && val !== null) fields.get(path).input.value = String(val); };
  set("trials", spec.trials);
  set("noise.std", spec.noise?.std);
  set("noise.seed", spec.noise?.seed);
  set("true_plant.gain", spec.true_plant?.gain);
  set("true_plant.pole_scale", spec.true_plant?.pole_scale);
  fillRig(spec.rig);
  set("name", name);
  set("tags", tags.join(", "));
  const axes = spec.axes ? Object.keys(spec.axes) : catalog.defaults.axes;
  for (const box of form.querySelectorAll('input[name="axes"]')) box.checked = axes.includes(box.value);
  const noteLine = document.getElementById("clone-note");
  noteLine.hidden = false;
  noteLine.replaceChildren(note, el("button.link", { type: "button", onclick: clearClone }, "start afresh"));
  fields.get("weights.q1").input.focus();
  schedulePreview();
}

function clearClone() {
  cloneBase = null;
  document.getElementById("clone-note").hidden = true;
  fields.get("name").input.value = "";
  fields.get("tags").input.value = "";
}
