// Small DOM and formatting helpers shared by the views.

/** el("td.num", {title: "x"}, child, ...): a tag with optional classes, attributes and children. */
export function el(spec, attrs = {}, ...children) {
  const [tag, ...classes] = spec.split(".");
  const node = document.createElement(tag || "div");
  if (classes.length) node.className = classes.join(" ");
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else if (k === "dataset") Object.assign(node.dataset, v);
    else if (k in node && typeof v !== "string") node[k] = v;
    else node.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined && c !== false) node.append(c);
  return node;
}

export const fmt = (v, digits = 3) => {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (v === 0) return "0";
  const a = Math.abs(v);
  return a >= 1e4 || a < 1e-3 ? v.toExponential(digits - 1) : Number(v.toPrecision(digits)).toString();
};

export const schemeKey = (s) => (s.family ? s.family : `${s.mode}-${s.models}-${s.error_path}`);

export const schemeShort = (s) => (s.family ? `${s.mode.toUpperCase()} · classical · ${s.family}`
  : `${s.mode.toUpperCase()} · ${s.models === 1 ? "1 model" : "2 models"} · ${s.error_path === "current" ? "current e" : "previous e"}`);

export const schemeTiny = (s) => (s.family ? `${s.mode.toUpperCase()} ${s.family}` : `${s.mode.toUpperCase()} ${s.models} ${s.error_path}`);

/** A launch time as [date, time] in the browser's locale ("15/12/2026", "00:17"): the date always, so that a
 * run from yesterday does not look like one from today. */
export function timeText(iso) {
  if (!iso) return ["–", ""];
  const d = new Date(iso);
  return [d.toLocaleDateString([], { year: "numeric", month: "2-digit", day: "2-digit" }),
    d.toLocaleTimeString([], { hour: "2-digit", minute: "2-digit", hour12: false })];
}

/** A weight as typed: every significant digit (631, not 6.3e2 rounded to 630); powers of ten as 1e-5. */
export function fmtExact(v) {
  if (typeof v !== "number") return v === undefined || v === null ? "–" : String(v);
  const a = Math.abs(v);
  if (v !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential().replace("e+", "e");
  return String(Number(v.toPrecision(12)));
}

let toastTimer;
export function toast(text, kind = "info") {
  const t = document.getElementById("toast");
  t.textContent = text;
  t.className = `toast show ${kind}`;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { t.className = "toast"; }, 4000);
}

/** Calls fn at most once per `ms`, always with the latest arguments, trailing call included. */
export function throttle(fn, ms) {
  let last = 0, timer = null, args = null;
  return (...a) => {
    args = a;
    const wait = last + ms - Date.now();
    if (wait <= 0 && !timer) { last = Date.now(); fn(...args); return; }
    if (!timer) timer = setTimeout(() => { timer = null; last = Date.now(); fn(...args); }, Math.max(wait, 0));
  };
}

/** The one Plotly config of every plot: nothing offers to send the data elsewhere. Plotly's defaults show a
 * "Share chart..." button that uploads the figure to Plotly Cloud (plotlyServerURL defaults to its address)
 * and a logo linking to plotly.com; both are off, and no server URL is given. */
export const PLOT_CONFIG = {
  displaylogo: false,
  showSendToCloud: false,
  showEditInChartStudio: false,
  plotlyServerURL: "",
  responsive: true,
  modeBarButtonsToRemove: ["sendChartToCloud", "sendDataToCloud", "editInChartStudio", "lasso2d", "select2d"],
};

/** Whether the system asks for dark colours (prefers-color-scheme); the CSS follows the same query. */
export const isDark = () => window.matchMedia("(prefers-color-scheme: dark)").matches;

export function plotLayout(extra = {}) {
  const dark = isDark();
  const grid = dark ? "#34404c" : "#e6eaef";
  return {
    margin: { l: 58, r: 12, t: 28, b: 38 },
    font: { family: "system-ui, sans-serif", size: 11, color: dark ? "#dbe3ec" : "#1d2733" },
    paper_bgcolor: dark ? "#1c242d" : "#fff",
    plot_bgcolor: dark ? "#1c242d" : "#fff",
    legend: { orientation: "h", y: -0.22, font: { size: 10 } },
    hovermode: "closest",
    hoverlabel: dark ? { bgcolor: "#222c37", font: { color: "#dbe3ec" } } : {},
    ...extra,
    xaxis: { gridcolor: grid, zerolinecolor: grid, ...extra.xaxis },
    yaxis: { gridcolor: grid, zerolinecolor: grid, ...extra.yaxis },
  };
}

export const AXIS_COLORS = { x: "#1f77b4", y: "#2ca02c", z: "#d62728" };
