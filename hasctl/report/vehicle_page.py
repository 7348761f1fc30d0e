"""The full vehicle's report page (``vehicle.html``): every full-vehicle design against the passive full vehicle.

On the two-track ISO 8608 class C road at 60 km/h (the ``iso-c-60`` scenario under both tracks) and on
Alleyne's bump under the left wheels only (which rolls the car), each design is an
:func:`~hasctl.studies.evaluate.evaluate` against the passive full vehicle.  The page shows the ratios
(seat, heave, pitch, roll, the worst corner's travel and tyre load), each corner's travel and tyre load, the
PSDs of the heave, pitch and roll accelerations against passive (Welch, :func:`scipy.signal.welch`), the
bump's time responses, and the supply: its pressure and the valves' flow demand against the pump's full flow
(how often the four corners ask more than the pump delivers).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import scipy.signal

from ..files import write_atomic
from ..model.parameters import CORNERS, VehicleParameters
from ..model.roads import parse_vehicle_road
from ..registry import VEHICLE_CATALOGUE, vehicle_design
from ..studies.evaluate import evaluate, passive_run, scenario_road
from ..synthesis.design import Design
from . import plots
from .pages import ENV, stamp

__all__ = ["vehicle_report", "VEHICLE_DESIGNS", "demand"]

#: the designs of ``hasctl report --vehicle full`` by default
VEHICLE_DESIGNS = ("lqr-decentralised", "lqr-vehicle", "hinf-ls-modal", "lqr-wheelbase-preview", "mpc-wheelbase-preview",
                   "mpc-lookahead", "valve-closed")
_RATIOS = (("seat_acc_rms", "seat acc"), ("seat_acc_wk_rms", "seat Wk"), ("heave_acc_rms", "heave"),
           ("pitch_acc_rms", "pitch"), ("roll_acc_rms", "roll"), ("susp_travel_rms", "travel (worst corner)"),
           ("tyre_load_rms_rel", "tyre load (worst corner)"))
_BODY = (("heave_acc", "heave acc [m/s²]"), ("pitch_acc", "pitch acc [rad/s²]"), ("roll_acc", "roll acc [rad/s²]"))


def demand(result, params: VehicleParameters) -> dict:
    """The valves' flow demand on a run: the flow all four valves draw (the metering edges P->A and P->B)
    against the pump's full flow; ``over`` the fraction of the time they draw more than it delivers at full
    stroke, ``peak`` the largest draw over the full flow."""
    s = result.signals
    draw = sum(s[f"q_pa_{c}"] + s[f"q_pb_{c}"] for c in CORNERS)
    full = params.corner.pump_flow * (params.supply_flow_factor if params.supply_layout == "shared" else 4.0)
    return {"draw": draw, "full": full, "over": float(np.mean(draw > full)), "peak": float(np.max(draw) / full)}


def _psd_figure(runs: dict, dt: float):
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.0))
    for ax, (name, label) in zip(axes, _BODY):
        for run_label, res in runs.items():
            f, p = scipy.signal.welch(res.output(name), fs=1.0 / dt, nperseg=4096)
            keep = (f > 0.2) & (f < 30)
            ax.loglog(f[keep], p[keep], lw=1, label=run_label)
        ax.set_xlabel("frequency [Hz]")
        ax.set_title(label.split(" [")[0] + " PSD", fontsize=8)
        ax.set_ylabel(f"PSD [({label.split('[')[1].rstrip(']')})²/Hz]", fontsize=8)
    fig.tight_layout()
    plots._legend_right(axes[-1], *axes[0].get_legend_handles_labels())
    return plots.svg(fig)


def _corner_figure(evs: dict):
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.0))
    x = np.arange(len(CORNERS))
    w = 0.8 / max(len(evs), 1)
    for i, (name, ev) in enumerate(evs.items()):
        for ax, key in zip(axes, ("susp_travel_rms", "tyre_load_rms_rel")):
            ax.bar(x + (i - (len(evs) - 1) / 2) * w, [ev.ratios[f"{key}_{c}"] for c in CORNERS], w, label=name)
    for ax, title, lim in zip(axes, ("RMS travel / passive", "RMS tyre load / passive"), (1.0, 1.2)):
        ax.axhline(lim, color="k", ls="--", lw=0.8)
        ax.set_xticks(x, CORNERS)
        ax.set_title(title + f" (dashed: the ISO comfort limit {lim:g})", fontsize=8)
        ax.set_ylabel("ratio [-]")
    fig.tight_layout()
    plots._legend_right(axes[-1], *axes[0].get_legend_handles_labels())
    return plots.svg(fig)


def _supply_figure(runs: dict, params: VehicleParameters, t_max: float = 10.0):
    fig, axes = plt.subplots(2, 1, figsize=(8.5, 4.2), sharex=True)
    full = None
    for label, res in runs.items():
        sel = res.t <= t_max
        ps = res.signals["p_supply"] if "p_supply" in res.signals else np.min(
            np.column_stack([res.signals[f"p_supply_{c}"] for c in CORNERS]), axis=1)
        axes[0].plot(res.t[sel], ps[sel] / 1e6, lw=1, label=label)
        d = demand(res, params)
        full = d["full"]
        axes[1].plot(res.t[sel], d["draw"][sel] * 6e4, lw=1, label=label)
    axes[1].axhline(full * 6e4, color="k", ls="--", lw=0.8, label="pump's full flow")
    axes[0].set_ylabel("supply [MPa]")
    axes[1].set_ylabel("valves' draw [L/min]")
    axes[1].set_xlabel("time [s]")
    axes[0].set_title(f"the supply over the first {t_max:g} s of the ISO road (the lowest valve feed with a supply "
                      "per corner)", fontsize=8)
    fig.tight_layout()
    plots._legend_right(axes[0], *axes[1].get_legend_handles_labels())
    return plots.svg(fig)


def vehicle_report(designs=VEHICLE_DESIGNS, *, params: VehicleParameters, out) -> str:
    """Write ``out/vehicle.html`` for ``designs`` (full-vehicle catalogue names built for ``params`` and
    full-vehicle Design values, mixed); returns its path."""
    if not isinstance(params, VehicleParameters):
        raise ValueError(f"params must be hasctl.parameters.VehicleParameters, not {type(params).__name__}")
    resolved = []
    for d in ([designs] if isinstance(designs, (str, Design)) else list(designs)):
        if isinstance(d, Design):
            if not d.vehicle:
                raise ValueError(f"design {d.name!r} runs on the {d.plant} plant, not the full vehicle")
            resolved.append(d)
        elif isinstance(d, str):
            if d not in VEHICLE_CATALOGUE:
                raise ValueError(f"unknown full-vehicle design {d!r}; designs: {', '.join(VEHICLE_CATALOGUE)}")
            resolved.append(vehicle_design(d, params))
        else:
            raise ValueError(f"a design is a full-vehicle catalogue name or a hasctl.Design, not {type(d).__name__}")
    if not resolved:
        raise ValueError("nothing to report: no full-vehicle designs given")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"report output {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    iso = scenario_road("iso-c-60", vehicle=params)
    bump = parse_vehicle_road("bump-left:0.05", speed=60 / 3.6, duration=2.0, track=params.track_front,
                              wheelbase=params.wheelbase)
    pas_iso, pas_bump = passive_run(params, iso), passive_run(params, bump)
    evs = {d.name: evaluate(d, iso, params=params, passive=pas_iso) for d in resolved}
    bumps = {d.name: evaluate(d, bump, params=params, passive=pas_bump) for d in resolved}
    rows = [{"name": n, "summary": ev.design.summary, "cells": [f"{ev.ratios[k]:.3f}" for k, _ in _RATIOS],
             "pump": f"{ev.metrics['pump_power_mean'] / 1e3:.1f}", "over": f"{100 * demand(ev.result, params)['over']:.2f}",
             "peak": f"{demand(ev.result, params)['peak']:.2f}",
             "rt": f"{ev.result.info['realtime_factor']:.0f}", "warnings": "; ".join(ev.warnings) or "none"}
            for n, ev in evs.items()]
    corners = [{"name": n, "travel": [f"{ev.ratios[f'susp_travel_rms_{c}']:.3f}" for c in CORNERS],
                "tyre": [f"{ev.ratios[f'tyre_load_rms_rel_{c}']:.3f}" for c in CORNERS]} for n, ev in evs.items()]
    runs = {"passive": pas_iso, **{n: ev.result for n, ev in evs.items()}}
    bump_runs = {"passive": pas_bump, **{n: ev.result for n, ev in bumps.items()}}
    hydraulic = {n: ev.result for n, ev in evs.items() if ev.design.plant == "full-vehicle"}
    html = ENV.get_template("vehicle.html.j2").render(
        params=params, rows=rows, heads=[h for _, h in _RATIOS], corners=corners, corner_names=CORNERS,
        iso=iso.name, psd=_psd_figure(runs, iso.dt), corner_fig=_corner_figure(evs),
        bump=plots.time_compare(bump_runs, [("heave_acc", "heave acc [m/s²]", 1.0), ("roll_acc", "roll acc [rad/s²]", 1.0),
                                            ("susp_travel_fl", "travel fl [mm]", 1e3), ("susp_travel_fr", "travel fr [mm]", 1e3)],
                                title="Alleyne's 5 cm bump under the left wheels at 60 km/h"),
        supply=_supply_figure(hydraulic, params) if hydraulic else None, generated=stamp(),
        full_flow=f"{params.corner.pump_flow * params.supply_flow_factor * 6e4:.0f}")
    path = out / "vehicle.html"
    write_atomic(path, html)
    return str(path)
