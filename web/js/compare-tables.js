// The compare view's tables: "What differs" (only the settings that differ, and the metrics; a column per run
// up to WIDE runs, a row per run beyond, so that it never runs off the page sideways), the preset's pairs, and
// grouped by condition the final MSE of each variant under each condition.

import { el, fmt, schemeKey, schemeShort } from "./ui.js";
import { rankDigits } from "./format.js";
import { store, effectiveSpec, axesOf, axesText } from "./store.js";
import { settingLabel, settingsOf, whatDiffers } from "./differs.js";
import { PRESETS, otherChoices } from "./presets.js";
import { cssDash } from "./colors.js";
import { trialsToTarget } from "./curves.js";
import { axisText, conditionsOf, grouped, metrics, series, styleOf } from "./compare-data.js";

/** Runs beyond which "What differs" has a row per run instead of a column. */
export const WIDE = 8;

/** A short line in the curve's colour and dash: the legend, the tables and the plot share it. */
export function swatch(run) {
  const { color, dash } = styleOf(run);
  return el("span.swatch", { style: `border-top: 2.5px ${cssDash(dash)} ${color}` });
}

const METRICS = [
  { key: "final_mse", label: "final MSE", unit: "m²", ranked: true, of: (s) => s.at(-1), series: "mse" },
  { key: "min_mse", label: "min MSE", unit: "m²", of: (s) => Math.min(...s), series: "mse" },
  { key: "first_mse", label: "first MSE", unit: "m²", of: (s) => s[0], series: "mse" },
  { key: "mean_effort", label: "mean effort", unit: "mean u²", of: (s) => s.reduce((a, b) => a + b, 0) / s.length, series: "effort" },
];

/** A run's metric on the chosen axis; null when the run did not simulate that axis. */
function metricOf(run, m) {
  if (store.axis === "all") return run.summary?.[m.key];
  if (!axesOf(run).includes(store.axis)) return null;
  const s = metrics.get(run.id)?.axes?.[store.axis]?.[m.series];
  return s && s.length ? m.of(s) : undefined;
}

/** Which runs may be ranked against each other, and if not all, why. */
function comparability(runs) {
  const axis = store.axis;
  if (axis !== "all") {
    const absent = runs.filter((r) => !axesOf(r).includes(axis));
    const present = runs.filter((r) => axesOf(r).includes(axis));
    const why = absent.length ? `${absent.map((r) => `#${r.id}`).join(", ")} did not simulate the ${axis.toUpperCase()} axis.` : "";
    return { ranked: present.length > 1 ? present : [], why };
  }
  if (new Set(runs.map(axesText)).size <= 1) return { ranked: runs, why: "" };
  return { ranked: [], why: `No best marked: the runs cover different axes (${runs.map((r) => `#${r.id} ${axesText(r)}`).join(", ")}), `
    + "so their MSE and effort over all axes are not comparable. Pick an axis above to compare them axis by axis." };
}

/** The rows of the table as [header cell, one cell per run]: the differing settings, the status, the metrics
 * and the trials to target. */
