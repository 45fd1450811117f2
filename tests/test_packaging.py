"""The wheel ships what a non-editable install needs: every mission file and the explorer's assets.

Truth: the files of the source tree (missions/*.toml, rovsim/report/explorer_assets/*),
compared with the members of a wheel built from it.
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    (whl,) = out.glob("rovsim-*.whl")
    with zipfile.ZipFile(whl) as z:
        return set(z.namelist())


def test_wheel_ships_every_mission(wheel):
    missions = sorted(p.name for p in (ROOT / "missions").glob("*.toml"))
    assert missions, "no mission files in missions/"
    assert {f"rovsim/_missions/{m}" for m in missions} <= wheel


def test_wheel_ships_the_explorer_assets(wheel):
    assets = sorted(p.name for p in (ROOT / "rovsim" / "report" / "explorer_assets").iterdir())
    assert {f"rovsim/report/explorer_assets/{a}" for a in assets} <= wheel


def test_wheel_ships_every_subpackage(wheel):
    packages = sorted(p.parent.relative_to(ROOT).as_posix() for p in (ROOT / "rovsim").rglob("__init__.py"))
    assert {f"{p}/__init__.py" for p in packages} <= wheel
