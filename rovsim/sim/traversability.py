"""What a design can cross: the limits the traversal engine uses to cross or avoid.

The analytic limits are the design's own decision variables (θ_up, θ_dn, h, L:
Table 3.1, enforced by the Table 3.2 constraints).  The pymunk side-view model
(:mod:`rovsim.physics.physics`) can supply physics-based limits instead
(``--traversability physics``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Traversability:
    """Largest traversable obstacles, SI.

    Attributes
    ----------
    theta_up : float
        Steepest uphill slope crossed [rad].
    theta_dn : float
        Steepest downhill slope crossed, magnitude [rad].
    bump_limit : float
        Largest box bump crossed, height [m] (the y* of bumps).
    ditch_limit : float
        Largest (infinitely deep) ditch crossed, length [m] (the y* of ditches).
    rock_limit : float or None
        Largest round rock crossed, diameter [m], when rocks are treated as
        spheres (physics mode); None means rocks are equivalent bumps
        (§2.2.1, Fig. 2.5) and ``bump_limit`` applies.
    source : str
        "analytic" or "physics".
    crossing_failure : tuple of float or None
        (p̄ bump, p̄ ditch): the probability that one crossing immobilises the
        robot, from the pymunk crossing model under the mission's soil and
        friction bounds (``[reliability] immobilisation = "physics"``; made by
        :func:`rovsim.physics.immobilisation.with_crossing_failure`), or None.
    """

    theta_up: float
    theta_dn: float
    bump_limit: float
    ditch_limit: float
    rock_limit: float | None = None
    source: str = "analytic"
    crossing_failure: tuple | None = None

    @property
    def rock_or_bump_limit(self) -> float:
        """Largest rock diameter crossed [m]."""
        return self.bump_limit if self.rock_limit is None else self.rock_limit

    @classmethod
    def analytic(cls, design) -> "Traversability":
        """The design's own allowable obstacles (Table 3.1 decision variables)."""
        return cls(float(design.theta_up), float(design.theta_dn), float(design.h), float(design.L), None, "analytic")

    def to_dict(self) -> dict:
        d = asdict(self)
        if self.crossing_failure is None:  # only with the physics immobilisation
            d.pop("crossing_failure")
        else:
            d["crossing_failure"] = list(self.crossing_failure)
        return d
