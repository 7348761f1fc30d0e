"""Choosing a design's weights: linear Pareto screening, then the nonlinear plant decides.

1. :func:`hasctl.synthesis.tuning.sweep` evaluates every LQ design of a log grid on the linear closed
   loop (spectral RMS on ISO 8608 class C at 60 km/h; milliseconds each) — the Pareto curve.
2. The ``screen`` designs with the lowest linear body acceleration within relaxed limits are run on
   the full nonlinear plant (20 s of the same road, seed 1).
3. The winner has the lowest nonlinear body-acceleration ratio with travel <= passive and tyre load
   <= 1.2 x passive (and, given ``peak_road``, a peak body acceleration on that road of at most
   ``peak_limit`` x passive: issue 5's bump); if none qualifies, the one that violates the limits
   least, marked ``feasible: False``.

Step 2 exists because the linear model is only right for small strokes: the hydraulics' nonlinear
gap grows with amplitude (``designs/lqr_pareto.py`` prints it), so a choice on the linear model
alone is not the best on the car.
"""

from __future__ import annotations

from collections.abc import Callable

from ..closedloop import simulate
from ..roads import iso8608

__all__ = ["nonlinear_ratios", "select"]

LIMITS = {"susp_travel": 1.0, "tyre_force_dyn": 1.2}


def nonlinear_ratios(plant, controller, passive_metrics: dict, road) -> dict:
    """Nonlinear RMS ratios to the passive car on ``road``."""
    m = simulate(plant, controller, road).metrics
    return {"body_acc": m["body_acc_rms"] / passive_metrics["body_acc_rms"],
            "susp_travel": m["susp_travel_rms"] / passive_metrics["susp_travel_rms"],
            "tyre_force_dyn": m["tyre_load_rms_rel"] / passive_metrics["tyre_load_rms_rel"],
            "spool_saturation_fraction": m["spool_saturation_fraction"]}


def _violation(r: dict, peak_limit: float | None = None) -> float:
    v = [r["susp_travel"] / LIMITS["susp_travel"], r["tyre_force_dyn"] / LIMITS["tyre_force_dyn"], 1.0]
    if peak_limit is not None:
        v.append(r["body_acc_peak"] / peak_limit)
    return max(v) - 1.0


def select(candidates: list[dict], build: Callable, plant, passive, *, screen: int = 40, speed: float = 60 / 3.6,
           duration: float = 20.0, seed: int = 1, peak_road=None, peak_limit: float | None = None) -> dict:
    """Run the ``screen`` best linear candidates on the nonlinear plant; return the winner (with ratios).

    With ``peak_road`` (a :class:`hasctl.roads.Road`) each candidate's peak body acceleration on it is
    also measured (``nonlinear["body_acc_peak"]``, ratio to passive), and ``peak_limit`` bounds it.
    """
    if (peak_road is None) != (peak_limit is None):
        raise ValueError("select: give peak_road and peak_limit together")
    road = iso8608("C", speed=speed, duration=duration, seed=seed)
    pm = simulate(passive, None, road).metrics
    pk = simulate(passive, None, peak_road).metrics["body_acc_peak"] if peak_road is not None else None
    relaxed = [c for c in candidates if c["ratios"]["susp_travel"] <= 1.3 and c["ratios"]["tyre_force_dyn"] <= 1.5]
    relaxed.sort(key=lambda c: c["ratios"]["body_acc"])
    tried = []
    for c in relaxed[:screen]:
        ctrl = build(c)
        c = dict(c, nonlinear=nonlinear_ratios(plant, ctrl, pm, road))
        if peak_road is not None:
            c["nonlinear"]["body_acc_peak"] = simulate(plant, ctrl, peak_road).metrics["body_acc_peak"] / pk
        tried.append(c)
    if not tried:
        raise ValueError("no candidate design within the relaxed limits")
    feasible = [c for c in tried if _violation(c["nonlinear"], peak_limit) == 0.0]
    if feasible:
        best = min(feasible, key=lambda c: c["nonlinear"]["body_acc"])
    else:
        best = min(tried, key=lambda c: (_violation(c["nonlinear"], peak_limit), c["nonlinear"]["body_acc"]))
    return dict(best, feasible=bool(feasible), screened=len(tried))
