"""Progress bars for long runs: a tqdm bar with count, rate and ETA.

The bar goes to standard error and stays silent when ``quiet=True`` (the
``--quiet`` option) or when that stream is not a terminal (a pipe, a log file,
CI), so logs and machine-read output are never cluttered.  Nothing here runs at
import time; tqdm itself is imported only when a bar is actually shown.
"""

from __future__ import annotations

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

    return tqdm(total=total, initial=initial, desc=desc, unit=unit, file=sys.stderr if file is None else file,
                dynamic_ncols=True, smoothing=0.1, mininterval=0.2)
