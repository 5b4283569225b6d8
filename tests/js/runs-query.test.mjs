// runs-query.js: the table's URL query as GET /api/runs parameters, and what the table says about it.
import { test } from "node:test";
import assert from "node:assert/strict";
import { DEFAULTS } from "../../web/js/url.js";
import { emptyText, isFiltered, listParams, queryKey, schemeParams, summaryText } from "../../web/js/runs-query.js";

const VARIANTS = [{ key: "rc-2-current", scheme: { mode: "rc", models: 2, error_path: "current" } }];
const state = (patch = {}) => ({ ...structuredClone(DEFAULTS), ...patch });

test("a scheme filter names a variant, a mode or a family", () => {
  assert.deepEqual(schemeParams("rc-2-current", VARIANTS), { family: "internal-model", mode: "rc", models: 2, error_path: "current" });
  assert.deepEqual(schemeParams("mode:ilc", VARIANTS), { mode: "ilc" });
  assert.deepEqual(schemeParams("family:plug-in-rc", VARIANTS), { family: "plug-in-rc" });
  assert.deepEqual(schemeParams("", VARIANTS), {});
});

test("the list's parameters carry every filter, the sort and the page", () => {
  const s = state({ search: "fig15", tag: "paper", scheme: "mode:rc", status: "done", condition: "design model", origin: "single", sort: "final_mse" });
  assert.deepEqual(listParams(s, VARIANTS, 200), { mode: "rc", sort: "final_mse", limit: 100, offset: 200, q: "fig15", tag: "paper",
    status: "done", condition: "design model", origin: "single" });
  assert.deepEqual(listParams(state(), VARIANTS), { sort: "-created_at", limit: 100, offset: 0 });
});

test("the query key changes with every filter and the sort, not with ticks or the view", () => {
  const base = queryKey(state());
  assert.equal(queryKey(state({ selected: [1, 2], view: "compare", axis: "y" })), base);
  for (const patch of [{ search: "a" }, { tag: "t" }, { scheme: "mode:ilc" }, { status: "done" }, { condition: "c" }, { origin: "sweep" }, { sort: "name" }]) {
    assert.notEqual(queryKey(state(patch)), base, JSON.stringify(patch));
  }
  assert.equal(isFiltered(state({ sort: "name" })), false);
  assert.equal(isFiltered(state({ tag: "sweep-3" })), true);
});

test("a filtered list says N of M, what it is filtered by, and that more can be loaded", () => {
  const s = state({ tag: "sweep-3" });
  assert.deepEqual(summaryText({ shown: 100, count: 120, total: 1850, ticked: 2, state: s }),
    { text: "100 of 120 matching tag sweep-3 (1 850 runs in all) · 2 ticked", more: true });
  assert.deepEqual(summaryText({ shown: 600, count: 600, total: 600, ticked: 0, state: state() }),
    { text: "600 of 600 runs · 0 ticked", more: false });
});

test("an empty table says whether nothing is stored or nothing matches", () => {
  assert.equal(emptyText({ count: 0, total: 0, state: state() }), "none");
  assert.equal(emptyText({ count: 0, total: 600, state: state({ search: "fig15", origin: "sweep" }) }),
    "No run matches “fig15”, made by a sweep among the 600 runs.");
  assert.equal(emptyText({ count: 3, total: 600, state: state({ search: "fig15" }) }), "");
});
