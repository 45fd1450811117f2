"""The package's base error, importable by every layer without the mission loader.

Every error that a user can cause (a bad mission file, a bad option, a bad
argument to a public entry point) is a :class:`RovsimError`: the command line
prints its message without a traceback and exits with status 2.
"""

from __future__ import annotations

__all__ = ["RovsimError"]


class RovsimError(Exception):
    """Base class for errors that the CLI reports without a traceback."""
