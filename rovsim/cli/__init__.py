"""The ``rovsim`` command (also ``python -m rovsim``).

Sub-commands live in this package, one module each, discovered at
run time: a module ``rovsim/cli/<name>.py`` defines ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``.  Errors derived from
:class:`rovsim.errors.RovsimError` (bad mission files, bad options) are
printed without a traceback and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from rovsim import __version__


def _command_modules():
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    return names


def build_parser() -> argparse.ArgumentParser:
    from rovsim.cli._common import plain_help

    parser = argparse.ArgumentParser(prog="rovsim", description="Design teams of planetary rovers (ESLV/CESLV) and simulate their missions.")
    parser.add_argument("--version", action="version", version=f"rovsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _command_modules():
        mod = importlib.import_module(f"rovsim.cli.{name}")
        p = sub.add_parser(name.replace("_", "-"), help=mod.HELP, description=plain_help(getattr(mod, "__doc__", None) or mod.HELP),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv=None) -> int:
    from rovsim.errors import RovsimError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 1
    try:
        return int(args._run(args) or 0)
    except RovsimError as exc:
        print(f"rovsim {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rovsim {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
