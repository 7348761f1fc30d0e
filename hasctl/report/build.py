"""``hasctl report``: an HTML page per design and an index comparing them, all self-contained.

Each page: the parameter table (from the Parameters metadata), the plant's operating point and modes,
Bode plots of the road responses (design against passive, the invariant point marked), time
responses on Alleyne's bump and an ISO 8608 road against passive, the metrics with their ratios to
passive and the ISO 2631 comfort class, the hydraulic power, warnings, and the design's own figure
(the LQR's Pareto sweep).  Figures are inline SVG; templates are jinja2; there are no external URLs.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
from jinja2 import Environment, FileSystemLoader, select_autoescape

from .. import registry
from ..closedloop import simulate
from ..controllers import LinearController
from ..evaluation import SCENARIOS, robustness, scenario_road
from ..frequency import frequency_responses, invariant_point
from ..metrics import METRIC_UNITS
from ..modes import modal_analysis
from ..parameters import Parameters, changed_fields, derived, field_info
from ..synthesis import closed_loop
from . import plots

__all__ = ["build_report", "DEFAULT_DESIGNS"]

DEFAULT_DESIGNS = ("passive", "valve-closed", "skyhook", "lqr", "lqg", "hinf-ls", "mpc", "mpc-preview", "nmpc",
                   "ideal-lqr")
_ENV = Environment(loader=FileSystemLoader(Path(__file__).with_name("templates")),
                   autoescape=select_autoescape(["html", "j2"]))
_SCEN = ("iso-c-60", "bump5", "step5")
_OMEGA = 2 * np.pi * np.logspace(-1, 2, 400)


def _param_rows(params: Parameters):
    changed = changed_fields(params)
    rows = []
    for f in dataclasses.fields(params):
        if f.name == "name":
            continue
        info = field_info(f.name)
        rows.append({"name": f.name, "value": f"{getattr(params, f.name):.6g}", "unit": info["unit"],
                     "source": info["source"], "note": info["note"], "changed": f.name in changed})
    return rows


def _linear(plant, ctrl):
    if ctrl is None:
        return plant.linearize()
    if isinstance(ctrl, LinearController):
        return closed_loop(plant, ctrl)
    if hasattr(ctrl, "linear_equivalent"):         # MPC: the unconstrained law
        return closed_loop(plant, ctrl.linear_equivalent())
    return closed_loop(plant, ctrl.as_linear())


def _write(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".html")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


@functools.lru_cache(maxsize=2)
def _passive_reference(params: Parameters):
    """The scenario roads, the passive car's runs on them and its frequency responses: once per
    process and parameter set, shared by every page that process builds."""
    roads = {sc: scenario_road(sc) for sc in _SCEN}
    passive_plant, _ = registry.build("passive", params)
    runs = {sc: simulate(passive_plant, None, r, name="passive") for sc, r in roads.items()}
    return roads, runs, frequency_responses(passive_plant.linearize(), omega=_OMEGA)


def _design_page(name: str, params: Parameters, out: Path, designs, has_faults: bool) -> tuple[dict, str]:
    """One design's page (run in a worker process); returns its index row and path."""
    roads, passive_runs, fr_passive = _passive_reference(params)
    plant, ctrl = registry.build(name, params)
    noise = dict(getattr(ctrl, "info", {}).get("sensor_noise", {})) if ctrl is not None else {}
    runs = {sc: simulate(plant, ctrl, r, noise=noise, name=name) for sc, r in roads.items()}
    G = _linear(plant, ctrl)
    fr = frequency_responses(G, omega=_OMEGA)
    body_mass = plant.params.body_mass if plant.name == "hydraulic" else plant.params.sprung_mass
    inv = invariant_point(tyre_stiffness=params.tyre_stiffness, unsprung_mass=params.unsprung_mass,
                          body_mass=body_mass)
    metrics = []
    for key in runs["iso-c-60"].metrics:
        if key == "comfort":
            continue
        cells = []
        for sc in _SCEN:
            v, p0 = runs[sc].metrics[key], passive_runs[sc].metrics[key]
            ratio = v / p0 if isinstance(v, float) and isinstance(p0, float) and p0 and np.isfinite(p0) else None
            cells.append({"value": v, "ratio": ratio})
        metrics.append({"name": key, "unit": METRIC_UNITS.get(key, ""), "cells": cells})
    iso = runs["iso-c-60"].metrics
    piso = passive_runs["iso-c-60"].metrics
    row = {"name": name, "summary": registry.get(name).summary, "acc": iso["body_acc_rms"] / piso["body_acc_rms"],
           "travel": iso["susp_travel_rms"] / piso["susp_travel_rms"],
           "tyre": iso["tyre_load_rms_rel"] / piso["tyre_load_rms_rel"],
           "bump": runs["bump5"].metrics["body_acc_peak"] / passive_runs["bump5"].metrics["body_acc_peak"],
           "comfort": iso["comfort"], "power": iso["hydraulic_power_mean"], "warnings": sum(
               len(r.warnings) for r in runs.values())}
    figures = [
        ("Road responses, linear closed loop against passive",
         plots.bode_road({name: fr, "passive": fr_passive}, invariant=inv)),
        ("Alleyne's 5 cm bump, nonlinear plant",
         plots.time_compare({name: runs["bump5"], "passive": passive_runs["bump5"]},
                            [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3),
                             ("tyre_force_dyn", "dyn. tyre load [kN]", 1e-3)], title=SCENARIOS["bump5"][0],
                            t_max=1.5)),
        ("The seed's scenario, a 5 cm road step, nonlinear plant",
         plots.time_compare({name: runs["step5"], "passive": passive_runs["step5"]},
                            [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3)],
                            title=SCENARIOS["step5"][0], t_max=2.0)),
        ("ISO 8608 class C road, first 5 s, nonlinear plant",
         plots.time_compare({name: runs["iso-c-60"], "passive": passive_runs["iso-c-60"]},
                            [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3)],
                            title=SCENARIOS["iso-c-60"][0], t_max=5.0)),
    ]
    if plant.name == "hydraulic":
        figures.append(("Hydraulics on the ISO road: supply and chamber pressures, spool (first 5 s)",
                        plots.time_compare({name: runs["iso-c-60"]},
                                           [("p_supply", "supply [MPa]", 1e-6), ("p_a", "p_a [MPa]", 1e-6),
                                            ("p_b", "p_b [MPa]", 1e-6), ("spool_pos", "spool [-]", 1.0)],
                                           title="valve saturation and supply droop show here", t_max=5.0)))
    if name.startswith("mpc"):
        road8 = scenario_road("bump8-30")
        r8 = simulate(plant, ctrl, road8, name=name)
        lq_plant, lq = registry.build("lqr", params)
        r8l = simulate(lq_plant, lq, road8, name="lqr")
        budget = ctrl.settings.travel_budget
        figures.append((f"Constraint use on {SCENARIOS['bump8-30'][0]}: travel budget ±{budget * 1e3:.0f} mm "
                        f"(peak {r8.metrics['susp_travel_peak'] * 1e3:.1f} mm; LQR "
                        f"{r8l.metrics['susp_travel_peak'] * 1e3:.1f} mm), valve command within ±1; "
                        f"{ctrl.info['fallbacks']} LQR fallbacks in {ctrl.info['solves']} solves",
                        plots.time_compare({name: r8, "lqr": r8l},
                                           [("susp_travel", "travel [mm]", 1e3), ("spool_pos", "spool [-]", 1.0),
                                            ("body_acc", "body acc [m/s²]", 1.0)],
                                           title=f"dashed limits: ±{budget * 1e3:.0f} mm", t_max=2.0,
                                           limits={"susp_travel": budget * 1e3, "spool_pos": 1.0})))
    if name == "hinf-ls":
        i = ctrl.info
        figures.append((f"Loop shapes: G, Gs and the achieved loop; eps = {i['eps']:.3f} (gamma_min "
                        f"{i['gamma_min']:.3f}), controller order {i['order']} (reduced from {i['order_full']})",
                        plots.loop_shapes(i["loop"], eps=i["eps"])))
        rob = robustness(params)
        figures.append(("Robustness on the ISO road (nonlinear plant, controller designed for the nominal car): "
                        + "; ".join(f"{k}: acc x{v['body_acc_rms']:.3f}, dyn. travel x{v['susp_travel_dyn']:.3f}, "
                                    f"tyre x{v['tyre_load_rms_rel']:.3f}" for k, v in rob.items()),
                        plots.robustness(rob)))
    if name == "lqr":
        c = registry.choices()["sets"].get(params.name, registry.choices()["sets"]["thesis"])
        figures.append(("Weight selection: the LQR Pareto sweep",
                        plots.pareto(c["lqr_sweep"], c["lqr"], title="210 Bryson designs, ISO 8608 C, 60 km/h")))
    modes = [m for m in modal_analysis(plant.linearize()) if m.imag >= 0]
    html = _ENV.get_template("design.html.j2").render(
        name=name, row=row, params=params, param_rows=_param_rows(params), figures=figures, metrics=metrics,
        scenarios=[SCENARIOS[s][0] for s in _SCEN], modes=modes, op=plant.reference.as_dict(),
        warnings={SCENARIOS[sc][0]: r.warnings for sc, r in runs.items()},
        info=getattr(ctrl, "info", {}) if ctrl is not None else {}, designs=designs, generated=_stamp(),
        has_faults=any(registry.get(d).plant == "hydraulic" and d != "valve-closed" for d in designs))
    path = out / f"{name}.html"
    _write(path, html)
    return row, str(path)


