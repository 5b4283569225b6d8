// The compare view's legend: a chip per ticked run in its curve's colour and dash, with its progress while it
// runs and a button to take it out; compact, and collapsible (remembered in this browser), so that 30 runs
// take a few lines, not a third of the screen.

import { el } from "./ui.js";
import { store, setState, isActive, axesOf, axesText } from "./store.js";
import { runLabel, styleOf } from "./compare-data.js";
import { swatch } from "./compare-tables.js";

const CLOSED_KEY = "ilcrc.compare-legend-closed";
let chips, count;

export function legendElement() {
  chips = el("div.chips", { id: "compare-chips" });
  count = el("span", { id: "compare-legend-count" });
  let closed = false;
  try { closed = localStorage.getItem(CLOSED_KEY) === "1"; } catch { /* storage off */ }
  const box = el("details.legend", { id: "compare-legend", open: !closed },
    el("summary", { title: "show or hide the legend (remembered in this browser)" }, "Legend · ", count), chips);
  box.addEventListener("toggle", () => {
    try { localStorage.setItem(CLOSED_KEY, box.open ? "0" : "1"); } catch { /* storage off: not remembered */ }
  });
  return box;
}

export function drawLegend(runs) {
  count.textContent = `${runs.length} run${runs.length === 1 ? "" : "s"}`;
  chips.classList.toggle("many", runs.length > 12);
  chips.replaceChildren(...runs.map((r) => {
    const { color } = styleOf(r);
    const progress = isActive(r) ? ` · ${r.status} ${r.progress?.trial ?? 0}/${r.progress?.trials ?? "?"}` : "";
    const absent = store.axis !== "all" && !axesOf(r).includes(store.axis);
    const note = absent ? ` · no ${store.axis.toUpperCase()} axis` : "";
    const text = `${runLabel(r)}${note}${progress}`;
    return el("span.chip", { style: `border-color:${color}`, class: absent ? "chip absent" : "chip",
      title: `${text} · ${r.condition} · axes ${axesText(r)}`, dataset: { run: r.id } },
      swatch(r), el("span.chip-text", {}, text),
      el("button.x", { type: "button", "aria-label": `remove run ${r.id} from the comparison`,
        onclick: () => setState({ selected: store.selected.filter((x) => x !== r.id), preset: "" }) }, "×"));
  }));
}
