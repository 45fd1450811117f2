"""The tradespace's documented import path; the code lives in :mod:`rovsim.optimize.tradespace`."""

from rovsim.optimize.tradespace import *  # noqa: F401,F403
from rovsim.optimize.tradespace import __all__  # noqa: F401
