"""The main job's documented import path (``from rovsim.run import run_study, RunOptions``);
the code lives in :mod:`rovsim.study` (:mod:`rovsim.study.run` lists where)."""

from rovsim.study.run import *  # noqa: F401,F403
from rovsim.study.run import __all__  # noqa: F401
