"""The predictions (a) and (b) against the simulation (c).

(a) is the thesis's CESLV estimate (with the sum of the path lengths, the
headline, and with the plan's own distance), (b) the plan-aware estimate
max_i(D_i / ESLV + S_i) (:mod:`rovsim.planning.predict`), and (c) the mean of
the finished replicates (:class:`rovsim.analysis.completion.CompletionStats`).

Units: times [s].
"""

from __future__ import annotations

import math

__all__ = ["PREDICTIONS", "prediction_error", "prediction_errors"]

#: The predictions compared, by key: (a) paths, (a) plan distance, (b).
PREDICTIONS = ("ceslv", "ceslv_plan_distance", "plan")


def prediction_error(prediction: float, stats) -> dict:
    """``prediction`` [s] against the simulated mean of ``stats``.

    Returns ``{"error_s": prediction - mean [s], "relative": (prediction - mean) / mean,
    "z": (prediction - mean) / se}``; NaN where the mean or its standard error
    is undefined (no finished replicate, fewer than two, or se = 0).
    """
    m, se = stats.mean, stats.se
    if not math.isfinite(m):
        nan = math.nan
        return {"error_s": nan, "relative": nan, "z": nan}
    d = prediction - m
    return {"error_s": d, "relative": d / m if m else math.nan,
            "z": d / se if se and math.isfinite(se) and se > 0 else math.nan}


def prediction_errors(predictions, stats) -> dict:
    """The errors of (a) paths, (a) plan distance and (b) (:class:`rovsim.planning.predict.Predictions`)
    against ``stats``: key of :data:`PREDICTIONS` -> :func:`prediction_error`."""
    times = {"ceslv": predictions.ceslv_paths.time, "ceslv_plan_distance": predictions.ceslv_plan.time,
             "plan": predictions.plan.time}
    return {k: prediction_error(times[k], stats) for k in PREDICTIONS}
