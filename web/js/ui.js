// Small DOM helpers shared by the views: elements, toasts, throttling, the plots' config and layout.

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

// the text helpers live in format.js (pure, unit-tested); the views import them from here as before
export { fmt, fmtExact, schemeKey, schemeShort, schemeTiny, timeText } from "./format.js";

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