def build_report(*, designs=DEFAULT_DESIGNS, params: Parameters, out, progress: bool = True,
                 workers: int | None = None) -> list[str]:
    """Write ``index.html``, ``<design>.html`` and (with valve designs) ``faults.html`` under ``out``;
    returns the written paths.  Pages are built in ``workers`` processes (default: the CPU count, at
    most the number of pages); results are the same as in one process."""
    for d in designs:
        registry.get(d)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"report output {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    valve = [d for d in designs if registry.get(d).plant == "hydraulic" and d != "valve-closed"]
    # a page per design, and the fault study split by design (its page is written at the end)
    tasks = [("design", d) for d in designs] + [("faults", d) for d in valve]
    # the slow tasks first, so that the workers finish together
    slow = {"mpc-preview": 0, "nmpc": 1, "mpc": 2}
    order = sorted(range(len(tasks)), key=lambda i: (slow.get(tasks[i][1], 9), tasks[i][0] == "design"))
    workers = min(os.cpu_count() or 1, len(tasks)) if workers is None else max(1, int(workers))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), desc="report", unit="task", file=sys.stderr, leave=False)
    results = {}
    if workers == 1:
        for i in order:
            results[i] = _task(tasks[i], params, str(out), tuple(designs), tuple(valve))
            if bar is not None:
                bar.update(1)
    else:
        import concurrent.futures as cf
        import multiprocessing as mp

        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            futures = {pool.submit(_task, tasks[i], params, str(out), tuple(designs), tuple(valve)): i for i in order}
            for fut in cf.as_completed(futures):
                results[futures[fut]] = fut.result()
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    rows = [results[i][0] for i in range(len(designs))]
    pages = [results[i][1] for i in range(len(designs))]
    if valve:
        pages.append(_faults_page(params, valve, designs, out, [results[i] for i in range(len(designs), len(tasks))]))
    implied = derived(params)
    index = _ENV.get_template("index.html.j2").render(
        rows=rows, params=params, tradeoff=plots.tradeoff([r for r in rows if r["name"] != "passive"]),
        derived=implied, designs=designs, generated=_stamp(), changed=changed_fields(params), has_faults=bool(valve))
    _write(out / "index.html", index)
    return [str(out / "index.html")] + pages


