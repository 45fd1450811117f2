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
LAYERS = ["errors", "io", "runtime", "model", "optimize", "planning", "sim", "physics", "analysis", "report", "study", "cli"]
#: Top-level modules: the package itself (version, re-exports), the entry point and documented re-export paths.
TOP = {"errors": "errors", "__init__": "model", "__main__": "cli", "run": "study", "tradespace": "optimize"}
#: Only these may import pymunk.
PYMUNK_OK = ("physics/",)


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


def test_only_physics_imports_pymunk():
    bad = [f"rovsim/{rel}:{line}" for rel, _, path in MODULES if not rel.startswith(PYMUNK_OK)
           for line, mod in _imports(path) if mod.split(".")[0] == "pymunk"]
    assert not bad, f"pymunk imported outside rovsim/physics: {bad}"


def test_rules_catch_a_violation(tmp_path):
    # The checks above must be able to fail: an upward and a pymunk import in a model module are seen.
    src = tmp_path / "bad.py"
    src.write_text("import pymunk\nfrom rovsim.cli._common import dumps\ndef f():\n    from rovsim.study import run\n")
    mods = [m for _, m in _imports(src)]
    assert "pymunk" in mods and "rovsim.cli._common" in mods and "rovsim.study" in mods
    assert LAYERS.index(_target_layer("rovsim.study")) > LAYERS.index("model")


# ----------------------------------------------------------------------------
# No import cycles, inside a layer or across one
# ----------------------------------------------------------------------------
def _module_name(rel: str) -> str:
    parts = rel[:-3].split("/")
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(["rovsim", *parts])


NAMES = {_module_name(rel) for rel, _, _ in MODULES}


def _edges(path: Path, names: set) -> set:
    """The package modules ``path`` imports (lazy imports included): ``from a.b import c`` is an
    edge to the module ``a.b.c`` when that is a module, otherwise to ``a.b``."""
    out = set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                if sub in names:
                    out.add(sub)
                elif node.module in names:
                    out.add(node.module)
    return out


def _cycles(graph: dict) -> list:
    """Strongly connected components with more than one module, or a module importing itself (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    graph = {_module_name(rel): _edges(path, NAMES) for rel, _, path in MODULES}
    cycles = _cycles(graph)
    assert not cycles, f"import cycles inside the package: {cycles}"


def test_cycle_check_catches_a_cycle():
    # Two modules that import each other (one of them lazily) form a cycle; a chain does not.
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    assert _cycles({"a": {"a"}}) == [["a"]]
