// A comparison's curves as CSV text: one row per trial, a column per curve. Pure (no DOM), unit-tested.

export const csvCell = (v) => (/[",\n]/.test(v) ? `"${v.replace(/"/g, '""')}"` : v);

/** `columns` ([{head, y}]) as CSV: a "trial" column 1..n, then each column's values, empty past its end. */
export function csvText(columns) {
  const n = Math.max(0, ...columns.map((c) => c.y.length));
  const lines = [["trial", ...columns.map((c) => c.head)].map(csvCell).join(",")];
  for (let k = 0; k < n; k++) lines.push([k + 1, ...columns.map((c) => (k < c.y.length ? String(c.y[k]) : ""))].join(","));
  return `${lines.join("\n")}\n`;
}
