"""Choosing a design's weights: linear Pareto screening, then the nonlinear plant decides.

1. :func:`hasctl.synthesis.tuning.sweep` evaluates every LQ design of a log grid on the linear closed
   loop (spectral RMS on ISO 8608 class C at 60 km/h; milliseconds each) — the Pareto curve.
2. The ``screen`` designs with the lowest linear body acceleration within relaxed limits are run on
   the full nonlinear plant (20 s of the same road, seed 1).
3. The winner has the lowest nonlinear body-acceleration ratio within the travel and tyre-load limits
   of the ``iso-comfort`` criterion (:data:`hasctl.ACCEPTANCE`: travel <= passive, tyre load <= 1.2 x
   passive) and, given ``peak_road``, a peak body acceleration on that road of at most ``peak_limit`` x
   passive (the ``bump`` criterion's 0.6 on Alleyne's bump); if none qualifies, the one that violates
   the limits least, marked ``feasible: False``.

Every run is an :func:`~hasctl.studies.evaluate.evaluate` of the candidate against the passive car on
the same road (the passive runs are made once).

Step 2 exists because the linear model is only right for small strokes: the hydraulics' nonlinear
gap grows with amplitude (``tools/lqr_pareto.py`` prints it), so a choice on the linear model
alone is not the best on the car.
"""

from __future__ import annotations

from collections.abc import Callable

from ..model.roads import iso8608
from ..synthesis.design import Design
from .acceptance import ACCEPTANCE
from .evaluate import evaluate, passive_run

__all__ = ["nonlinear_ratios", "select", "LIMITS"]

_BOUND = {lim.metric: lim.bound for lim in ACCEPTANCE["iso-comfort"].limits}
#: the limits a candidate must meet (ratios to passive), from the ``iso-comfort`` criterion
LIMITS = {"susp_travel": _BOUND["susp_travel_rms"], "tyre_force_dyn": _BOUND["tyre_load_rms_rel"]}


def _design(candidate, plant) -> Design:
    if isinstance(candidate, Design):
        return candidate
    return Design.custom(getattr(candidate, "name", "candidate"), candidate, params=plant.params, plant=plant.name)


def nonlinear_ratios(plant, controller, passive, road) -> dict:
    """Nonlinear RMS ratios to the passive car on ``road`` (``passive``: its SimulationResult there)."""
    ev = evaluate(_design(controller, plant), road, passive=passive)
    r = ev.ratios
    return {"body_acc": r["body_acc_rms"], "susp_travel": r["susp_travel_rms"],
            "tyre_force_dyn": r["tyre_load_rms_rel"],
            "spool_saturation_fraction": ev.metrics["spool_saturation_fraction"]}


def _violation(r: dict, peak_limit: float | None = None) -> float:
    v = [r["susp_travel"] / LIMITS["susp_travel"], r["tyre_force_dyn"] / LIMITS["tyre_force_dyn"], 1.0]
    if peak_limit is not None:
        v.append(r["body_acc_peak"] / peak_limit)
    return max(v) - 1.0


def select(candidates: list[dict], build: Callable, plant, passive, *, screen: int = 40, speed: float = 60 / 3.6,
           duration: float = 20.0, seed: int = 1, peak_road=None, peak_limit: float | None = None) -> dict:
    """Run the ``screen`` best linear candidates on the nonlinear plant; return the winner (with ratios).

    ``build(candidate)`` returns the candidate's controller (or Design) for ``plant``; ``passive`` is the
    passive plant of the same car.

    With ``peak_road`` (a :class:`hasctl.roads.Road`) each candidate's peak body acceleration on it is
    also measured (``nonlinear["body_acc_peak"]``, ratio to passive), and ``peak_limit`` bounds it.
    """
    if (peak_road is None) != (peak_limit is None):
        raise ValueError("select: give peak_road and peak_limit together")
    road = iso8608("C", speed=speed, duration=duration, seed=seed)
    pm = passive_run(passive.params, road)
    pk = passive_run(passive.params, peak_road) if peak_road is not None else None
    relaxed = [c for c in candidates if c["ratios"]["susp_travel"] <= 1.3 and c["ratios"]["tyre_force_dyn"] <= 1.5]
    relaxed.sort(key=lambda c: c["ratios"]["body_acc"])
    tried = []
    for c in relaxed[:screen]:
        ctrl = build(c)
        c = dict(c, nonlinear=nonlinear_ratios(plant, ctrl, pm, road))
        if peak_road is not None:
            c["nonlinear"]["body_acc_peak"] = evaluate(_design(ctrl, plant), peak_road, passive=pk).ratios["body_acc_peak"]
        tried.append(c)
    if not tried:
        raise ValueError("no candidate design within the relaxed limits")
    feasible = [c for c in tried if _violation(c["nonlinear"], peak_limit) == 0.0]
    if feasible:
        best = min(feasible, key=lambda c: c["nonlinear"]["body_acc"])
    else:
        best = min(tried, key=lambda c: (_violation(c["nonlinear"], peak_limit), c["nonlinear"]["body_acc"]))
    return dict(best, feasible=bool(feasible), screened=len(tried))
