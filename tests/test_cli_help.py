"""The sub-commands speak alike: the same spelling of shared options, units on every length, plain --help.

Truth: the argparse parser the ``rovsim`` command builds (every sub-command's real options), checked for
invariants that must hold across all of them.
"""

from __future__ import annotations

import argparse

import pytest

from rovsim.cli import build_parser

LENGTH_OPTIONS = {"--distance", "--map-window", "--ditch-depth", "--tol"}


def _subparsers():
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


@pytest.mark.parametrize("name", sorted(_subparsers()))
def test_help_is_plain_text(name):
    text = _subparsers()[name].format_help()
    assert "`" not in text, name  # no reStructuredText markup in what a user reads


def test_shared_options_are_spelled_alike():
    seen = {"--team": set(), "--seed": set(), "--design": set()}
    lengths = {}
    for name, p in _subparsers().items():
        for a in p._actions:
            for opt in a.option_strings:
                if opt in seen:
                    seen[opt].add(a.metavar)
                if opt in LENGTH_OPTIONS:
                    lengths[(name, opt)] = a.type
    assert seen["--team"] == {"N"} and seen["--seed"] == {"SEED"} and seen["--design"] == {"DESIGN"}
    # every length option reads a unit: "2 cm" is 0.02 m, "2" alone is refused
    assert len(lengths) == 4
    for (name, opt), parse in lengths.items():
        assert parse("2 cm") == pytest.approx(0.02, rel=1e-15) and parse("0.5km") == 500.0, (name, opt)
        with pytest.raises(argparse.ArgumentTypeError, match="plain number, not a length"):
            parse("2")


def test_plan_and_run_default_to_the_same_planner():
    sub = _subparsers()
    default = {name: next(a.default for a in sub[name]._actions if "--planner" in a.option_strings) for name in ("plan", "run")}
    assert default["plan"] == default["run"] == "makespan"


def test_run_has_json():
    assert any("--json" in a.option_strings for a in _subparsers()["run"]._actions)
