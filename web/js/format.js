// Numbers, times and schemes as text: pure functions (no DOM), unit-tested under node --test (tests/js/).

/** A measured value at `digits` significant digits: 0.0123, 1.55e-9 (exponents past 1e4 and below 1e-3). */
export const fmt = (v, digits = 3) => {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  if (v === 0) return "0";
  const a = Math.abs(v);
  return a >= 1e4 || a < 1e-3 ? v.toExponential(digits - 1) : Number(v.toPrecision(digits)).toString();
};

/** A weight as typed: every significant digit (631, not 6.3e2 rounded to 630); powers of ten as 1e-5. */
export function fmtExact(v) {
  if (typeof v !== "number") return v === undefined || v === null ? "–" : String(v);
  const a = Math.abs(v);
  if (v !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential().replace("e+", "e");
  return String(Number(v.toPrecision(12)));
}

export const RANK_DIGITS = { min: 3, max: 6 };

/** The fewest significant digits (3 to 6) at which the distinct finite values of `values` still read distinct,
 * so that a column of final MSEs can be ranked by eye (1.5512e-9 and 1.5518e-9, not 1.55e-9 twice). Six at the
 * most: runs that differ past the sixth digit differ by round-off and seeds, and read as equal. */
export function rankDigits(values) {
  const distinct = [...new Set(values.filter((v) => typeof v === "number" && Number.isFinite(v)))];
  for (let d = RANK_DIGITS.min; d < RANK_DIGITS.max; d++) {
    if (new Set(distinct.map((v) => fmt(v, d))).size === distinct.length) return d;
  }
  return RANK_DIGITS.max;
}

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

/** A count with thin-space thousands: 10 000. */
export const countText = (n) => String(n).replace(/\B(?=(\d{3})+(?!\d))/g, " ");

/** "1 run", "12 runs". */
export const plural = (n, noun) => `${countText(n)} ${noun}${n === 1 ? "" : "s"}`;
