"""A real Dask cluster on loopback for the executor's tests: a scheduler and two worker processes of one
thread each (dashboard off), shared by the tests of this folder."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from distributed import Client, LocalCluster


@pytest.fixture(scope="module")
def cluster() -> Iterator[LocalCluster]:
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as local:
        yield local


@pytest.fixture(scope="module")
def client(cluster: LocalCluster) -> Iterator[Client]:
    """The tests' own view of the cluster (to find and kill a worker), not the service's client."""
    with Client(cluster, set_as_default=False) as own:
        yield own
