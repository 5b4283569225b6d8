// A run's condition: what its controllers met beside the design (the rig effects, the true plant, the
// measurement noise), as a readable label such as "friction + saturation (limit 8), gain 1.3". Seeds are left
// out: two draws of the same effects are one condition. Per-axis overrides are named by their axis.

import { fmtExact } from "./ui.js";
import { store, effectiveSpec } from "./store.js";
import { effectLabel } from "./schemes.js";

/** "friction + saturation (limit 8)": the effects that are on, each with the parameters it sets off default. */
function rigText(rig) {
  const defaults = store.catalog?.rig || {};
  return Object.entries(rig || {}).filter(([name, v]) => name !== "seed" && v !== null && v !== undefined).map(([name, v]) => {
    const own = Object.entries(v).filter(([k, x]) => defaults[name]?.defaults?.[k] !== x);
    const label = (effectLabel(name) || name.replace(/_/g, " ")).toLowerCase();
    return own.length ? `${label} (${own.map(([k, x]) => `${k.replace(/_/g, " ")} ${fmtExact(x)}`).join(", ")})` : label;
  }).join(" + ");
}

/** The true plant and noise parts: "gain 1.3", "poles ×0.1", "noise 10 µm". */
function labText(spec) {
  const out = [];
  const tp = spec.true_plant || {};
  if (tp.gain !== undefined && tp.gain !== 1) out.push(`gain ${fmtExact(tp.gain)}`);
  if (tp.pole_scale) out.push(`pole shift ${fmtExact(tp.pole_scale)}`);
  if (spec.noise?.std) out.push(`noise ${fmtExact(+(spec.noise.std * 1e6).toPrecision(6))} µm`);
  return out;
}

/** The condition label of a run ("design model" when nothing is added). */
export function conditionOf(run) {
  const spec = effectiveSpec(run);
  const parts = [rigText(spec.rig), ...labText(spec)].filter(Boolean);
  for (const [axis, own] of Object.entries(run.spec?.axes || {})) {
    const mine = [rigText(own.rig), ...labText({ true_plant: own.true_plant, noise: own.noise })].filter(Boolean);
    if (mine.length) parts.push(`${axis.toUpperCase()}: ${mine.join(", ")}`);
  }
  return parts.join(", ") || "design model";
}
