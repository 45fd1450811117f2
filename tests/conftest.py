"""Shared fixtures.

``mission`` is the canonical Mars case study, loaded from
``missions/mars_viking1.toml`` (tests never copy its constants), and
``table43`` is the thesis's Table 4.3 design (``named_design("thesis-table-4.3")``).
Both are frozen, so they are shared by the whole session.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

# Property tests draw their examples from a fixed seed under CI (the same examples on every run, so a
# run cannot fail by chance) and have no per-example deadline (CI shares its 2 cores).
settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")

from rovsim.io.mission import MISSIONS_DIR, load_mission
from rovsim.model.robot import named_design

MARS_MISSION_PATH = MISSIONS_DIR / "mars_viking1.toml"


@pytest.fixture(scope="session")
def mission_path():
    """Path of the canonical Mars mission file."""
    return MARS_MISSION_PATH


@pytest.fixture(scope="session")
def mission():
    """The canonical Mars (Viking Lander 1) mission, SI, as loaded from its file."""
    return load_mission(MARS_MISSION_PATH)


@pytest.fixture(scope="session")
def table43():
    """The Table 4.3 design of the thesis (12-robot team), SI."""
    return named_design("thesis-table-4.3")


@pytest.fixture(scope="module")
def browser():
    """A headless chromium for the explorer's page tests (tests/test_explore_browser.py's helpers): skipped without
    chromium or playwright, a failure under CI."""
    from _explore_pages import browser_helpers

    h = browser_helpers()
    h.require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=h.CHROMIUM, headless=True, args=h.CHROMIUM_ARGS)
        yield b
        b.close()
