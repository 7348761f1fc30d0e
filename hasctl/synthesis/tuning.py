"""Weight selection: a Pareto sweep of LQ designs evaluated by spectral RMS on an ISO 8608 road.

Each candidate is a :func:`~hasctl.synthesis.lq.bryson_lqr` design with limits ``body_acc = 1``
(the reference) and ``susp_travel``, ``tyre_force_dyn`` and the command limit from log grids; it is
evaluated on the discrete linear closed loop (:func:`~hasctl.synthesis.analysis.closed_loop`) by
:func:`hasctl.metrics.spectral_rms`, as ratios to the passive car.  :func:`choose` takes the design
with the lowest body acceleration among those within the travel and tyre-load limits and with a
command RMS low enough that the valve rarely saturates.  The sweep is the Pareto curve the report
plots; the choice is stored with the design (``hasctl/data/designs.json``) by
``tools/lqr_pareto.py``.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..linear.spectral import spectral_rms
from ..model.plant import Plant
from .analysis import closed_loop
from .lq import bryson_lqr

__all__ = ["GRID", "SKYHOOK_GRID", "sweep", "skyhook_sweep", "choose", "refine_grid", "RATIO_OUTPUTS"]

RATIO_OUTPUTS = ("body_acc", "susp_travel", "tyre_force_dyn")
#: the default grid: travel limit [m], tyre-load limit [N], command limit [-] (valve) — log spaced
GRID = {"susp_travel": tuple(np.round(np.logspace(-3, -0.5, 6), 6)),
        "tyre_force_dyn": tuple(np.round(np.logspace(1.5, 4.5, 7), 3)),
        "command": tuple(np.round(np.logspace(-1, 1, 5), 4))}


def sweep(plant: Plant, passive: Plant, *, dt: float = 1e-3, road_class: str = "C", speed: float = 60 / 3.6,
          grid: dict | None = None) -> list[dict]:
    """Every design of the grid with its spectral ratios to ``passive`` and its command RMS."""
    grid = GRID if grid is None else grid
    ref = spectral_rms(passive.linearize(), road_class=road_class, speed=speed, outputs=list(RATIO_OUTPUTS))
    command = next(n for n in plant.input_names if n != "road_velocity")
    out = []
    for trav, tyre, ulim in itertools.product(grid["susp_travel"], grid["tyre_force_dyn"], grid["command"]):
        limits = {"body_acc": 1.0, "susp_travel": float(trav), "tyre_force_dyn": float(tyre)}
        K = bryson_lqr(plant, dt=dt, limits=limits, command_limit=float(ulim))
        outs = list(RATIO_OUTPUTS) + ([command] if command not in RATIO_OUTPUTS else [])
        try:
            r = spectral_rms(closed_loop(plant, K), road_class=road_class, speed=speed, outputs=outs)
        except ValueError:        # an unstable closed loop (the design model dropped what matters)
            continue
        out.append({"limits": limits, "command_limit": float(ulim),
                    "ratios": {n: r[n] / ref[n] for n in RATIO_OUTPUTS}, "command_rms": r[command]})
    return out


def refine_grid(choice: dict, *, step: float = 0.25) -> dict:
    """The grid around a choice of :func:`sweep`: its travel and tyre-load limits and ``step`` decades either
    side (:data:`GRID` is half a decade apart: a quarter lands midway), its command limit kept.  The choice is
    the grid's centre, to the digits :data:`GRID` keeps, so the refined sweep holds it.

    >>> g = refine_grid({"limits": {"susp_travel": 0.031623, "tyre_force_dyn": 3162.278}, "command_limit": 1.0})
    >>> g["susp_travel"], g["tyre_force_dyn"], g["command"]
    ((0.017783, 0.031623, 0.056235), (1778.28, 3162.278, 5623.414), (1.0,))
    """
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"refine_grid: step {step!r} must be a positive number of decades")
    lim = choice["limits"]
    around = lambda v, digits: tuple(round(float(v) * 10 ** (k * step), digits) if k else float(v)  # noqa: E731
                                     for k in (-1, 0, 1))
    return {"susp_travel": around(lim["susp_travel"], 6), "tyre_force_dyn": around(lim["tyre_force_dyn"], 3),
            "command": (float(choice["command_limit"]),)}


def choose(designs: list[dict], *, travel_max: float = 1.0, tyre_max: float = 1.2,
           command_rms_max: float = np.inf) -> dict:
    """The design with the lowest body-acceleration ratio within the limits (ratios to passive)."""
    ok = [d for d in designs if d["ratios"]["susp_travel"] <= travel_max and d["ratios"]["tyre_force_dyn"] <= tyre_max
          and d["command_rms"] <= command_rms_max]
    if not ok:
        raise ValueError(f"no design meets travel <= {travel_max}, tyre <= {tyre_max}, command RMS <= {command_rms_max}")
    return min(ok, key=lambda d: d["ratios"]["body_acc"])


#: skyhook grid: sky damping [N s/m] and force-loop gain [1/N]
SKYHOOK_GRID = {"c_sky": tuple(np.round(np.logspace(2.5, 4.5, 9), 1)),
                "force_gain": tuple(float(f"{v:.3g}") for v in np.logspace(-5, -2.5, 6))}


def skyhook_sweep(plant: Plant, passive: Plant, *, dt: float = 1e-3, road_class: str = "C",
                  speed: float = 60 / 3.6, grid: dict | None = None) -> list[dict]:
    """Every stable skyhook of the grid with its spectral ratios to ``passive``."""
    from .sky import skyhook_controller

    grid = SKYHOOK_GRID if grid is None else grid
    ref = spectral_rms(passive.linearize(), road_class=road_class, speed=speed, outputs=list(RATIO_OUTPUTS))
    out = []
    for c, kf in itertools.product(grid["c_sky"], grid["force_gain"]):
        K = skyhook_controller(plant, dt=dt, c_sky=float(c), force_gain=float(kf))
        try:
            r = spectral_rms(closed_loop(plant, K), road_class=road_class, speed=speed,
                             outputs=list(RATIO_OUTPUTS) + ["valve_command"])
        except ValueError:
            continue
        out.append({"c_sky": float(c), "force_gain": float(kf), "ratios": {n: r[n] / ref[n] for n in RATIO_OUTPUTS},
                    "command_rms": r["valve_command"]})
    return out
