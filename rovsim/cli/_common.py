"""Argument helpers shared by the sub-commands."""

from __future__ import annotations

import math
import sys

from rovsim.io.jsonout import dumps
from rovsim.runtime.parallel import DASK_INSTALL, EXECUTORS, ExecutorOptions, ParallelError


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


def quantity_type(dim, what: str):
    """An argparse ``type`` reading a positive, finite quantity of dimension ``dim`` with its unit, into SI.

    ``what`` names it in messages (``"a length"``).  A bare number is refused: ``12`` could be metres or
    kilometres, so every length option wants ``12km``, ``500 m``, ``2 cm``, ``0.5 in``, ...
    """

    def parse(text: str) -> float:
        import argparse

        from rovsim.io.units import UnitError, example_unit, to_si

        try:
            v = to_si(text, dim)
        except UnitError as exc:
            raise argparse.ArgumentTypeError(f"{exc}; write {what} with its unit, e.g. 2{example_unit(dim)} "
                                             f"or '2 {example_unit(dim)}'") from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{text!r}: {what} must be finite and > 0")
        return v

    parse.__name__ = what
    return parse


def length_type():
    """:func:`quantity_type` for lengths (m, cm, mm, km, in, ft)."""
    from rovsim.io.units import LENGTH

    return quantity_type(LENGTH, "a length")


#: Help text of every ``--design`` option.
DESIGN_HELP = ("a named design (thesis-table-4.3), a design TOML file, or a result reference RESULTS_DIR:TEAM "
               "(e.g. out/mars:16, team 16's optimal design in out/mars; RESULTS_DIR alone: its best team)")


def add_design_argument(parser, required: bool = True, default=None, extra: str = "") -> None:
    """``--design FILE_OR_NAME_OR_REF`` (:func:`rovsim.report.designs.resolve_design`)."""
    parser.add_argument("--design", required=required, default=default, metavar="DESIGN", help=DESIGN_HELP + extra)


def add_team_argument(parser, help: str, required: bool = False, default=None) -> None:
    """``--team N`` (an integer >= 1), the same spelling in every sub-command."""
    parser.add_argument("--team", type=int_at_least(1), required=required, default=default, metavar="N", help=help)


def add_seed_argument(parser, help: str) -> None:
    """``--seed SEED`` (an integer >= 0, default 0), the same spelling in every sub-command."""
    parser.add_argument("--seed", type=int_at_least(0), default=0, metavar="SEED", help=help)


def plain_help(text: str) -> str:
    """A docstring for ``--help``: reStructuredText markup (````x````, ```x```, ``:func:`x```) as plain text."""
    import re

    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", text)
    text = re.sub(r"``([^`]+)``", r"\1", text)
    return re.sub(r"`([^`]+)`", r"\1", text)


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


def print_json(obj) -> None:
    sys.stdout.write(dumps(obj, indent=2) + "\n")


def _positive_int(text: str) -> int:
    return int_at_least(1)(text)


def add_executor_arguments(parser) -> None:
    """Add ``--executor``, ``--workers``, ``--scheduler``, ``--chunk-size``, ``--resume``, ``--quiet``."""
    g = parser.add_argument_group("execution")
    g.add_argument("--executor", choices=EXECUTORS, default=None,
                   help="where replicates run: serial, process (a local process pool, the default) or dask "
                        f"(a local Dask cluster, or the one at --scheduler; needs {DASK_INSTALL})")
    g.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="worker processes for the process pool or local Dask cluster (default: one per CPU)")
    g.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="address of a running Dask scheduler, e.g. tcp://host:8786 (implies --executor dask)")
    g.add_argument("--chunk-size", type=_positive_int, default=None, metavar="K",
                   help="replicates per task (default: chosen from a timing of the first tasks)")
    g.add_argument("--resume", action="store_true",
                   help="continue the interrupted run in the results directory; finished replicates are not redone")
    g.add_argument("--quiet", action="store_true", help="no progress bar (it is also off when stderr is not a terminal)")


def executor_options_from_args(args) -> ExecutorOptions:
    """Build :class:`ExecutorOptions` from arguments added by :func:`add_executor_arguments`.

    Raises
    ------
    ParallelError
        For contradictory options (``--scheduler`` with ``--executor serial/process``,
        or with ``--workers``).
    """
    executor = getattr(args, "executor", None)
    scheduler = getattr(args, "scheduler", None)
    if scheduler is not None and executor not in (None, "dask"):
        raise ParallelError(f"--scheduler {scheduler} needs --executor dask (got --executor {executor})")
    if scheduler is not None and getattr(args, "workers", None) is not None:
        raise ParallelError("--workers cannot be combined with --scheduler: the cluster decides how many workers it has")
    return ExecutorOptions(
        executor=executor or ("dask" if scheduler else "process"),
        workers=getattr(args, "workers", None),
        scheduler=scheduler,
        chunk_size=getattr(args, "chunk_size", None),
        resume=bool(getattr(args, "resume", False)),
        progress=not getattr(args, "quiet", False),
    )


def team_sizes_type(text: str) -> tuple:
    """argparse type for team sizes such as ``8,11,12,16`` or ``1-20``.

    The same reading and message as :func:`rovsim.optimize.tradespace.parse_teams`
    (the one wrapper of :func:`rovsim.io.fields.parse_team_sizes`), reported by
    argparse as ``argument --teams: ...``.
    """
    import argparse

    from rovsim.io.mission import MissionError
    from rovsim.optimize.tradespace import parse_teams

    try:
        return parse_teams(text)
    except MissionError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: " + "; ".join(m for _, m in exc.problems)) from None


def floats_type(example: str, what: str = "every value"):
    """argparse type for a comma list of finite numbers >= 0; errors show ``example``."""
    import argparse

    def parse(text: str) -> tuple:
        try:
            vals = tuple(float(x) for x in text.split(",") if x.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: write numbers like {example!r}") from None
        if not vals or any(not math.isfinite(v) or v < 0 for v in vals):
            raise argparse.ArgumentTypeError(f"{text!r}: {what} must be finite and >= 0")
        return vals

    return parse
