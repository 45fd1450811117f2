"""Helpers the explorer's page tests share: the browser helpers of ``test_explore_browser.py`` (chromium, the
page wrapper), those of ``test_explore.py``, and a run.json reader."""

from __future__ import annotations

import json
from pathlib import Path

from _script_loader import load_module

_HERE = Path(__file__).parent


def browser_helpers():
    """``tests/test_explore_browser.py`` as a module (``require_browser``, ``CHROMIUM``, ``BrowserPage``, ...)."""
    return load_module(_HERE / "test_explore_browser.py", "_rovsim_explore_browser_helpers")


def explore_helpers():
    """``tests/test_explore.py`` as a module."""
    return load_module(_HERE / "test_explore.py", "_rovsim_explore_test_helpers")


def read_doc(path) -> dict:
    """A run.json (or any JSON file) as Python objects."""
    return json.loads(Path(path).read_text(encoding="utf-8"))
