"""Argument helpers shared by the sub-commands."""

from __future__ import annotations

import json
import math
import sys

import numpy as np


def int_at_least(lo: int):
    """An argparse ``type`` accepting an integer >= ``lo``; the error names the value and the bound."""

    def parse(text: str) -> int:
        import argparse

        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"{v} is not allowed: it must be >= {lo}")
        return v

    parse.__name__ = f"integer >= {lo}"
    return parse


def add_mission_arguments(parser) -> None:
    """MISSION positional argument and repeatable ``--set KEY=VALUE``."""
    parser.add_argument("mission", metavar="MISSION", help="mission TOML file (or a name in missions/, e.g. mars_viking1)")
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
        help='override a mission value, e.g. --set terrain.slope_sigma="20 deg" (repeatable)',
    )


def load_mission_from_args(args):
    from rovsim.io.mission import load_mission

    return load_mission(args.mission, overrides=args.overrides)


def json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, tuple):
        return list(obj)
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def _clean(obj):
    """Replace non-finite floats by None so the output is strict JSON."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def dumps(obj, **kw) -> str:
    """Strict JSON (NaN/inf become null)."""
    return json.dumps(_clean(obj), default=json_default, allow_nan=False, **kw)


def print_json(obj) -> None:
    sys.stdout.write(dumps(obj, indent=2) + "\n")
