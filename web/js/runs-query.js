// The runs table's query: the URL's filters as GET /api/runs parameters, and what the table says about them.
// Pure functions (no DOM), unit-tested under node --test.

import { countText, plural } from "./format.js";

export const PAGE = 100;

/** The scheme filter's value as API parameters: a variant's key (its scheme from the catalog), "mode:ilc" or
 * "mode:rc", or "family:NAME" (a classical baseline); "" is every scheme. */
export function schemeParams(value, variants) {
  if (!value) return {};
  if (value.startsWith("mode:")) return { mode: value.slice(5) };
  if (value.startsWith("family:")) return { family: value.slice(7) };
  const variant = variants.find((v) => v.key === value);
  return variant ? { family: "internal-model", ...variant.scheme } : { family: value };
}

/** GET /api/runs parameters of the table's query at `offset`. */
export function listParams(state, variants, offset = 0, limit = PAGE) {
  const params = { ...schemeParams(state.scheme, variants), sort: state.sort, limit, offset };
  for (const [param, key] of [["q", "search"], ["tag", "tag"], ["status", "status"], ["condition", "condition"], ["origin", "origin"]]) {
    if (state[key]) params[param] = state[key];
  }
  return params;
}

/** The key of a query: two states with the same key list the same runs. */
export const queryKey = (state) => JSON.stringify(["search", "tag", "scheme", "status", "condition", "origin", "sort"].map((k) => state[k]));

/** Whether the table's query narrows the runs at all (the sort does not). */
export const isFiltered = (state) => ["search", "tag", "scheme", "status", "condition", "origin"].some((k) => state[k]);

const ORIGIN_TEXT = { single: "launched on their own", sweep: "made by a sweep", tuning: "made by a tuning", study: "made by a study" };

/** The filters in words: ["“fig15”", "tag paper", "status done"]. */
export function filterWords(state) {
  const out = [];
  if (state.search) out.push(`“${state.search}”`);
  if (state.scheme) out.push(`scheme ${state.scheme.replace(/^(mode|family):/, "")}`);
  if (state.tag) out.push(`tag ${state.tag}`);
  if (state.status) out.push(`status ${state.status}`);
  if (state.condition) out.push(`condition ${state.condition}`);
  if (state.origin) out.push(ORIGIN_TEXT[state.origin]);
  return out;
}

/** The line above the table: how many runs are shown of how many match, of how many there are, and what is
 * ticked; `more` whether a "load more" is due. */
export function summaryText({ shown, count, total, ticked, state }) {
  const filtered = isFiltered(state);
  const of = filtered ? `${countText(count)} matching ${filterWords(state).join(", ")} (${plural(total, "run")} in all)`
    : plural(count, "run");
  return { text: `${countText(shown)} of ${of} · ${countText(ticked)} ticked`, more: shown < count };
}

/** What an empty table says: nothing stored yet, or nothing matches (and which filters to clear). */
export function emptyText({ count, total, state }) {
  if (count > 0) return "";
  if (!total) return "none";
  return `No run matches ${filterWords(state).join(", ")} among the ${plural(total, "run")}.`;
}
