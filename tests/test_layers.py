"""The package's layers: what may import what (docs/architecture.md).

Read from the source with :mod:`ast` (imports inside functions included), so a
lazy import cannot hide a dependency that a module-level scan would miss.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "rovsim"

#: Layers from the bottom up; a module may import its own layer and the ones below it.
LAYERS = ["io", "runtime", "model", "optimize", "planning", "sim", "physics", "report", "study", "cli"]
#: Top-level modules: the package itself (version, re-exports), the entry point and documented re-export paths.
TOP = {"__init__": "model", "__main__": "cli", "run": "study", "tradespace": "optimize"}
#: Only these may import pymunk.
PYMUNK_OK = ("physics/", "sim/contact.py")


def _modules():
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).as_posix()
        parts = rel[:-3].split("/")
        layer = parts[0] if len(parts) > 1 else TOP.get(parts[0])
        yield rel, layer, path


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: relative import (the package uses absolute imports)"
            mod = node.module or ""
            if mod == "rovsim":  # from rovsim import X: X may be a sub-package
                for a in node.names:
                    yield node.lineno, f"rovsim.{a.name}"
            else:
                yield node.lineno, mod


def _target_layer(mod: str):
    parts = mod.split(".")
    if parts[0] != "rovsim" or len(parts) == 1:
        return None
    name = parts[1]
    if name in LAYERS:
        return name
    if name in TOP or name == "__version__":
        return None if name in ("__init__", "__version__") else TOP[name]
    return None  # names re-exported by the package (rovsim.RovsimError, ...)


MODULES = list(_modules())


def test_every_module_belongs_to_a_layer():
    stray = [rel for rel, layer, _ in MODULES if layer is None]
    assert not stray, f"modules outside the layer folders: {stray}"


@pytest.mark.parametrize("rel,layer,path", MODULES, ids=[m[0] for m in MODULES])
def test_imports_go_down_the_layers(rel, layer, path):
    rank = LAYERS.index(layer)
    bad = []
    for line, mod in _imports(path):
        tgt = _target_layer(mod)
        if tgt is not None and LAYERS.index(tgt) > rank:
            bad.append(f"line {line}: {mod} ({tgt} is above {layer})")
    assert not bad, f"rovsim/{rel} imports upward: {bad}"


def test_library_never_imports_the_cli():
    bad = [f"rovsim/{rel}:{line} imports {mod}" for rel, layer, path in MODULES if layer != "cli"
           for line, mod in _imports(path) if mod == "rovsim.cli" or mod.startswith("rovsim.cli.")]
    assert not bad, bad


def test_only_physics_and_contact_import_pymunk():
    bad = [f"rovsim/{rel}:{line}" for rel, _, path in MODULES if not rel.startswith(PYMUNK_OK)
           for line, mod in _imports(path) if mod.split(".")[0] == "pymunk"]
    assert not bad, f"pymunk imported outside rovsim/physics and rovsim/sim/contact.py: {bad}"


def test_rules_catch_a_violation(tmp_path):
    # The checks above must be able to fail: an upward and a pymunk import in a model module are seen.
    src = tmp_path / "bad.py"
    src.write_text("import pymunk\nfrom rovsim.cli._common import dumps\ndef f():\n    from rovsim.study import run\n")
    mods = [m for _, m in _imports(src)]
    assert "pymunk" in mods and "rovsim.cli._common" in mods and "rovsim.study" in mods
    assert LAYERS.index(_target_layer("rovsim.study")) > LAYERS.index("model")
