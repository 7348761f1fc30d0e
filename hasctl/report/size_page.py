"""The sizing run's page (``size.html`` from :func:`hasctl.studies.sizing.size`): the Pareto fronts of
comfort against pump power and against the hardware's size, the smallest candidate that meets the limits,
and every candidate with its re-chosen controller."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt

from ..files import write_atomic
from ..model.parameters import Parameters, upgraded
from ..studies.sizing import HARDWARE, OBJECTIVES, SizeSpec, _meets, _num, _size_column, best, pareto, run_size
from . import plots
from .pages import ENV, stamp

__all__ = ["write_report", "size", "conclude"]

#: how each column is shown: label, scale, unit
_SHOW = {"piston_diameter": ("bore", 1e3, "mm"), "supply_pressure": ("supply", 1e-6, "MPa"),
         "pump_displacement": ("pump displacement", 1e6, "cm³/rad"), "accumulator_volume": ("accumulator", 1e3, "L"),
         "valve_area_gradient": ("valve gradient", 1e3, "mm"), "load_sensing_margin": ("LS margin", 1e-6, "MPa"),
         "piston_area": ("piston area", 1e4, "cm²"), "pump_flow": ("pump flow", 6e4, "L/min"),
         "pump_power_mean": ("pump power", 1e-3, "kW"), "valve_loss_mean": ("valve loss", 1e-3, "kW")}


def _front_figure(rows, front, best, x: str):
    fig, ax = plt.subplots(figsize=(6.2, 4.0))
    label, scale, unit = _SHOW.get(x, (x, 1.0, ""))
    for ok, style in ((True, dict(marker="o", color="#0a7d2c", label="meets the limits")),
                      (False, dict(marker="x", color="#a00", label="misses a limit"))):
        pts = [(_num(r[x]) * scale, _num(r["body_acc_rms"])) for r in rows if _meets(r) == ok and not r.get("error")]
        if pts:
            ax.scatter(*zip(*pts), s=30, zorder=3, **style)
    if front:
        ax.plot([_num(r[x]) * scale for r in front], [_num(r["body_acc_rms"]) for r in front], "k--", lw=0.8,
                label="Pareto front")
    if best is not None:
        ax.plot([_num(best[x]) * scale], [_num(best["body_acc_rms"])], "*", color="gold", mec="k", ms=16, zorder=4,
                label="the chosen candidate")
    ax.set_xlabel(f"{label} [{unit}]")
    ax.set_ylabel("RMS body acceleration / passive [-]")
    ax.legend(fontsize=7, framealpha=0.9)
    fig.tight_layout()
    return plots.svg(fig)


def _cell(key, v) -> str:
    x = _num(v)
    if not math.isfinite(x):
        return "–"
    label, scale, unit = _SHOW.get(key, (key, 1.0, ""))
    return f"{x * scale:.4g}"


def write_report(res: dict, spec: SizeSpec, out) -> str:
    """``out/size.html`` of a :func:`~hasctl.studies.sizing.size` result."""
    rows = res["rows"]
    size_col = _size_column(spec)
    show = [*spec.vary, "pump_power_mean", "valve_loss_mean", "body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel"]
    heads = [(_SHOW.get(k, (k, 1, "-"))[0], _SHOW.get(k, (k, 1, "-"))[2]) for k in show]
    table = [{"case": r["case"], "cells": [_cell(k, r.get(k)) for k in show], "meets": _meets(r),
              "why": r.get("error") or r.get("failures") or "", "chosen": res["best"] is not None
              and r["case"] == res["best"]["case"]} for r in rows]
    html = ENV.get_template("size.html.j2").render(
        spec=spec, n=len(rows), ok=sum(_meets(r) for r in rows), best=res["best"], heads=heads, table=table,
        objective=OBJECTIVES[spec.objective], hardware=HARDWARE, best_cells=None if res["best"] is None else
        {k: _cell(k, res["best"].get(k)) for k in show}, show=show,
        power=_front_figure(rows, res["pareto_power"], res["best"], "pump_power_mean"),
        size=_front_figure(rows, res["pareto_size"], res["best"], size_col), size_label=_SHOW.get(size_col)[0],
        units={k: _SHOW.get(k, (k, 1.0, HARDWARE.get(k, ("",))[0]))[2] for k in show}, generated=stamp())
    path = Path(out) / "size.html"
    write_atomic(path, html)
    return str(path)


def size(design: str = "lqr", *, vary: dict, params: Parameters | None = None, supply: str | None = None,
         limits="iso-comfort", objective: str = "pump-power", screen: int = 8, points: int = 3, margin: float = 0.98,
         power_limit: float | None = None, weights_grid: dict | None = None, out, workers: int | None = None,
         scheduler: str | None = None, resume: bool = False, progress: bool = False, report: bool = True) -> dict:
    """Size the hardware for ``design`` (:mod:`hasctl.studies.sizing`: :class:`~hasctl.studies.sizing.SizeSpec`
    says what each argument means; ``params`` default the ``upgraded`` set); writes ``out/results.csv`` and
    (``report``) ``out/size.html``.  Returns :func:`~hasctl.studies.sizing.run_size`'s dict with ``spec``,
    ``best`` (the smallest candidate by ``objective`` that meets every limit, or None), ``pareto_power`` and
    ``pareto_size`` (and ``report``, the page's path).

    ``hasctl size`` on the command line; ``tools/size_study.py`` runs the study behind the ``low-power`` set.
    """
    spec = SizeSpec(design=design, vary=dict(vary), params=upgraded() if params is None else params, supply=supply,
                    limits=limits, objective=objective, screen=screen, points=points, margin=margin,
                    power_limit=power_limit, weights_grid=weights_grid)
    res = run_size(spec, out=out, workers=workers, scheduler=scheduler, resume=resume, progress=progress)
    return conclude(res, spec, out, report=report)


def conclude(res: dict, spec: SizeSpec, out, *, report: bool = True) -> dict:
    """A finished :func:`~hasctl.studies.sizing.run_size` result with ``spec``, ``best``, the Pareto fronts
    and (``report``) the page written: what :func:`size` and ``hasctl size`` return."""
    res.update(spec=spec, best=best(res["rows"], spec), pareto_power=pareto(res["rows"], "pump_power_mean"),
               pareto_size=pareto(res["rows"], _size_column(spec)))
    if report:
        res["report"] = write_report(res, spec, out)
    return res
