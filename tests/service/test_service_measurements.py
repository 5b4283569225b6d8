"""POST /api/runs/{id}/measurements and `ilcrc import` against a real service: a file of measured trials (CSV, NPZ,
MAT) becomes a finished run of kind `measured` linked to its design run, with metrics from the same code as a
simulated run's; every kind of bad upload is a 422 naming the row, column or field, and stores nothing."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import httpx
import numpy as np
import pytest
import scipy.io

from ilcrc.engine import run as run_spec
from tests.support.api import CLIENT_HEADERS, wait_status
from tests.support.live_server import LiveService

SPEC = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "samples": 20,
    "trials": 3,
    "axes": {"x": {}, "z": {}},
    "noise": {"std": 1e-5, "seed": 4},
}
N, DT = 20, 0.01


@pytest.fixture(scope="module")
def design(service: LiveService) -> int:
    created = httpx.post(f"{service.url}/api/runs", json={"spec": SPEC}, timeout=30)
    assert created.status_code == 202, created.text
    return wait_status(service.url, created.json()["id"], {"done"})["id"]


@pytest.fixture(scope="module")
def measured() -> dict[str, dict[str, np.ndarray]]:
    """What the rig would have measured: the engine's own run of the spec (y as measured: r - e)."""
    result = run_spec(SPEC)
    return {name: {"r": axis.r, "y": axis.r - axis.e, "u": axis.u, "e": axis.e} for name, axis in result.axes.items()}


def _csv(signals: dict, *, header: list[str] | None = None, trials: int = 3, names: tuple = ("y", "u")) -> bytes:
    """The documented CSV: trial, sample, t[s], then per axis each signal's channel 0."""
    columns = header or ["trial", "sample", "t[s]"] + [
        f"{s}_{axis}0[{'V' if s == 'u' else 'm'}]" for axis in signals for s in names
    ]
    lines = [",".join(columns)]
    for k in range(trials):
        for i in range(N):
            row = [str(k + 1), str(i), repr(i * DT)]
            for axis in signals:
                for s in names:
                    x = signals[axis][s]
                    row.append(repr(float((x if x.ndim == 2 else x[k])[i, 0])))
            lines.append(",".join(row))
    return ("\n".join(lines) + "\n").encode()


def _npz(**fields: object) -> bytes:
    out = io.BytesIO()
    np.savez(out, **fields)
    return out.getvalue()


def _upload(service: LiveService, design: int, data: bytes, **params: object) -> httpx.Response:
    headers = {**CLIENT_HEADERS, "Content-Type": "application/octet-stream"}
    return httpx.post(
        f"{service.url}/api/runs/{design}/measurements", content=data, params=params, headers=headers, timeout=120
    )


def _runs(service: LiveService) -> int:
    return httpx.get(f"{service.url}/api/runs", params={"limit": 1}, timeout=30).json()["count"]


def _same_as_design(service: LiveService, design: int, run: dict, trials: int = 3) -> None:
    assert (run["kind"], run["design_run_id"], run["status"], run["progress"]["trials"]) == (
        "measured",
        design,
        "done",
        trials,
    )
    theirs = httpx.get(f"{service.url}/api/runs/{design}/metrics", timeout=30).json()
    ours = httpx.get(f"{service.url}/api/runs/{run['id']}/metrics", timeout=30).json()
    for name in ("mse", "effort", "peak"):
        np.testing.assert_allclose(ours[name], theirs[name][:trials], rtol=1e-12)
    for axis in ("x", "z"):
        np.testing.assert_allclose(ours["axes"][axis]["mse"], theirs["axes"][axis]["mse"][:trials], rtol=1e-12)