function tableRows(runs) {
  const { keys, cells } = whatDiffers(runs, runs.map((r) => settingsOf(r, effectiveSpec(r), axesText(r))));
  const { ranked, why } = comparability(runs);
  const settings = keys.map((k) => [el("th.diff", { scope: "row", title: k, dataset: { key: k } }, settingLabel(k)),
    runs.map((r, i) => el(`td.mono.diff${cells[i][k].why ? ".na" : ""}`, { dataset: { key: k, run: r.id }, title: cells[i][k].why || null },
      cells[i][k].text))]);
  const status = runs.some((r) => r.status !== "done") ? [[el("th", { scope: "row" }, "status"),
    runs.map((r) => el("td", {}, el("span", { class: `status ${r.status}` }, r.status)))]] : [];
  const measured = METRICS.map((m) => {
    const values = runs.map((r) => metricOf(r, m));
    const pool = ranked.map((r) => values[runs.indexOf(r)]).filter((v) => typeof v === "number");
    const best = m.ranked && pool.length > 1 ? Math.min(...pool) : undefined;
    const digits = rankDigits(values);
    return [el("th", { scope: "row", class: "metric", title: store.axis === "all" ? `summary.${m.key}` : `${m.key} of metrics axes.${store.axis}.${m.series}` },
      `${m.label} (${m.unit}, ${axisText()})`),
    runs.map((r, i) => (values[i] === null
      ? el("td.num.absent", { dataset: { run: r.id } }, `no ${store.axis.toUpperCase()} axis`)
      : el(`td.num${values[i] === best && ranked.includes(r) ? ".best" : ""}`,
        { dataset: { run: r.id }, title: typeof values[i] === "number" ? String(values[i]) : null }, fmt(values[i], digits))))];
  });
  const target = store.target ? [[el("th", { scope: "row", class: "metric", title: "first trial k with MSE_k < target × MSE_1 (raw, not smoothed)" },
    `trials to MSE < ${store.target} × trial 1 (${axisText()})`),
  runs.map((r) => {
    const mse = series(metrics.get(r.id), "mse");
    if (store.axis !== "all" && !axesOf(r).includes(store.axis)) return el("td.num.absent", {}, `no ${store.axis.toUpperCase()} axis`);
    const hit = mse?.length ? trialsToTarget(mse, store.target) : undefined;
    return el("td.num", { dataset: { run: r.id, target: hit ?? "" } }, hit ? String(hit) : mse?.length ? `not in ${mse.length}` : "–");
  })]] : [];
  return { rows: [...status, ...settings, ...measured, ...target], differ: keys.length, ranked, why };
}

const runHead = (r) => el("th.run", { scope: "col", dataset: { run: r.id } }, swatch(r), `#${r.id} `, el("span.run-name", {}, r.name));

/** "What differs" into `table`: a column per run (a row per run past WIDE runs). */
export function drawTable(table, runs) {
  const { rows, differ, ranked, why } = tableRows(runs);
  const wide = runs.length > WIDE;
  let body;
  if (!wide) {
    body = el("table.params.diff-table", {},
      el("thead", {}, el("tr", {}, el("th.corner", { scope: "col" }, "setting"), ...runs.map(runHead))),
      el("tbody", {}, rows.map(([head, cells]) => el(`tr${head.classList.contains("metric") ? ".metric" : ""}`, {}, head, ...cells))));
  } else { // transposed: the run heads down the side, the settings across
    const heads = rows.map(([head]) => { const th = head.cloneNode(true); th.scope = "col"; return th; });
    body = el("table.params.diff-table.by-run", {},
      el("thead", {}, el("tr", {}, el("th.corner", { scope: "col" }, "run"), ...heads)),
      el("tbody", {}, runs.map((r, i) => { const th = runHead(r); th.scope = "row"; return el("tr", {}, th, ...rows.map(([, cells]) => cells[i])); })));
  }
  const said = differ
    ? `Shaded: the ${differ} settings that differ between the ticked runs (hover a name for its field in the spec); all other settings are equal.`
    : "The ticked runs have identical settings.";
  const bestNote = ranked.length > 1 && !why ? " Lowest final MSE in green." : ranked.length > 1 ? " Lowest final MSE in green among the others." : "";
  const layout = wide ? ` A row per run (more than ${WIDE} runs).` : "";
  table.replaceChildren(body, el("p.help", {}, `${said}${bestNote}${layout} ${why}`.trim()));
  table.dataset.layout = wide ? "by-run" : "by-setting";
}

