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

With ``grid`` (a :class:`~hasctl.studies.grid.RoadGrid`) steps 2 and 3 judge a candidate on every road
of the grid instead of the one class C road: the linear pre-filter keeps the candidates whose linear
travel and tyre load are within ``1 + relax`` of the limits (on smooth roads the hydraulics are nearly
linear, so a candidate far outside there breaks the limits on class A), the winner has the lowest grid
comfort (mean body-acceleration ratio over the ISO cells) with travel and tyre load within ``margin``
x the limits in **every** cell (the margin keeps a choice made on the selection's seeds within the
limits on other seeds), and the bump cell's peak body acceleration within ``peak_limit`` when given.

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

__all__ = ["nonlinear_ratios", "select", "select_on_grid", "LIMITS"]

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
            "spool_saturation_fraction": ev.metrics["spool_saturation_fraction"],
            "pump_power_mean": ev.metrics["pump_power_mean"]}


def _violation(r: dict, peak_limit: float | None = None, margin: float = 1.0, power_limit: float | None = None) -> float:
    """How far ``r`` is beyond the limits (``margin`` x them; 1 more for a travel stop), 0 within."""
    v = [r["susp_travel"] / (margin * LIMITS["susp_travel"]), r["tyre_force_dyn"] / (margin * LIMITS["tyre_force_dyn"]),
         2.0 if r.get("travel_stop") else 1.0]
    if peak_limit is not None:
        v.append(r["body_acc_peak"] / peak_limit)
    if power_limit is not None:
        v.append(r["pump_power_mean"] / power_limit)
    return max(v) - 1.0


def _check_power_limit(power_limit) -> None:
    if power_limit is not None and not (isinstance(power_limit, (int, float)) and 0 < power_limit < float("inf")):
        raise ValueError(f"power_limit {power_limit!r} W must be a positive number (the mean pump shaft power)")


def select(candidates: list[dict], build: Callable, plant, passive, *, screen: int = 40, speed: float = 60 / 3.6,
           duration: float = 20.0, seed: int = 1, peak_road=None, peak_limit: float | None = None,
           margin: float = 1.0, power_limit: float | None = None) -> dict:
    """Run the ``screen`` best linear candidates on the nonlinear plant; return the winner (with ratios).

    ``build(candidate)`` returns the candidate's controller (or Design) for ``plant``; ``passive`` is the
    passive plant of the same car.  ``margin``: the winner's travel and tyre load within that fraction
    of the limits (below 1, so that a choice made on this road's seed holds on another's).
    ``power_limit`` [W]: the winner's mean pump shaft power on the road at most that (power as a design
    objective: :mod:`hasctl.model.power`).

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
    if not (0 < margin <= 1):
        raise ValueError(f"select: margin {margin!r} must be in (0, 1]")
    _check_power_limit(power_limit)
    over = lambda c: _violation(c["nonlinear"], peak_limit, margin, power_limit)  # noqa: E731
    feasible = [c for c in tried if over(c) <= 0.0]
    if feasible:
        best = min(feasible, key=lambda c: c["nonlinear"]["body_acc"])
    else:
        best = min(tried, key=lambda c: (over(c), c["nonlinear"]["body_acc"]))
    return dict(best, feasible=bool(feasible), screened=len(tried))


def _grid_ratios(g) -> dict:
    """A candidate's grid verdict in the form :func:`select` records: the comfort and the worst cells."""
    (worst_t, t), (worst_f, f) = g.worst("susp_travel_rms"), g.worst("tyre_load_rms_rel")
    out = {"body_acc": g.comfort, "body_acc_wk": g.comfort_wk,
           "susp_travel": t, "susp_travel_cell": worst_t, "tyre_force_dyn": f, "tyre_force_dyn_cell": worst_f,
           "travel_stop": any("travel stop" in f for f in g.failures),
           "cells": {r["cell"]: {k: r[k] for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")}
                     for r in g.table()}}
    if "bump" in g.cells:
        out["body_acc_peak"] = g.ratio("bump", "body_acc_peak")
    out["pump_power_mean"] = g.pump_power
    return out


def select_on_grid(candidates: list[dict], build: Callable, plant, *, grid, screen: int = 40, relax: float = 0.05,
                   margin: float = 0.98, peak_limit: float | None = None, power_limit: float | None = None) -> dict:
    """Run the ``screen`` best linear candidates on every road of ``grid`` (module docstring); return the
    winner, with ``nonlinear`` holding its grid comfort and worst cells, ``feasible``, ``screened``;
    ``power_limit`` [W] bounds its mean pump shaft power over the ISO cells."""
    from .grid import evaluate_grid

    if not (0 < margin <= 1):
        raise ValueError(f"select_on_grid: margin {margin!r} must be in (0, 1]")
    lim_t, lim_f = LIMITS["susp_travel"] * (1 + relax), LIMITS["tyre_force_dyn"] * (1 + relax)
    near = [c for c in candidates if c["ratios"]["susp_travel"] <= lim_t and c["ratios"]["tyre_force_dyn"] <= lim_f]
    near.sort(key=lambda c: c["ratios"]["body_acc"])
    tried = []
    for c in near[:screen]:
        g = evaluate_grid(_design(build(c), plant), grid)
        tried.append(dict(c, nonlinear=_grid_ratios(g)))
    if not tried:
        raise ValueError("no candidate design within the relaxed linear limits")

    _check_power_limit(power_limit)
    over = lambda c: _violation(c["nonlinear"], peak_limit, margin, power_limit)  # noqa: E731
    feasible = [c for c in tried if over(c) <= 0.0]
    if feasible:
        best = min(feasible, key=lambda c: c["nonlinear"]["body_acc"])
    else:
        best = min(tried, key=lambda c: (over(c), c["nonlinear"]["body_acc"]))
    return dict(best, feasible=bool(feasible), screened=len(tried), selection="grid", margin=margin,
                grid={"classes": list(grid.classes), "speeds_kmh": list(grid.speeds_kmh), "duration": grid.duration,
                      "seed": grid.seed, "bump": grid.bump})
