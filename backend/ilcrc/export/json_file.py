"""The export as one JSON document: the content's tree with every array as nested lists (a matrix as its rows,
a ring's `read` as its h rows of c N gains, `inject` as its c N rows of g gains), floats written exactly."""

from __future__ import annotations

import json

import numpy as np

from .content import ControllerExport, fields

__all__ = ["json_bytes"]


def json_bytes(export: ControllerExport) -> bytes:
    """The UTF-8 JSON document (floats as Python's repr: they read back to the same doubles)."""
    return json.dumps(fields(export, np.ndarray.tolist), allow_nan=False).encode()