/** One line per pair of the preset: which of the two reached the lower MSE, and at what effort. */
export function drawPairs(pairs, runs) {
  const p = PRESETS[store.preset];
  if (!p || !p.dim) { pairs.replaceChildren(); return; }
  const [first, second] = Object.keys(p.values);
  const byPair = new Map();
  for (const r of runs) {
    const key = otherChoices(r, p.dim, grouped());
    byPair.set(key, { ...byPair.get(key), [String(r.scheme[p.dim])]: r });
  }
  const last = (r, what) => series(metrics.get(r.id), what)?.at(-1);
  const mean = (r) => { const e = series(metrics.get(r.id), "effort") || []; return e.length ? e.reduce((a, b) => a + b, 0) / e.length : undefined; };
  const label = (r) => schemeShort(r.scheme).split(" · ").filter((_, i) => i !== ["mode", "models", "error_path"].indexOf(p.dim)).join(" · ");
  const complete = [...byPair.values()].filter((g) => g[first] && g[second]);
  const digits = rankDigits(complete.flatMap((g) => [last(g[first], "mse"), last(g[second], "mse")]));
  const rowOf = (g) => {
    const a = last(g[first], "mse"), b = last(g[second], "mse");
    const winner = axesText(g[first]) !== axesText(g[second]) ? "not comparable: different axes"
      : a === undefined || b === undefined ? "–"
      : a < b ? `${p.values[first]}, ${fmt(b / a, 2)}× lower` : `${p.values[second]}, ${fmt(a / b, 2)}× lower`;
    return el("tr", {}, el("th", { scope: "row" }, swatch(g[first]), swatch(g[second]), label(g[first])),
      el("td.num", { title: String(a) }, fmt(a, digits)), el("td.num", { title: String(b) }, fmt(b, digits)), el("td", {}, winner),
      el("td.num", {}, fmt(mean(g[first]))), el("td.num", {}, fmt(mean(g[second]))));
  };
  const v1 = p.values[first], v2 = p.values[second];
  const tableOf = (list, condition) => el("table.params", { dataset: condition === undefined ? {} : { condition } },
    el("caption", {}, `${p.label}, pair by pair${condition === undefined ? "" : ` under ${condition}`} (latest trial, ${axisText()})`),
    el("thead", {}, el("tr", {}, ...["pair", `${v1} MSE`, `${v2} MSE`, "lower MSE", `${v1} mean u²`, `${v2} mean u²`]
      .map((t) => el("th", { scope: "col" }, t)))),
    el("tbody", {}, list.map(rowOf)));
  pairs.replaceChildren(...(grouped()
    ? conditionsOf(complete.map((g) => g[first])).map((c) => tableOf(complete.filter((g) => g[first].condition === c), c))
    : [tableOf(complete)]));
}

/** Grouped by condition: the final MSE of each variant under each condition (lowest per condition in green). */
export function conditionTable(runs) {
  const conditions = conditionsOf(runs);
  const schemes = [...new Set(runs.map((r) => schemeKey(r.scheme)))];
  const final = (r) => series(metrics.get(r.id), "mse")?.at(-1);
  const cell = new Map(runs.map((r) => [`${schemeKey(r.scheme)}|${r.condition}`, r]));
  const bestOf = conditions.map((c) => Math.min(...runs.filter((r) => r.condition === c).map(final).filter((v) => typeof v === "number")));
  const digits = rankDigits(runs.map(final));
  return el("table.params", { id: "compare-by-condition" },
    el("caption", {}, `Final MSE (m², ${axisText()}) of each variant under each condition`),
    el("thead", {}, el("tr", {}, el("th", { scope: "col" }, "variant"), ...conditions.map((c) => el("th", { scope: "col" }, c)))),
    el("tbody", {}, ...schemes.map((k) => {
      const any = runs.find((r) => schemeKey(r.scheme) === k);
      return el("tr", {}, el("th", { scope: "row" }, swatch(any), schemeShort(any.scheme)),
        ...conditions.map((c, j) => {
          const r = cell.get(`${k}|${c}`);
          const v = r ? final(r) : undefined;
          return el(`td.num${v !== undefined && v === bestOf[j] ? ".best" : ""}`, { dataset: { condition: c, run: r?.id ?? "" }, title: v === undefined ? null : String(v) },
            r ? fmt(v, digits) : "–");
        }));
    })));
}
