"""Which store functions run on which database (scripts/store-audit.sh): with $STORE_AUDIT_LOG set and this folder on
PYTHONPATH, every process (the tests and the services they start) wraps each function of `ilcrc.service.*` whose
first parameter is `session` as its module is imported, and appends "module.function<TAB>dialect" to the log the
first time the function runs on a database. A measuring tool: nothing in the suite imports it."""

from __future__ import annotations

import functools
import importlib
import importlib.abc
import importlib.machinery
import inspect
import os
import sys
import types
from collections.abc import Callable, Sequence
from typing import Any

LOG = os.environ.get("STORE_AUDIT_LOG")
_seen: set[tuple[str, str]] = set()


def _record(name: str, session: Any) -> None:
    try:
        dialect = session.get_bind().dialect.name
    except AttributeError:  # a viewer's session, not the database's
        return
    if (name, dialect) not in _seen and LOG:
        _seen.add((name, dialect))
        with open(LOG, "a") as log:
            log.write(f"{name}\t{dialect}\n")


def _audited(fn: Callable[..., Any]) -> Callable[..., Any]:
    name = f"{fn.__module__}.{fn.__name__}"

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        _record(name, args[0] if args else kwargs.get("session"))
        return fn(*args, **kwargs)

    return call


def store_functions(module: types.ModuleType) -> dict[str, types.FunctionType]:
    """The functions `module` defines whose first parameter is `session`, by name."""
    return {
        name: fn
        for name, fn in vars(module).items()
        if isinstance(fn, types.FunctionType)
        and fn.__module__ == module.__name__
        and next(iter(inspect.signature(fn).parameters), None) == "session"
    }


def _wrap(module: types.ModuleType) -> None:
    for name, fn in store_functions(module).items():
        setattr(module, name, _audited(fn))


def report(log: str) -> int:
    """Print the store functions that never ran on PostgreSQL according to `log`; how many there are. Route
    handlers are left out: they are registered before they could be wrapped, and the queries they call count."""
    import pkgutil

    import ilcrc.service

    with open(log) as lines:
        ran = {line.split("\t")[0] for line in lines if line.rstrip().endswith("\tpostgresql")}
    store = {
        f"{info.name}.{name}"
        for info in pkgutil.walk_packages(ilcrc.service.__path__, "ilcrc.service.")
        if not info.name.startswith("ilcrc.service.routes")
        for name in store_functions(importlib.import_module(info.name))
    }
    missing = sorted(store - ran)
    print(f"{len(store) - len(missing)} of {len(store)} store functions ran on PostgreSQL")
    for name in missing:
        print(f"  never on PostgreSQL: {name}")
    return len(missing)


class _Loader(importlib.abc.Loader):
    def __init__(self, inner: importlib.abc.Loader) -> None:
        self.inner = inner

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType | None:
        return self.inner.create_module(spec)

    def exec_module(self, module: types.ModuleType) -> None:
        self.inner.exec_module(module)
        _wrap(module)


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: types.ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if not fullname.startswith("ilcrc.service"):
            return None
        for finder in sys.meta_path:
            spec = None if finder is self else finder.find_spec(fullname, path, target)  # type: ignore[attr-defined]
            if spec is not None and spec.loader is not None:
                spec.loader = _Loader(spec.loader)
                return spec
        return None


if LOG:
    sys.meta_path.insert(0, _Finder())
