"""The window sizes the browser tests open the dashboard at (tests/browser/conftest.py's `page` fixture).

Each behaviour is checked at one size; both sizes only where the layout is what the test checks (the tables
fit, the 3D view's panel clears the gantry):

    @at_both_sizes                   # 1440×900 and 1024×768: a layout check
    def test_the_tables_fit(page): ...

    @at_narrow                       # 1024×768 only: the tighter window, where a behaviour is likelier to break
    def test_search_finds_runs(page): ...

A test with neither gets the fixture's default, 1280×800.
"""

from __future__ import annotations

import pytest
from playwright.sync_api import Page

__all__ = ["NARROW", "SIZES", "SIZE_IDS", "WIDE", "at_both_sizes", "at_narrow", "size_of"]

WIDE = {"width": 1440, "height": 900}
NARROW = {"width": 1024, "height": 768}
SIZES = [WIDE, NARROW]
SIZE_IDS = ["1440x900", "1024x768"]

at_both_sizes = pytest.mark.parametrize("page", SIZES, indirect=True, ids=SIZE_IDS)
at_narrow = pytest.mark.parametrize("page", [NARROW], indirect=True, ids=SIZE_IDS[1:])


def size_of(page: Page) -> str:
    """The page's window size as "WIDTHxHEIGHT" (for screenshot names)."""
    size = page.viewport_size
    assert size is not None
    return f"{size['width']}x{size['height']}"
