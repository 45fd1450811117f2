"""Load a Python file (a validation script, a test module, a data generator) as a module by path.

``tests/``, ``validation/`` and ``tests/data/`` are not packages, so their files
are imported from their paths.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path


def load_module(path, name: str | None = None):
    """Execute the file at ``path`` as a fresh module (named after the file unless ``name``) and return it."""
    path = Path(path)
    spec = importlib.util.spec_from_file_location(name or path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
