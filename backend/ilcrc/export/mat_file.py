"""The export as a MATLAB file (`scipy.io.savemat`, MAT 5): the content's tree, a struct per axis named by the axis,
its rings a cell array of structs, `how_to_step` a text variable. `scipy.io.loadmat(path)` reads it back (fields of
a struct as `m["x"][0, 0]["mix"]`; `squeeze_me=True` drops the singleton dimensions of 1-row gains)."""

from __future__ import annotations

import io
from typing import Any

import numpy as np
from scipy.io import savemat

from .content import ControllerExport, fields

__all__ = ["mat_bytes"]


def mat_bytes(export: ControllerExport) -> bytes:
    """The MAT 5 file's bytes."""
    out = io.BytesIO()
    savemat(out, {name: _mat(value) for name, value in fields(export, np.asarray).items()}, oned_as="column")
    return out.getvalue()


def _mat(value: Any) -> Any:
    """JSON-like values as savemat takes them: None as an empty matrix, lists of structs or strings (or none:
    a band-limited model's rings) as cells."""
    if value is None:
        return np.zeros((0, 0))
    if isinstance(value, dict):
        return {key: _mat(item) for key, item in value.items()}
    if isinstance(value, list) and (not value or any(isinstance(item, dict | str) for item in value)):
        cell = np.empty((len(value), 1), dtype=object)
        for i, item in enumerate(value):
            cell[i, 0] = _mat(item)
        return cell
    if isinstance(value, list):
        return np.asarray(value, dtype=float).reshape(1, -1)
    if isinstance(value, bool):
        return np.array([[value]])
    return value
