"""Markers that follow from where a test lives: every test under tests/browser/ drives Chromium (`browser`, which
`scripts/test.sh --quick` leaves out), whether or not its module says so; and the one Chromium of a worker."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser

from tests.viewer.browser import chromium

BROWSER_TESTS = Path(__file__).parent / "browser"


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.is_relative_to(BROWSER_TESTS):
            item.add_marker(pytest.mark.browser)


@pytest.fixture(scope="session")
def browser() -> Iterator[Browser]:
    """Debian's Chromium, one per worker, for every module that drives it (tests/browser, the proxy test in
    tests/deploy): Playwright's sync API runs one instance per thread, so a second one in the worker fails."""
    with chromium() as launched:
        yield launched