def test_a_csv_of_measured_trials_is_a_measured_run_with_the_simulations_metrics(service, design, measured) -> None:
    response = _upload(service, design, _csv(measured), name="rig, Monday", tags=["lab"])
    assert response.status_code == 201, response.text
    run = response.json()
    assert run["name"] == "rig, Monday" and run["tags"] == ["lab"]
    assert run["measurement"]["source"] == {"tool": "upload", "format": "csv", "bytes": len(_csv(measured))}
    _same_as_design(service, design, run)
    trial = httpx.get(f"{service.url}/api/runs/{run['id']}/trials/2", timeout=30).json()["axes"]["z"]
    np.testing.assert_array_equal(np.array(trial["y"]).T, measured["z"]["y"][1])
    rig = httpx.get(f"{service.url}/api/runs/{run['id']}/rig/2", timeout=30).json()
    assert rig["axes"] == {} and rig["measured"] is True  # the simulation's seeded streams are not the rig's
    both = f"{design},{run['id']}"
    for kind, ids in (("measured", [run["id"]]), ("simulated", [design])):  # the list filters by kind
        page = httpx.get(f"{service.url}/api/runs", params={"ids": both, "kind": kind}, timeout=30).json()
        assert [r["id"] for r in page["data"]] == ids and page["count"] == 1, (kind, page)
    refused = httpx.get(f"{service.url}/api/runs", params={"kind": "rig"}, timeout=30)
    assert refused.status_code == 422 and refused.json()["detail"][0]["loc"] == ["query", "kind"], refused.text


def test_npz_with_e_for_y_and_mat_with_every_signal(service, design, measured) -> None:
    units = np.array(["t=s", "r=m", "e=m", "u=V", "y=m"])
    npz = _npz(dt=DT, units=units, **{f"{s}_{a}": measured[a][s][..., 0] for a in measured for s in ("e", "u")})
    response = _upload(service, design, npz)
    assert response.status_code == 201, response.text
    _same_as_design(service, design, response.json())
    fields = {f"{s}_{a}": measured[a][s] for a in measured for s in ("y", "u", "e")}
    fields |= {f"r_{a}": np.broadcast_to(measured[a]["r"], measured[a]["y"].shape) for a in measured}
    mat = io.BytesIO()
    scipy.io.savemat(mat, {"dt": DT, "units": {"t": "s", "r": "m", "y": "m", "e": "m", "u": "V"}, **fields})
    response = _upload(service, design, mat.getvalue())
    assert response.status_code == 201, response.text
    _same_as_design(service, design, response.json())


def _bad_csv(measured: dict) -> dict[str, tuple[bytes, list, str]]:
    good = _csv(measured).decode().splitlines()

    def edit(row: int, col: int, value: str) -> bytes:
        lines = list(good)
        cells = lines[row - 1].split(",")
        cells[col] = value
        lines[row - 1] = ",".join(cells)
        return ("\n".join(lines) + "\n").encode()

    short = list(good)
    short[30] = ",".join(short[30].split(",")[:-1])
    return {
        "nan": (edit(25, 3, "nan"), ["body", "rows", 25, "y_x0[m]"], "must be finite"),
        "text": (edit(8, 4, "1.2.3"), ["body", "rows", 8, "u_x0[V]"], "is not a number"),
        "short row": (("\n".join(short) + "\n").encode(), ["body", "rows", 31], "has 6 fields; the header has 7"),
        "missing column": (_csv(measured, names=("y",)), ["body", "columns", "u_x0"], "needs the inputs u"),
        "wrong unit": (
            _csv(measured).replace(b"y_z0[m]", b"y_z0[mm]"),
            ["body", "columns", "y_z0[mm]"],
            "must be in m",
        ),
        "unknown axis": (_csv(measured).replace(b"y_z0[m]", b"y_q0[m]"), ["body", "columns", "y_q0[m]"], "axis 'q'"),
        "extra channel": (_csv(measured).replace(b"y_z0[m]", b"y_z1[m]"), ["body", "columns", "y_z1[m]"], "channel 1"),
        "wrong dt": (edit(5, 2, "0.0301"), ["body", "rows", 5, "t[s]"], "dt = 0.01 s"),
        "a short trial": (
            ("\n".join(good[:-1]) + "\n").encode(),
            ["body", "trials", 3],
            "has 19 samples; the design has N = 20",
        ),
        "samples out of order": (edit(6, 1, "7"), ["body", "rows", 6, "sample"], "is 7"),
    }


