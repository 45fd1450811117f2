"""Contact-physics benchmark: one pymunk crossing, and one limit bisected to 1 mm.

    python benchmarks/physics.py                 # Table 4.3 design on the Mars mission
    python benchmarks/physics.py --json out.json # also write the numbers as JSON
    python benchmarks/physics.py --quick         # fewer repeats

Targets: one crossing simulation at most 50 ms; one limit bisected
to 1 mm at most 1 s.  Every number is measured in this run, as the best of
``--repeats`` (the least noisy estimate on a shared machine), and is also
given as a ratio against baselines measured in the same run:

* ``bare pymunk``: the same three bodies, joints and motors on flat ground,
  stepped as many times as the crossing took, with no contact laws, no
  callbacks and no outcome tests: the floor set by pymunk itself; the ratio
  is the cost of rovsim's contact laws and bookkeeping;
* ``one crossing``: a limit's cost in crossings (the number of bisection steps
  is log2(bracket / tol) + 2 ~ 11 at 1 mm);
* the same bisection without the upward scan (``scan_step=None``, bracket
  growth x1.5, assumes a single switch): the price of the scan;
* the quasi-static LP limit (rovsim.physics.statics) of the same shape, which
  costs no simulation at all.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time


def _best(fn, repeats):
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bare_pymunk_steps(model, n_steps, dt, speed):
    """Baseline: the rover's bodies, joints and motors on flat ground, stepped with nothing else."""
    import pymunk

    space = pymunk.Space()
    space.gravity = (0.0, -model.gravity)
    space.iterations = 20
    space.collision_slop = 0.002
    r, B = model.r, model.B
    ch = pymunk.Body(model.m_chassis, model.I_chassis)
    ch.position = (model.chassis_x, model.chassis_z)
    box = pymunk.Poly.create_box(ch, (model.body_length, model.body_height))
    box.filter = pymunk.ShapeFilter(group=1)
    space.add(ch, box)
    for x in (0.5 * B, -0.5 * B):
        w = pymunk.Body(model.m_axle, model.I_axle)
        w.position = (x, r)
        w.velocity = (speed, 0.0)
        c = pymunk.Circle(w, r)
        c.filter = pymunk.ShapeFilter(group=1)
        c.friction = 2.0
        space.add(w, c, pymunk.PivotJoint(ch, w, (x, r)), pymunk.SimpleMotor(ch, w, speed / r))
    ground = pymunk.Poly(space.static_body, [(-10, -1), (100, -1), (100, 0), (-10, 0)])
    ground.friction = 2.0
    space.add(ground)
    for _ in range(n_steps):
        space.step(dt)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="pymunk contact-physics benchmark")
    p.add_argument("--json", default=None, help="write the numbers to this JSON file")
    p.add_argument("--repeats", type=int, default=5, help="repeats per measurement (best is kept; default 5)")
    p.add_argument("--quick", action="store_true", help="2 repeats")
    a = p.parse_args(argv)
    repeats = 2 if a.quick else max(1, a.repeats)

    import pymunk

    from rovsim.io.mission import load_mission
    from rovsim.model.robot import named_design
    from rovsim.physics import limits as lm
    from rovsim.physics.physics import Obstacle, PhysicsSettings, rover_model, simulate_crossing
    from rovsim.physics.statics import static_limit

    mission = load_mission("mars_viking1")
    design = named_design("thesis-table-4.3")
    s = PhysicsSettings()
    model = rover_model(design, mission, s)
    out = {"schema": "rovsim.benchmark.physics/1", "python": platform.python_version(), "pymunk": pymunk.version,
           "machine": platform.machine(), "repeats": repeats, "design": "thesis-table-4.3", "settings": s.to_dict(),
           "targets": {"crossing_s": 0.050, "limit_s": 1.0}, "crossings": {}, "limits": {}}
    print(f"pymunk {pymunk.version}, Table 4.3 design, nominal speed {model.nominal_velocity:.3f} m/s, dt = 1/{1 / s.dt:.0f} s, "
          f"best of {repeats}")
    cases = [("flat", 0.0), ("bump", 0.8 * design.h), ("rock", 0.8 * design.h), ("ditch", 0.8 * design.L), ("bump", 1.5 * design.d_w)]
    print(f"{'crossing':24s} {'outcome':12s} {'steps':>6s} {'time':>9s} {'per step':>9s} {'bare pymunk':>12s} {'ratio':>6s}")
    for shape, size in cases:
        t, res = _best(lambda: simulate_crossing(model, Obstacle(shape, size), s), repeats)
        tb, _ = _best(lambda: bare_pymunk_steps(model, res.steps, s.dt, res.speed), repeats)
        key = f"{shape} {size:.3f} m"
        out["crossings"][key] = {"outcome": res.outcome, "steps": res.steps, "time_s": t, "per_step_s": t / res.steps,
                                 "bare_pymunk_s": tb, "ratio_to_bare_pymunk": t / tb, "within_target": t <= 0.050}
        print(f"{key:24s} {res.outcome:12s} {res.steps:6d} {1000 * t:7.1f} ms {1e6 * t / res.steps:6.1f} µs {1000 * tb:9.1f} ms {t / tb:6.2f}")
    t_one = out["crossings"][f"bump {0.8 * design.h:.3f} m"]["time_s"]
    print(f"\n{'limit (tol 1 mm)':24s} {'limit':>8s} {'sims':>5s} {'time':>9s} {'= crossings':>12s} "
          f"{'no scan':>9s} {'sims':>5s} {'time':>9s} {'ratio':>6s} {'static LP':>10s}")
    for shape in ("bump", "rock", "ditch"):
        def bisect(scan="auto"):
            lm.clear_cache()
            return lm.crossing_limit(design, mission, shape, tol=1e-3, settings=s, model=model, scan_step=scan)

        t, res = _best(bisect, repeats)
        t1, r1 = _best(lambda: bisect(None), repeats)
        tl, sl = _best(lambda: static_limit(model, shape, tol=1e-3), max(1, repeats // 2))
        out["limits"][shape] = {"limit_m": res.limit, "simulations": len(res.evaluations), "time_s": t, "in_crossings": t / t_one,
                                "single_switch_limit_m": r1.limit, "single_switch_simulations": len(r1.evaluations),
                                "single_switch_time_s": t1, "ratio_to_single_switch": t / t1,
                                "static_lp_limit_m": sl.limit, "static_lp_time_s": tl, "within_target": t <= 1.0}
        print(f"{shape:24s} {res.limit:8.4f} {len(res.evaluations):5d} {1000 * t:7.1f} ms {t / t_one:12.1f} "
              f"{r1.limit:9.4f} {len(r1.evaluations):5d} {1000 * t1:7.1f} ms {t / t1:6.2f} {1000 * tl:8.1f} ms")
    ok = all(c["within_target"] for c in out["crossings"].values()) and all(c["within_target"] for c in out["limits"].values())
    out["all_within_targets"] = ok
    print(f"\nall within targets (crossing <= 50 ms, limit <= 1 s): {ok}")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
