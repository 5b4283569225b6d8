// measured.js: a measured run's mark, the "Measured vs simulated" preset's runs, the line that tells measured from
// simulated, and a measured trial minus its simulation.
import { test } from "node:test";
import assert from "node:assert/strict";
import {
  MEASURED_QUERY, designIds, designOf, differenceText, differences, isMeasured, kindStyle, markOf, measuredVsSimulated,
  mixesKinds, sourceText,
} from "../../web/js/measured.js";

const sim = (id) => ({ id, kind: "simulated", design_run_id: null, status: "done" });
const meas = (id, design, measurement = {}) => ({ id, kind: "measured", design_run_id: design, status: "done", measurement });

test("a measured run is marked with its design run and says where its trials came from; a simulated run is not", () => {
  assert.equal(markOf(sim(1)), null);
  const upload = markOf(meas(5, 2, { source: { tool: "upload", format: "npz" }, ended: "imported" }));
  assert.equal(upload.text, "measured · #2");
  assert.equal(upload.title, "trials measured against run #2's design, from an uploaded NPZ file; ended: imported");
  const bridged = markOf(meas(6, 2, { source: { tool: "ilcrc rig bridge", controller: "compiled" } }));
  assert.equal(bridged.title, "trials measured against run #2's design, from ilcrc rig bridge (compiled controller)");
  const orphan = markOf(meas(7, null));
  assert.equal(orphan.text, "measured");
  assert.match(orphan.title, /a design run since deleted, from a rig$/);
  assert.deepEqual([sourceText(sim(1)), sourceText(meas(5, 2))], ["the model (simulated)", "a rig (measured)"]);
});

test("the preset asks for the newest finished measured runs, then for their design runs, and shows both in id order", () => {
  assert.deepEqual(MEASURED_QUERY, { kind: "measured", status: "done", sort: "-id", limit: 6 });
  const measured = [meas(9, 4), meas(8, 2), meas(7, 4), meas(6, null)];
  assert.deepEqual(designIds(measured), [2, 4]); // once each; a deleted design asks for nothing
  const shown = measuredVsSimulated(measured, [sim(4), sim(2)]);
  assert.deepEqual(shown.map((r) => r.id), [2, 4, 6, 7, 8, 9]);
  assert.deepEqual(measuredVsSimulated([], []), []);
  // a measured run among the answered "designs" (an id reused by nothing, but a wrong answer) is not a design
  assert.deepEqual(measuredVsSimulated([meas(9, 4)], [meas(4, 1)]).map((r) => r.id), [9]);
});

test("beside simulated runs, a measured run takes its design's colour key, dotted, then dashed and dash-dot", () => {
  const runs = [sim(2), meas(9, 2), meas(5, 2), meas(7, 3), sim(3)];
  assert.equal(mixesKinds(runs), true);
  assert.equal(mixesKinds([sim(2), sim(3)]), false);
  assert.equal(mixesKinds([meas(9, 2)]), false);
  assert.deepEqual(runs.map(designOf), [2, 2, 2, 3, 3]);
  assert.deepEqual(runs.map((r) => kindStyle(r, runs).dash), ["solid", "dash", "dot", "dot", "solid"]);
  assert.deepEqual(runs.map((r) => kindStyle(r, runs).kind), ["simulated", "measured", "measured", "measured", "simulated"]);
  assert.equal(designOf(meas(7, null)), 7); // its design deleted: its own colour
  assert.equal(isMeasured(undefined), false);
});

test("a measured trial minus the simulation: Δy and Δe per axis and channel, the largest |Δ| of y, e and u", () => {
  const trial = (y, e, u) => ({ dt: 0.01, axes: { x: { y: [y], e: [e], u: [u] }, z: { y: [y], e: [e], u: [u] } } });
  const simulated = trial([0, 1, 2], [0, 0, 0], [1, 1, 1]);
  const measured = trial([0, 1.5, 1.75], [0, -0.5, 0.25], [1, 3, 1]);
  delete simulated.axes.z; // an axis the simulation lacks is left out
  const { curves, worst } = differences(measured, simulated);
  assert.deepEqual(curves.map((c) => c.name), ["X Δy", "X Δe"]);
  assert.deepEqual(curves[0].diff, [0, 0.5, -0.25]);
  assert.deepEqual(curves[0].t, [0, 0.01, 0.02]);
  assert.deepEqual(worst, { y: 0.5, e: 0.5, u: 2 });
  const two = { dt: 0.01, axes: { y: { y: [[1], [2]], e: [[0], [0]], u: [[0]] } } };
  assert.deepEqual(differences(two, two).curves.map((c) => c.name), ["Y1 Δy", "Y2 Δy", "Y1 Δe", "Y2 Δe"]);
  assert.equal(differenceText(3, worst), "Largest |measured − simulated| in trial 3: y 0.5 m, e 0.5 m, u 2 V "
    + "(the simulation is the design run's own trial 3: the model, not the rig).");
});
