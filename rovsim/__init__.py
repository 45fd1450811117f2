"""rovsim: design cost-effective teams of planetary rovers and check them by simulation.

The model is that of the thesis *Design Methods for Cost-Effective Teams of
Mobile Robots in Uncertain Terrain* (master's thesis, Department of Mechanical
Engineering, Massachusetts Institute of Technology; supervisor Richard M.
Wiesman, Professor of the Practice of Mechanical Engineering).  The copy the
project works from prints neither the author's name nor the year.  Every
"Eq. (N)", "Table N" and "App. X" in rovsim's docstrings refers to it.

Unit convention: everything inside rovsim is SI (m, kg, N, s, rad, W, Pa).
Imperial values of the thesis are converted once, in :mod:`rovsim.io.units` and
the mission/design loaders.

Layers (docs/architecture.md): io, runtime, model, optimize, planning, sim,
physics, report, study, cli; data flows down them, never back up.

Main entry points: :func:`rovsim.load_mission`, :func:`rovsim.evaluate`,
:class:`rovsim.RobotDesign`, :func:`rovsim.named_design`.
"""

__version__ = "0.1.0"

from rovsim.model.evaluation import Evaluation, evaluate, evaluate_batch  # noqa: E402
from rovsim.io.mission import Mission, MissionError, load_mission  # noqa: E402
from rovsim.errors import RovsimError
from rovsim.model.robot import RobotDesign, named_design  # noqa: E402

__all__ = ["Evaluation", "evaluate", "evaluate_batch", "Mission", "MissionError", "RovsimError", "load_mission", "RobotDesign", "named_design", "__version__"]
