"""Largest crossable bump, rock and ditch of a design, by bisection on the pymunk model.

:func:`crossing_limit` finds the smallest size the rover fails on and bisects
between it and the largest size below it that the rover crosses
(:func:`rovsim.physics.physics.simulate_crossing`), to a tolerance ``tol``.  At
speed the outcome need not be monotone in the size: the Table 4.3 design at
its nominal 1.435 m/s crosses every rock up to 0.575 m *except* those of
0.366-0.378 m (it lands on its body).  So by default the search first walks
upwards from ``lo`` in steps of ``scan_step`` (d_w/40) until the first
failure, then bisects that last step; a failure window narrower than the step
can still be missed (docs/physics.md).  ``scan_step=None`` restores the plain
bracket growth (x1.5), which assumes a single switch and is right at creep
speed.  The result keeps every size tried and its outcome, so a reader can
check that the final bracket [lo, hi] contains the switch.

Results are cached per (rover model, shape, settings, tolerance): in memory
(an LRU of :data:`LRU_SIZE` entries) and, with ``cache_dir``, on disk as one
small JSON file per key (written atomically), so repeated Monte Carlo use of
the same design costs nothing.  The key is a SHA-256 of everything the result
depends on, including :data:`MODEL_VERSION` and the pymunk version.

:func:`physics_traversability` packs the bump, ditch and rock limits into the
:class:`rovsim.sim.traversability.Traversability` the traversal engine uses
(``--traversability physics``).  Units: SI.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from collections import OrderedDict
from dataclasses import asdict, dataclass
from pathlib import Path

from rovsim.io.mission import MissionError
from rovsim.physics.physics import PYMUNK_VERSION, Obstacle, PhysicsSettings, rover_model, simulate_crossing
from rovsim.sim.traversability import Traversability

__all__ = ["MODEL_VERSION", "LRU_SIZE", "LimitResult", "crossing_limit", "physics_traversability", "clear_cache"]

#: Bump this when the physics model or the search changes, to invalidate on-disk caches.
MODEL_VERSION = 2
#: Number of limits kept in memory.
LRU_SIZE = 512
#: Default bisection tolerance [m].
DEFAULT_TOL = 1e-3
#: Default upward scan step, as a fraction of the wheel diameter [-].
SCAN_FRACTION = 1.0 / 40.0

_LRU: OrderedDict = OrderedDict()
# physics_traversability results by (design, mission, settings, tol, cache_dir): a second call
# skips even the rover model's evaluation (the limits themselves are in _LRU).
_TRAV: OrderedDict = OrderedDict()
_LIMIT_SHAPES = ("bump", "rock", "ditch")


@dataclass(frozen=True)
class LimitResult:
    """The largest crossable size of one obstacle shape, SI.

    Attributes
    ----------
    shape : str
        ``"bump"`` (height), ``"rock"`` (diameter) or ``"ditch"`` (length).
    limit : float
        Largest size known to be crossed (= ``lo``) [m].
    lo, hi : float
        Final bracket: ``lo`` crossed, ``hi`` not (unless ``bounded`` is
        False) [m]; hi - lo <= tol.
    lo_outcome, hi_outcome : str
        Outcomes at lo and hi (hi's is the failure mode just above the limit).
    tol : float
        Bisection tolerance [m].
    bounded : bool
        False if no failure was found up to the largest size searched (then
        ``limit`` = ``hi`` is a lower bound).
    evaluations : tuple
        Every (size [m], outcome) simulated, in order.
    speed : float
        Approach speed [m/s].
    key : str
        Cache key.
    scan_step : float or None
        Step of the upward scan that located the first failure [m]; None if
        the bracket was grown geometrically instead.
    """

    shape: str
    limit: float
    lo: float
    hi: float
    lo_outcome: str
    hi_outcome: str
    tol: float
    bounded: bool
    evaluations: tuple
    speed: float
    key: str
    scan_step: float | None = None

    def to_dict(self) -> dict:
        d = asdict(self)
        d["evaluations"] = [list(e) for e in self.evaluations]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "LimitResult":
        d = dict(d)
        d["evaluations"] = tuple((float(s), str(o)) for s, o in d["evaluations"])
        return cls(**d)


def clear_cache() -> None:
    """Empty the in-memory caches (the on-disk cache is left alone)."""
    _LRU.clear()
    _TRAV.clear()


def _key(model, shape, settings, tol, lo, hi, hi_max, scan_step) -> str:
    payload = {
        "version": MODEL_VERSION, "pymunk": PYMUNK_VERSION, "model": model.to_dict(), "shape": shape,
        "settings": settings.to_dict(), "tol": tol, "lo": lo, "hi": hi, "hi_max": hi_max, "scan_step": scan_step,
    }
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _disk_path(cache_dir, key) -> Path:
    return Path(cache_dir) / f"physics-limit-{key[:40]}.json"


def _disk_load(cache_dir, key):
    p = _disk_path(cache_dir, key)
    try:
        with open(p, encoding="utf-8") as fh:
            d = json.load(fh)
        res = LimitResult.from_dict(d)
    except (OSError, ValueError, TypeError, KeyError):
        return None
    return res if res.key == key else None


def _disk_store(cache_dir, res: LimitResult) -> None:
    d = Path(cache_dir)
    d.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-physics-", suffix=".json")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(res.to_dict(), fh, indent=1)
    os.replace(tmp, _disk_path(cache_dir, res.key))


def _remember(res: LimitResult) -> None:
    _LRU[res.key] = res
    _LRU.move_to_end(res.key)
    while len(_LRU) > LRU_SIZE:
        _LRU.popitem(last=False)


def crossing_limit(design, mission, shape: str, *, tol: float = DEFAULT_TOL, settings: PhysicsSettings | None = None,
                   cache_dir=None, lo: float | None = None, hi: float | None = None, model=None, scan_step="auto",
                   **kw) -> LimitResult:
    """Largest ``shape`` the design crosses in the pymunk side-view model, by bisection.

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
    shape : {"bump", "rock", "ditch"}
        Bump height, rock diameter or ditch length is bisected.
    tol : float
        Bisection tolerance on the size [m].
    settings : PhysicsSettings, optional
        Simulation settings (``**kw`` overrides fields).
    cache_dir : str or Path, optional
        Directory of the on-disk JSON cache.
    lo, hi : float, optional
        Initial bracket [m]; default 0.5 % and 120 % of the wheel diameter.
        Without a scan, ``hi`` grows (x1.5, up to 4 wheel diameters) while
        the rover still crosses it; with a scan, ``hi`` is not used.
    model : RoverModel, optional
        A prebuilt model of ``design`` (saves one evaluation).
    scan_step : float, "auto" or None
        Step of the upward scan from ``lo`` to the first failure [m] (up to
        4 wheel diameters); ``"auto"`` is d_w/40; None grows the bracket
        geometrically instead (fewer crossings, assumes a single switch).

    Returns
    -------
    LimitResult
    """
    if shape not in _LIMIT_SHAPES:
        raise MissionError("physics limits", [("shape", f"{shape!r} is not allowed; expected one of {', '.join(_LIMIT_SHAPES)}")])
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and 0 < tol < 1):
        raise MissionError("physics limits", [("tol", f"{tol!r} is not allowed; expected a tolerance in (0, 1) m")])
    s = PhysicsSettings.from_kwargs(settings, **kw)
    mdl = model if model is not None else rover_model(design, mission, s)
    d = mdl.d_w
    lo0 = float(lo) if lo is not None else 0.005 * d
    hi0 = float(hi) if hi is not None else 1.2 * d
    hi_max = max(4.0 * d, hi0)
    if not (0 < lo0 < hi0):
        raise MissionError("physics limits", [("lo/hi", f"bracket ({lo0!r}, {hi0!r}) m must satisfy 0 < lo < hi")])
    if isinstance(scan_step, str) and scan_step == "auto":
        step = SCAN_FRACTION * d
    elif scan_step is None:
        step = None
    elif isinstance(scan_step, (int, float)) and not isinstance(scan_step, bool) and math.isfinite(scan_step) and scan_step > 0:
        step = float(scan_step)
    else:
        raise MissionError("physics limits", [("scan_step", f"{scan_step!r} is not allowed; expected a step > 0 [m], 'auto' or None")])
    if step is not None:
        hi0 = lo0  # not used by the scan; a fixed value keeps the key independent of it
    key = _key(mdl, shape, s, tol, lo0, hi0, hi_max, step)
    if key in _LRU:
        _LRU.move_to_end(key)
        return _LRU[key]
    if cache_dir is not None:
        res = _disk_load(cache_dir, key)
        if res is not None:
            _remember(res)
            return res

    evals = []
    speed = None

    def run(size):
        nonlocal speed
        r = simulate_crossing(mdl, Obstacle(shape, size), s)
        speed = r.speed
        evals.append((float(size), r.outcome))
        return r.outcome

    a, b = lo0, hi0
    oa = run(a)
    if oa != "success":
        res = LimitResult(shape, 0.0, 0.0, a, "not_run", oa, tol, True, tuple(evals), speed, key, step)
    else:
        if step is None:  # geometric growth of the bracket
            ob = run(b)
            while ob == "success" and b < hi_max:
                a, oa = b, ob
                b = min(1.5 * b, hi_max)
                ob = run(b)
        else:  # upward scan to the first failure
            ob = oa
            while ob == "success" and b < hi_max:
                a, oa = b, ob
                b = min(a + step, hi_max)
                ob = run(b)
        if ob == "success":
            res = LimitResult(shape, b, b, b, ob, ob, tol, False, tuple(evals), speed, key, step)
        else:
            while b - a > tol:
                m = 0.5 * (a + b)
                om = run(m)
                if om == "success":
                    a, oa = m, om
                else:
                    b, ob = m, om
            res = LimitResult(shape, a, a, b, oa, ob, tol, True, tuple(evals), speed, key, step)
    _remember(res)
    if cache_dir is not None:
        _disk_store(cache_dir, res)
    return res


def physics_traversability(design, mission, tol: float = DEFAULT_TOL, cache_dir=None, settings: PhysicsSettings | None = None, **kw) -> Traversability:
    """Physics-based limits of a design, for the traversal engine (``--traversability physics``).

    Bump, rock and ditch limits come from :func:`crossing_limit` (cached) at
    the settings given (default: the design's nominal speed, an infinitely
    deep ditch, a square bump).  Cost: about 1 s on the first call for a
    design (three bisections to 1 mm, ~36 crossings); a repeated call with
    equal arguments returns the memoised result (microseconds), and with
    ``cache_dir`` a new process reads the three limits from disk.  The slope limits are the design's own
    θ_up and θ_dn (the side-view model does not test slopes).

    Parameters
    ----------
    design : rovsim.RobotDesign
    mission : rovsim.Mission
    tol : float
        Bisection tolerance [m].
    cache_dir : str or Path, optional
        On-disk cache directory.
    settings : PhysicsSettings, optional
    **kw
        :class:`rovsim.physics.physics.PhysicsSettings` fields.

    Returns
    -------
    Traversability
        ``source="physics"``, ``rock_limit`` set.
    """
    s = PhysicsSettings.from_kwargs(settings, **kw)
    try:
        memo = (design, mission, s, float(tol), None if cache_dir is None else str(cache_dir))
        hash(memo)
    except TypeError:  # an unhashable design or mission: no shortcut, the limits are still cached
        memo = None
    if memo is not None and memo in _TRAV:
        _TRAV.move_to_end(memo)
        return _TRAV[memo]
    mdl = rover_model(design, mission, s)
    lim = {sh: crossing_limit(design, mission, sh, tol=tol, settings=s, cache_dir=cache_dir, model=mdl).limit for sh in _LIMIT_SHAPES}
    trav = Traversability(float(design.theta_up), float(design.theta_dn), lim["bump"], lim["ditch"], lim["rock"], "physics")
    if memo is not None:
        _TRAV[memo] = trav
        while len(_TRAV) > LRU_SIZE:
            _TRAV.popitem(last=False)
    return trav
