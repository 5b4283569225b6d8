"""One BLAS thread while the engine computes, whatever the caller's process did before.

A run's last digits depend on the BLAS thread count (a threaded matrix product sums in another
order). `ilcrc/__init__.py` asks for one thread through the environment, but that only works when
ilcrc is imported before numpy; a user who imports numpy first would get other numbers than the
service's workers. `one_blas_thread` caps the BLAS libraries that are loaded, for the duration of the
call, so that the same spec gives bit-identical results in any process.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

from threadpoolctl import ThreadpoolController

__all__ = ["one_blas_thread"]

_P = ParamSpec("_P")
_T = TypeVar("_T")


@functools.cache
def _controller() -> ThreadpoolController:
    return ThreadpoolController()


def one_blas_thread(func: Callable[_P, _T]) -> Callable[_P, _T]:
    """Decorate an engine entry point so that it runs with one BLAS thread (costs microseconds)."""

    @functools.wraps(func)
    def pinned(*args: _P.args, **kwargs: _P.kwargs) -> _T:
        with _controller().limit(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return pinned
