// The compare view's exports: each plot as PNG or SVG with its legend and title, every curve as CSV.

import { el } from "./ui.js";
import { store } from "./store.js";
import { csvText } from "./csv.js";
import { liveOf, metrics, selectedRuns, series } from "./compare-data.js";

const stamp = () => new Date().toISOString().slice(0, 16).replace(":", "");
const axisName = () => (store.axis === "all" ? "all-axes" : `axis-${store.axis}`);

function download(blob, filename) {
  const a = el("a", { href: URL.createObjectURL(blob), download: filename });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

/** Each plot of `plots` as an image file that carries its legend (the run names, in the curves' colours) and title. */
export async function exportPlots(plots, format) {
  for (const [what, gd] of Object.entries(plots)) {
    if (!gd.data?.length) continue;
    const layout = { ...gd.layout, showlegend: true, annotations: gd.layout.annotations || [],
      legend: { orientation: "h", x: 0, y: -0.2, yanchor: "top", font: { size: 11 } },
      margin: { l: 70, r: 20, t: 50, b: 60 + 22 * Math.ceil(gd.data.length / 3) },
      title: { ...gd.layout.title, text: `${gd.layout.title.text} · ilcrc ${stamp()}` } };
    await Plotly.downloadImage({ data: gd.data, layout }, { format, width: 1100, height: 560 + 22 * Math.ceil(gd.data.length / 3),
      filename: `compare-${what}-${axisName()}` });
  }
}

/** Every curve of the comparison on the chosen axis, raw (not smoothed): one row per trial, a column per run
 * and metric, empty where a run has no such trial or axis. */
export function exportCsv() {
  const columns = selectedRuns().flatMap((r) => ["mse", "effort"].map((what) => ({ head: `${what} #${r.id} ${r.name}`,
    y: series(metrics.get(r.id), what) || (what === "mse" ? liveOf(r)?.y : null) || [] })));
  download(new Blob([csvText(columns)], { type: "text/csv" }), `compare-${axisName()}-${stamp()}.csv`);
}
