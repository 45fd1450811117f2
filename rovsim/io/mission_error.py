"""The error of a mission (or design) file: every problem found, each naming its field.

It lives apart from the loader so that the field specifications, the plan
reader and the override parser can raise it without importing the loader.
"""

from __future__ import annotations

from rovsim.errors import RovsimError

__all__ = ["MissionError"]


class MissionError(RovsimError):
    """One or more problems in a mission (or design) file.

    ``problems`` is a list of ``(field, message)`` pairs; ``str()`` lists all.
    """

    def __init__(self, source: str, problems: list[tuple[str, str]]):
        self.source = source
        self.problems = list(problems)
        lines = [f"{source}: {len(self.problems)} problem(s):"]
        lines += [f"  - {f}: {m}" for f, m in self.problems]
        super().__init__("\n".join(lines))