@pytest.mark.parametrize(
    "kind",
    [
        "nan",
        "text",
        "short row",
        "missing column",
        "wrong unit",
        "unknown axis",
        "extra channel",
        "wrong dt",
        "a short trial",
        "samples out of order",
    ],
)
def test_a_bad_csv_is_a_422_naming_where_and_stores_nothing(service, design, measured, kind) -> None:
    data, loc, words = _bad_csv(measured)[kind]
    before = _runs(service)
    response = _upload(service, design, data)
    assert response.status_code == 422, response.text
    (error,) = response.json()["detail"]
    assert error["loc"] == loc and words in error["msg"], error
    assert _runs(service) == before


def test_bad_npz_and_mat_files_and_too_many_trials_are_422s_naming_the_field(service, design, measured) -> None:
    units = np.array(["t=s", "y=m", "u=V"])
    fields = {f"{s}_{a}": measured[a][s][..., 0] for a in measured for s in ("y", "u")}
    many = {name: np.repeat(x[:1], 1001, axis=0) for name, x in fields.items()}
    wrong_n = {**fields, "y_x": fields["y_x"][:, :-1]}
    cases = [
        (_npz(dt=DT, units=units, **many), ["body", "trials"], "1001 trials: at most 1000"),
        (_npz(dt=0.001, units=units, **fields), ["body", "fields", "dt"], "the design's dt is 0.01 s"),
        (_npz(dt=DT, units=np.array(["t=s", "y=m", "u=mV"]), **fields), ["body", "fields", "units", "u"], "'mV'"),
        (_npz(dt=DT, units=units, **wrong_n), ["body", "fields", "y_x"], "(trials, N = 20, 1 channel(s))"),
        (
            _npz(dt=DT, units=units, **{k: v for k, v in fields.items() if k != "u_z"}),
            ["body", "fields", "u_z"],
            "missing",
        ),
        (_npz(dt=DT, **fields), ["body", "fields", "units"], "missing"),
    ]
    bad_y = {**fields, "y_x": fields["y_x"].copy()}
    bad_y["y_x"][2, 4] = np.inf
    cases.append((_npz(dt=DT, units=units, **bad_y), ["body", "fields", "y_x"], "trial 3, sample 4, channel 0 is inf"))
    mat = io.BytesIO()
    scipy.io.savemat(mat, {"dt": DT, "units": {"t": "s", "y": "m", "u": "volt"}, **fields})
    cases.append((mat.getvalue(), ["body", "fields", "units", "u"], "must be in V"))
    inconsistent = {
        **fields,
        **{f"r_{a}": np.broadcast_to(measured[a]["r"][:, 0], fields["y_x"].shape) for a in measured},
        **{f"e_{a}": measured[a]["e"][..., 0] + 1e-3 for a in measured},
    }
    cases.append(
        (
            _npz(dt=DT, units=np.array(["t=s", "y=m", "u=V", "r=m", "e=m"]), **inconsistent),
            ["body", "trials", 1, "x", "e"],
            "is not r - y",
        )
    )
    before = _runs(service)
    for data, loc, words in cases:
        response = _upload(service, design, data)
        assert response.status_code == 422, response.text
        (error,) = response.json()["detail"]
        assert error["loc"] == loc and words in error["msg"], error
    many_csv = _csv({"x": {"y": np.zeros((1001, N, 1)), "u": np.zeros((1001, N, 1))}}, trials=1001)
    small = httpx.post(f"{service.url}/api/runs", json={"spec": {**SPEC, "axes": {"x": {}}}}, timeout=30).json()["id"]
    response = _upload(service, small, many_csv)
    assert response.status_code == 422 and response.json()["detail"][0]["loc"] == ["body", "trials"]
    assert _runs(service) == before + 1  # only the design run made for the last case


def test_measured_runs_are_not_measured_against_and_unknown_runs_are_404(service, design, measured) -> None:
    measured_run = _upload(service, design, _csv(measured)).json()["id"]
    response = _upload(service, measured_run, _csv(measured))
    assert response.status_code == 409 and f"measure against its design run {design}" in response.json()["detail"]
    assert _upload(service, 999999, _csv(measured)).status_code == 404


