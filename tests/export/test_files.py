"""The JSON and MAT exports read back (json, scipy.io.loadmat) hold what was designed, and stepped by this test's
own plain reading of their documented step (np.roll for the shift: nothing shared with the product) give the
Python Stepper's u to 1e-12 of its size through two trials, for the seven schemes, a band-limited model and a
coupled 2x2 plant."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest
import scipy.io

from ilcrc import __version__
from ilcrc.engine import Scheme, default_weights
from ilcrc.export import controller_export, export_files, spec_hash

from .cases import CASES, case_id, python_inputs, stepper_outputs, tolerance


def _from_json(data: bytes, name: str) -> dict:
    doc = json.loads(data)
    axis = doc[name]
    n = axis["n_samples"]
    rings = [
        {
            "channels": ring["channels"],
            "read": np.array(ring["read"], dtype=float).reshape(-1, ring["channels"] * n),
            "inject": np.array(ring["inject"], dtype=float).reshape(ring["channels"] * n, -1),
        }
        for ring in axis["rings"]
    ]
    assert np.array(axis["mix"]).shape[1] == max(stop for _, stop in axis["mix_columns"].values())
    return {**axis, "rings": rings, "mix": np.array(axis["mix"]), "reset": np.array(axis["reset"], bool), "doc": doc}


def _from_mat(data: bytes, name: str) -> dict:
    mat = scipy.io.loadmat(io.BytesIO(data))
    axis = mat[name][0, 0]
    n = int(axis["n_samples"][0, 0])
    rings = []
    for cell in axis["rings"].ravel():
        ring = cell[0, 0]
        rings.append({"channels": int(ring["channels"][0, 0]), "read": ring["read"], "inject": ring["inject"]})
        assert ring["read"].shape[1] == ring["channels"][0, 0] * n
    spans = {key: tuple(int(v) for v in axis["mix_rows"][0, 0][key][0]) for key in axis["mix_rows"].dtype.names}
    doc = {key: str(mat[key][0]) for key in ("format", "engine_version", "spec_hash", "how_to_step")}
    return {
        "n_samples": n,
        "states": int(axis["states"][0, 0]),
        "rings": rings,
        "mix": axis["mix"],
        "mix_rows": spans,
        "reset": axis["reset"][:, 0].astype(bool),
        "resets_between_trials": bool(axis["resets_between_trials"][0, 0]),
        "reference": axis["reference"],
        "doc": doc,
    }


def _step_all(axis: dict, r: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The documented step, plainly: rings as (channels, N) arrays shifted by np.roll."""
    n = axis["n_samples"]
    rings = [np.zeros((ring["channels"], n)) for ring in axis["rings"]]
    x = np.zeros(axis["states"])
    spans = axis["mix_rows"]
    out = []
    for k in range(r.shape[0]):
        if k and axis["resets_between_trials"]:
            x[axis["reset"]] = 0.0
        for i in range(n):
            reads = [ring["read"] @ w.ravel() for ring, w in zip(axis["rings"], rings, strict=True)]
            z = np.concatenate([*reads, x, r[k, i] - y[k, i], *[w[:, 0] for w in rings]])
            v = axis["mix"] @ z
            out.append(v[slice(*spans["u"])])
            for j, (ring, w) in enumerate(zip(axis["rings"], rings, strict=True)):
                name = list(spans)[1 + j].removeprefix("tail_")
                shifted = np.roll(w, -1, axis=1)
                shifted[:, n - 1] += v[slice(*spans[f"tail_{name}"])]
                rings[j] = shifted + (ring["inject"] @ v[slice(*spans[f"inject_{name}"])]).reshape(w.shape)
            x = v[slice(*spans["x_next"])]
    return np.array(out).reshape(r.shape[0], n, -1)


@pytest.mark.parametrize("fmt", ["json", "mat"])
@pytest.mark.parametrize("spec", CASES, ids=case_id)
def test_the_file_read_back_and_stepped_is_the_stepper(spec: dict, fmt: str) -> None:
    name, r, y = python_inputs(spec)
    ((file, data),) = export_files(controller_export(spec, run_id=7), fmt).items()
    assert file == f"controller.{fmt}"
    axis = (_from_json if fmt == "json" else _from_mat)(data, name)
    expected = stepper_outputs(spec, r, y)
    np.testing.assert_array_equal(np.asarray(axis["reference"]), r[0])
    assert axis["doc"]["spec_hash"] == spec_hash(spec) and axis["doc"]["engine_version"] == __version__
    assert "Between ILC trials" in axis["doc"]["how_to_step"]
    mine = _step_all(axis, r, y)
    assert np.max(np.abs(mine - expected)) <= tolerance(spec) * np.max(np.abs(expected))


def test_the_json_export_says_where_it_came_from_and_in_which_units() -> None:
    spec = {"scheme": {"mode": "rc", "models": 1, "error_path": "current"}, "axes": {"x": {}, "y": {}}}
    doc = json.loads(export_files(controller_export(spec, run_id=12), "json")["controller.json"])
    assert doc["format"] == "ilcrc-controller/1" and doc["run_id"] == 12 and doc["axis_names"] == ["x", "y"]
    assert doc["units"] == {"t": "s", "r": "m", "y": "m", "e": "m", "u": "V"}
    assert doc["scheme"] == spec["scheme"] and json.loads(doc["spec_json"])["scheme"] == spec["scheme"]
    x = doc["x"]
    assert (x["dt"], x["n_samples"], x["outputs"], x["inputs"], x["harmonics"]) == (0.01, 200, 1, 1, None)
    assert x["weights"] == default_weights(Scheme(**spec["scheme"])).model_dump()
    assert [ring["name"] for ring in x["rings"]] == ["phi"] and not x["resets_between_trials"]
    assert not any(x["reset"])  # RC resets nothing
