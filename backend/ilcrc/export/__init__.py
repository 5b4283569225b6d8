"""A designed controller out of ilcrc for a rig's real-time target (issue 29): per axis, as JSON, MAT or C99.

    export = controller_export(spec, run_id=None)      design the spec; every axis in its stepped form
    export_files(export, "json" | "mat" | "c")         {file name: bytes}: controller.json, controller.mat, or
                                                       ilcrc_controller.h + ilcrc_controller.c

The content (`content`) is one tree for JSON and MAT; the C writer (`c99`) turns the same stepped form into fixed
arrays and three functions per axis. `ilcrc export` and `GET /api/runs/{id}/controller` call these.
"""

from __future__ import annotations

from .c99 import c_sources
from .content import FORMAT, HOW_TO_STEP, ControllerExport, controller_export, spec_hash
from .json_file import json_bytes
from .mat_file import mat_bytes

__all__ = ["FORMAT", "FORMATS", "HOW_TO_STEP", "ControllerExport", "controller_export", "export_files", "spec_hash"]

FORMATS = ("json", "mat", "c")


def export_files(export: ControllerExport, fmt: str) -> dict[str, bytes]:
    """The files of `export` in format `fmt` (one of FORMATS; ValueError otherwise)."""
    if fmt == "json":
        return {"controller.json": json_bytes(export)}
    if fmt == "mat":
        return {"controller.mat": mat_bytes(export)}
    if fmt == "c":
        return {name: text.encode() for name, text in c_sources(export).items()}
    raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