def test_ilcrc_import_prints_the_measured_run_or_the_refusal(service, design, measured, tmp_path: Path) -> None:
    good, bad = tmp_path / "trials.csv", tmp_path / "bad.csv"
    good.write_bytes(_csv(measured))
    bad.write_bytes(_csv(measured).replace(b"u_x0[V]", b"u_x0[A]"))
    cli = [sys.executable, "-m", "ilcrc.cli", "import", "--design", str(design), "--url", service.url]
    done = subprocess.run([*cli, str(good), "--tag", "cli"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    run_id = int(done.stdout.split()[2])
    run = httpx.get(f"{service.url}/api/runs/{run_id}", timeout=30).json()
    assert run["kind"] == "measured" and run["tags"] == ["cli"] and "3 trial(s)" in done.stdout
    refused = subprocess.run([*cli, str(bad)], capture_output=True, text=True, timeout=120)
    assert refused.returncode == 1 and "HTTP 422" in refused.stderr
    (error,) = json.loads(refused.stderr.removeprefix("ilcrc: HTTP 422: "))
    assert error["loc"] == ["body", "columns", "u_x0[A]"] and error["msg"] == "unit 'A': u must be in V"


def _b64(x: np.ndarray) -> str:
    import base64

    return base64.b64encode(np.ascontiguousarray(x, dtype="<f8").tobytes()).decode()


def test_a_streamed_measured_run_takes_its_trials_in_order_and_refuses_what_does_not_fit(
    service, design, measured
) -> None:
    """The endpoints `ilcrc rig bridge` streams through: open, a trial at a time (a retry is a no-op), finish."""
    api = httpx.Client(base_url=f"{service.url}/api", headers=CLIENT_HEADERS, timeout=30)
    opened = api.post(f"/runs/{design}/measured", json={"trials": 3, "source": {"tool": "test"}})
    assert opened.status_code == 201, opened.text
    run = opened.json()
    assert (run["kind"], run["status"], run["design_run_id"]) == ("measured", "running", design)

    def body(k: int) -> dict:
        return {"axes": {a: {"y": _b64(measured[a]["y"][k]), "u": _b64(measured[a]["u"][k])} for a in measured}}

    url = f"/runs/{run['id']}/measured/trials"
    assert api.put(f"{url}/2", json=body(1)).status_code == 409  # trial 1 first
    assert api.put(f"{url}/1", json=body(0)).json() == {"trial": 1, "stored": True, "trials_done": 1}
    assert api.put(f"{url}/1", json=body(0)).json() == {"trial": 1, "stored": False, "trials_done": 1}
    short = body(1)
    short["axes"]["x"]["y"] = _b64(measured["x"]["y"][1][:-1])
    refused = api.put(f"{url}/2", json=short)
    assert refused.status_code == 422 and refused.json()["detail"][0]["loc"] == ["body", "axes", "x", "y"]
    assert "N = 20" in refused.json()["detail"][0]["msg"]
    nan = body(1)
    nan["axes"]["z"]["u"] = _b64(np.full((N, 1), np.nan))
    assert api.put(f"{url}/2", json=nan).json()["detail"][0]["loc"] == ["body", "axes", "z", "u"]
    missing = {"axes": {"x": body(1)["axes"]["x"]}}
    assert api.put(f"{url}/2", json=missing).json()["detail"][0]["loc"] == ["body", "axes"]
    assert api.put(f"{url}/2", json=body(1)).json()["stored"] is True
    finished = api.post(f"/runs/{run['id']}/measured/finish", json={"ended": "the test ended it"}).json()
    assert (finished["status"], finished["progress"]) == ("done", {"trial": 2, "trials": 2})
    assert finished["measurement"]["ended"] == "the test ended it"
    empty = api.post(f"/runs/{design}/measured", json={"trials": 3, "source": {"tool": "test"}}).json()
    ended = api.post(f"/runs/{empty['id']}/measured/finish", json={"ended": "the rig never spoke"})
    assert ended.status_code == 200, ended.text  # a run without a trial has no metrics: failed, and still readable
    assert (ended.json()["status"], ended.json()["error"]) == ("failed", "no trial was measured: the rig never spoke")
    assert api.get(f"/runs/{empty['id']}").status_code == 200 and api.get("/runs").status_code == 200
    assert api.put(f"{url}/3", json=body(2)).status_code == 409  # its stream has ended
    _same_as_design(service, design, finished, trials=2)
