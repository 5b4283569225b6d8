// url.js: the view state a URL holds, and back.
import { test } from "node:test";
import assert from "node:assert/strict";
import { DEFAULTS, isNewEntry, parseState, stateQuery } from "../../web/js/url.js";

test("a bookmark of a comparison reads back as its view, runs and settings", () => {
  const state = parseState("?view=compare&runs=2,3,4,5,6,7&axis=y&scale=linear&preset=ilc-rc&smooth=0.9&target=0.01&clip=1e-12");
  assert.equal(state.view, "compare");
  assert.deepEqual(state.selected, [2, 3, 4, 5, 6, 7]);
  assert.equal(state.axis, "y");
  assert.equal(state.scale, "linear");
  assert.equal(state.preset, "ilc-rc");
  assert.equal(state.smooth, 0.9);
  assert.equal(state.target, 0.01);
  assert.equal(state.clip, "1e-12");
});

test("the runs table's query is in the URL", () => {
  const state = parseState("?view=runs&q=fig15&tag=sweep-3&scheme=rc-2-current&status=done&origin=single&sort=final_mse&condition=gain+1.3");
  assert.deepEqual([state.search, state.tag, state.scheme, state.status, state.origin, state.sort, state.condition],
    ["fig15", "sweep-3", "rc-2-current", "done", "single", "final_mse", "gain 1.3"]);
  assert.equal(stateQuery(state), "view=runs&q=fig15&tag=sweep-3&scheme=rc-2-current&status=done&condition=gain+1.3&origin=single&sort=final_mse");
});

test("what is malformed falls back to its default, and duplicates or bad ids in runs= are dropped", () => {
  const state = parseState("?view=nowhere&runs=3,x,-1,3,0,2.5,9&axis=w&smooth=0.5&target=2&status=lost&origin=mars&sort=weights&clip=7");
  assert.equal(state.view, "runs");
  assert.deepEqual(state.selected, [3, 9]);
  assert.equal(state.axis, "all");
  assert.equal(state.smooth, 0);
  assert.equal(state.target, 0);
  assert.equal(state.status, "");
  assert.equal(state.origin, "");
  assert.equal(state.sort, "-created_at");
  assert.equal(state.clip, "");
});

test("a state at its defaults writes the view alone; every other setting round-trips", () => {
  assert.equal(stateQuery(structuredClone(DEFAULTS)), "view=runs");
  const state = { ...structuredClone(DEFAULTS), view: "run", runId: 12, trial: 4, selected: [5, 1], group: "condition", sort: "-final_mse" };
  const query = stateQuery(state);
  assert.equal(query, "view=run&runs=5,1&run=12&trial=4&sort=-final_mse&group=condition");
  assert.deepEqual(parseState(`?${query}`), state);
});

test("another view or another run's detail is a new history entry; a tick or a filter is not", () => {
  const state = { ...structuredClone(DEFAULTS), view: "run", runId: 3 };
  assert.equal(isNewEntry(state, { view: "compare" }), true);
  assert.equal(isNewEntry(state, { runId: 4 }), true);
  assert.equal(isNewEntry({ ...state, view: "runs" }, { runId: 4 }), false);
  assert.equal(isNewEntry(state, { selected: [1] }), false);
  assert.equal(isNewEntry(state, { view: "run", tag: "paper" }), false);
});
