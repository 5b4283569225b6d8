"""Markers that follow from where a test lives: every test under tests/browser/ drives Chromium (`browser`, which
`scripts/test.sh --quick` leaves out), whether or not its module says so."""

from __future__ import annotations

from pathlib import Path

import pytest

BROWSER_TESTS = Path(__file__).parent / "browser"


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.is_relative_to(BROWSER_TESTS):
            item.add_marker(pytest.mark.browser)
