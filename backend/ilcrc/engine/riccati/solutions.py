"""Riccati solutions remembered between designs: the last few in memory, and on disk in the directory given
to `use_directory` (the service gives its worker processes one, so that they share them), else the one the
environment variable ILCRC_SOLUTIONS names.

A user tuning q1, q2, r re-solves only the state-feedback equation; the estimator's, which those weights do
not touch, is found here. Keys hash A, B, Q, R (their nonzeros) with the ilcrc and numpy versions, so a
remembered answer has the bits a cold solve would give; `dlqr` stores X alone and checks its residual again
before using it. Files are written atomically; the directory is trimmed to `DISK_BYTES`, oldest first; an
unreadable file is ignored.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np

from ...version import __version__
from .sparsity import nonzeros

__all__ = ["DISK_BYTES", "ENV", "MEMORY", "forget", "forgotten", "key", "load", "save", "use_directory"]

ENV = "ILCRC_SOLUTIONS"
MEMORY = 4
"""Solutions kept in memory (each holds an n x n X: 32 MB at N = 2000)."""
DISK_BYTES = 1 << 30
"""Largest total size of the directory's solution files."""

Fields = dict[str, np.ndarray]
_memory: OrderedDict[str, Fields] = OrderedDict()
_lock = threading.Lock()
_chosen: list[Path | None] = []  # set by use_directory: this process's store, over the environment's
_forgets = [0]  # how many times `forget` ran in this process


def use_directory(directory: Path | str | None) -> None:
    """Keep solutions on disk in `directory` in this process (None: in memory only), whatever ILCRC_SOLUTIONS says."""
    _chosen[:] = [None if directory is None else Path(directory)]


def key(*arrays: np.ndarray) -> str:
    """A hex digest of the arrays (shapes, and the positions and values of their nonzeros) and the software
    versions. The augmented systems' A and Q are almost all zeros (at N = 2000, 32 MB each with about 10^4
    nonzeros): hashing the nonzeros alone costs one scan instead of digesting every byte."""
    digest = hashlib.blake2b(f"{__version__} {np.__version__}".encode(), digest_size=20)
    for array in arrays:
        flat = np.asarray(array, dtype=float).reshape(-1)
        where = nonzeros(flat)
        digest.update(str(np.shape(array)).encode() + where.tobytes() + flat[where].tobytes())
    return digest.hexdigest()


def load(name: str) -> Fields | None:
    """The fields saved under `name` (read-only arrays), from memory, else from disk, else None."""
    with _lock:
        if name in _memory:
            _memory.move_to_end(name)
            return _memory[name]
    directory = _directory()
    if directory is None:
        return None
    try:
        with np.load(directory / f"{name}.npz", allow_pickle=False) as data:
            fields = {field: data[field] for field in data.files}
    except (OSError, ValueError):
        return None
    _remember(name, fields)
    return fields


def save(name: str, fields: Fields) -> None:
    """Keep `fields` under `name` (the arrays become read-only)."""
    _remember(name, fields)
    directory = _directory()
    if directory is None:
        return
    tmp = None
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(fd, "wb") as out:
            np.savez(out, **fields)  # type: ignore[arg-type]  # numpy's stub reads **fields as allow_pickle
        os.replace(tmp, directory / f"{name}.npz")
        tmp = None
        _trim(directory)
    except OSError:
        pass  # a store that cannot be written only costs the next design its time
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


def forget() -> None:
    """Drop what memory holds (the benchmark times cold designs; disk is left alone)."""
    with _lock:
        _memory.clear()
        _forgets[0] += 1


def forgotten() -> int:
    """How many times `forget` ran in this process: what remembers designs made from these solutions
    (`run.design_axes`) drops them when it changed."""
    return _forgets[0]


def _remember(name: str, fields: Fields) -> None:
    for array in fields.values():
        array.flags.writeable = False
    with _lock:
        _memory[name] = fields
        while len(_memory) > MEMORY:
            _memory.popitem(last=False)


def _directory() -> Path | None:
    if _chosen:
        return _chosen[0]
    value = os.environ.get(ENV)
    return Path(value) if value else None


def _trim(directory: Path) -> None:
    files = sorted(directory.glob("*.npz"), key=lambda path: path.stat().st_mtime)
    total = sum(path.stat().st_size for path in files)
    for path in files:
        if total <= DISK_BYTES:
            break
        total -= path.stat().st_size
        path.unlink(missing_ok=True)
