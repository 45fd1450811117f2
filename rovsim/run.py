"""The main job's documented import path; the code lives in :mod:`rovsim.study.run`."""

from rovsim.study.run import *  # noqa: F401,F403
from rovsim.study.run import __all__  # noqa: F401
