"""Progress bars for long runs: a tqdm bar with count, rate and ETA.

The bar goes to standard error and stays silent when ``quiet=True`` (the
``--quiet`` option) or when that stream is not a terminal (a pipe, a log file,
CI), so logs and machine-read output are never cluttered.  Nothing here runs at
import time; tqdm itself is imported only when a bar is actually shown.
"""

from __future__ import annotations

import io
import os
import sys

__all__ = ["NullProgress", "progress_enabled", "progress_bar"]


class NullProgress:
    """A do-nothing stand-in with the part of tqdm's interface rovsim uses."""

    n = 0

    def __init__(self, total=None, initial=0):
        self.total = total
        self.n = initial

    def update(self, n=1) -> None:
        self.n += n

    def set_postfix_str(self, s="", refresh=True) -> None:
        pass

    def write(self, s, file=None) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress_enabled(quiet: bool = False, file=None) -> bool:
    """True when a bar should be drawn: not quiet and ``file`` (default stderr) is a TTY."""
    if quiet:
        return False
    stream = sys.stderr if file is None else file
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except (ValueError, OSError):  # closed or detached stream
        return False


def progress_bar(total: int, *, desc: str = "", unit: str = "replicate", initial: int = 0, quiet: bool = False, file=None):
    """A progress bar showing done/total, rate and ETA, or a silent stand-in.

    Parameters
    ----------
    total : int
        Number of units in the whole run [-].
    desc : str
        Label printed before the bar.
    unit : str
        Name of one unit, used in the rate ("12.3 replicate/s").
    initial : int
        Units already finished before this run started (a resumed run) [-];
        the rate and ETA count only the new ones.
    quiet : bool
        Never draw a bar.
    file : stream, optional
        Where to draw; default ``sys.stderr``.  A bar is drawn only if it is a TTY.

    Returns
    -------
    tqdm.tqdm or NullProgress
        Use as a context manager; call ``update(k)`` as units finish.
    """
    if not progress_enabled(quiet, file):
        return NullProgress(total, initial)
    from tqdm import tqdm

    stream = sys.stderr if file is None else file
    # A terminal that reports no size (a bare pty, some CI consoles) would get a bar of width 0,
    # i.e. nothing at all: give it 80 columns instead of following the (zero) window size.
    sized = _columns(stream) > 0
    return tqdm(total=total, initial=initial, desc=desc, unit=unit, file=stream, dynamic_ncols=sized,
                ncols=None if sized else 80, smoothing=0.1, mininterval=0.2)


def _columns(stream) -> int:
    """Width of the terminal behind ``stream`` [characters]; 0 when it reports none or is not a real file."""
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, ValueError, OSError, io.UnsupportedOperation):
        return 0
