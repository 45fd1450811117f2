"""validation/mixed_team_study.py --quick runs end to end (slow: about two minutes of one core)."""

import importlib.util
import math
from pathlib import Path

import pytest


@pytest.mark.slow
def test_mixed_team_study_quick(tmp_path):
    spec = importlib.util.spec_from_file_location("mts", Path(__file__).parents[1] / "validation" / "mixed_team_study.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(["--quick", "--out", str(tmp_path / "s.json")])
    row = out["densities"]["0.25"]
    # a scout never makes its own team slower: the idle-scout team is the same plan with less knowledge
    assert row["mixed_scout_driving"]["mean_s"] <= row["mixed_scout_idle"]["mean_s"] + 1e-6
    assert math.isfinite(row["homogeneous_full"]["mean_s"]) and (tmp_path / "s.json").exists()
