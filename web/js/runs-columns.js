// The runs table's column chooser: which columns show, remembered in this browser (one style rule per hidden
// column).

import { el } from "./ui.js";

const COLUMNS_KEY = "ilcrc.runs-hidden-columns";
const ALWAYS = new Set(["id", "name"]);

function hiddenColumns() {
  try { return new Set(JSON.parse(localStorage.getItem(COLUMNS_KEY) || "[]")); } catch { return new Set(); }
}

/** Hide the columns in `hidden` (one style rule each) and remember them. */
function showColumns(hidden) {
  const style = document.getElementById("runs-columns-style") || document.head.appendChild(el("style", { id: "runs-columns-style" }));
  style.textContent = [...hidden].map((k) => `#runs-table .col-${k} { display: none; }`).join("\n");
  try { localStorage.setItem(COLUMNS_KEY, JSON.stringify([...hidden])); } catch { /* storage off: not remembered */ }
}

/** The "Columns" menu of `columns` (key, label): a box per column but the number and the name. */
export function columnChooser(columns) {
  const hidden = hiddenColumns();
  showColumns(hidden);
  const boxes = columns.filter((c) => !ALWAYS.has(c.key)).map((c) => el("label.check", {},
    el("input", { type: "checkbox", name: "column", value: c.key, checked: !hidden.has(c.key), onchange: (e) => {
      if (e.target.checked) hidden.delete(c.key); else hidden.add(c.key);
      showColumns(hidden);
    } }), c.label));
  return el("details.menu.columns", { id: "runs-columns" },
    el("summary", { title: "choose the columns of the table (remembered in this browser)" }, "Columns"),
    el("div.menu-items", {}, boxes));
}