def _task(task, params, out, designs, valve):
    """A worker's task (module level, so that it pickles): a design page ``(row, path)``, or one
    design's part of the fault study (its rows; the time series too for the design the page plots)."""
    import warnings

    warnings.filterwarnings("ignore", category=RuntimeWarning)
    kind, name = task
    if kind == "design":
        return _design_page(name, params, Path(out), designs, bool(valve))
    from ..faults import fault_study

    study = fault_study(params, [name], duration=FAULT_RUN[0], seed=FAULT_RUN[1], tail=FAULT_RUN[2])
    plotted = name == _fault_plotted(valve)
    return {"rows": study["rows"], "runs": study["runs"] if plotted else None,
            "passive": study["passive"] if plotted else None}


#: the fault page's runs: duration [s], road seed, tail [s] (see hasctl.faults.fault_study)
FAULT_RUN = (6.0, 3, 2.0)


def _fault_plotted(valve) -> str:
    return "lqr" if "lqr" in valve else valve[0]


def _faults_page(params, valve, designs, out, parts) -> str:
    """``faults.html`` from the per-design parts of :func:`hasctl.faults.fault_study`, time plots of
    one design."""
    from ..faults import MONITOR_THRESHOLD

    duration, seed, tail = FAULT_RUN
    d0 = _fault_plotted(valve)
    part = next(p for p in parts if p["runs"] is not None)
    runs = {k[1]: r for k, r in part["runs"].items() if k[0] == d0}
    runs["passive"] = part["passive"]
    figures = [(f"{d0}: healthy and with each fault (at 2 s), and the passive car; nonlinear plant",
                plots.time_compare(runs, [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3),
                                          ("p_supply", "supply [MPa]", 1e-6), ("spool_pos", "spool [-]", 1.0)],
                                   title=f"fault at 2 s; ISO 8608 class C, 60 km/h, seed {seed}"))]
    html = _ENV.get_template("faults.html.j2").render(
        rows=[r for p in parts for r in p["rows"]], figures=figures, duration=duration, seed=seed, tail=tail,
        threshold=MONITOR_THRESHOLD, designs=designs, has_faults=True, generated=_stamp(), params=params)
    path = out / "faults.html"
    _write(path, html)
    return str(path)


def _stamp() -> str:
    return datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
