"""``hasctl report``: an HTML page per design and an index comparing them, all self-contained.

A page draws what the design carries, whatever its name: the parameter table (from the Parameters
metadata), the plant's operating point and modes, Bode plots of the road responses of its linear
equivalent closed around the plant (design against passive, the invariant point marked) when it has one,
time responses on Alleyne's bump, the seed's step and an ISO 8608 road against passive, the hydraulics,
the metrics with their ratios to passive and the ISO 2631 comfort class, warnings, and the figures of its
design data (:class:`~hasctl.synthesis.design.ParetoSweep`, :class:`~hasctl.synthesis.design.LoopShapes`,
:class:`~hasctl.synthesis.design.ConstraintUse`, :class:`~hasctl.synthesis.design.RobustnessCheck`).
Every run is an :func:`~hasctl.studies.evaluate.evaluate`.  Figures are inline SVG; templates are
jinja2; there are no external URLs.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from ..linear.frequency import frequency_responses, invariant_point
from ..linear.modes import modal_analysis
from ..model.parameters import Parameters, changed_fields, derived
from ..identification.study import demonstration
from ..registry import WeightsMissing, has_weights, resolve
from ..simulation.metrics import METRIC_UNITS
from ..studies.acceptance import ACCEPTANCE
from ..studies.evaluate import SCENARIOS, evaluate, passive_run, ratios, scenario_road
from ..studies.bound import bound_efficiency, stored_bounds
from ..studies.faults import TARGET_ACC_VS_PASSIVE, fault_study
from ..studies.grid import DEFAULT_GRID, evaluate_grid
from ..studies.robustness import robustness
from ..synthesis import closed_loop
from ..synthesis.designs import passive
from ..synthesis.design import ConstraintUse, Design, LoopShapes, ParetoSweep, RobustnessCheck, picklable
from ..synthesis.scheduled import ScheduledGain
from ..synthesis.supervisor import SUPPLY_THRESHOLD
from . import plots, tables
from ..files import write_atomic
from .identify_page import PAGE as IDENT_PAGE, identification_html
from .pages import ENV, page_file, stamp

__all__ = ["build_report", "report", "DEFAULT_DESIGNS"]

DEFAULT_DESIGNS = ("passive", "valve-closed", "skyhook", "lqr", "lqr-scheduled", "lqg", "hinf-ls", "mpc", "mpc-preview", "nmpc",
                   "nmpc-scheduled", "nmpc-preview", "ideal-lqr")
_SCEN = ("iso-c-60", "bump5", "step5")
#: column headers of the metrics table (the full descriptions are the headers' titles)
_SHORT = {"iso-c-60": "ISO C, 60 km/h", "bump5": "5 cm bump", "step5": "5 cm step"}
_OMEGA = 2 * np.pi * np.logspace(-1, 2, 400)
#: the fault page's runs: duration [s], road seed, tail [s] (see hasctl.studies.faults.fault_study)
FAULT_RUN = (6.0, 3, 2.0)
#: the acceptance grid the report judges every design on: the one ``hasctl grid``, the tests and the
#: generated results use (20 s per cell; on 10 s cells the spread of a cell's ratio is as large as the
#: 2 % margin the weights are chosen with, and the verdicts would differ from theirs)
REPORT_GRID = DEFAULT_GRID


def _param_rows(params: Parameters):
    return tables.param_rows(params)


def _linear(design: Design, plant):
    """The linear closed loop road -> outputs, or None when the design has no linear equivalent."""
    if design.controller is None:
        return plant.linearize()
    if design.linear_equivalent is None:
        return None
    return closed_loop(plant, design.linear_equivalent)


@functools.lru_cache(maxsize=4)
def _passive_reference(params: Parameters):
    """The scenario roads, the passive car's runs on them and its frequency responses: once per process
    and parameter set, shared by every page that process builds."""
    roads = {sc: scenario_road(sc) for sc in _SCEN}
    runs = {sc: passive_run(params, r) for sc, r in roads.items()}
    return roads, runs, frequency_responses(passive(params).build_plant().linearize(), omega=_OMEGA)


def _row(design: Design, evs: dict, grid=None, bound=None) -> dict:
    iso, bump = evs["iso-c-60"], evs["bump5"]
    r = iso.ratios
    row = {"name": design.name, "file": page_file(design.name), "summary": design.summary,
           "params": design.params.name, "acc": r["body_acc_rms"], "travel": r["susp_travel_rms"],
           "tyre": r["tyre_load_rms_rel"], "bump": bump.ratios["body_acc_peak"], "comfort": iso.metrics["comfort"],
           "power": iso.metrics["pump_power_mean"], "valve_loss": iso.metrics.get("valve_loss_mean", 0.0),
           "warnings": sum(len(e.warnings) for e in evs.values()),
           "grid": None, "efficiency": None}
    if grid is not None:
        (ct, t), (cf, f) = grid.worst("susp_travel_rms"), grid.worst("tyre_load_rms_rel")
        table = grid.table()
        ok = sum(x["meets"] for x in table)
        row["grid"] = {"comfort": grid.comfort, "travel": t, "travel_cell": ct, "tyre": f, "tyre_cell": cf,
                       "ok": ok, "cells": len(table), "passed": ok == len(table), "table": table}
    if bound is not None:
        row["efficiency"] = bound
    return row


def _design_page(design: Design, out: Path, nav, has_faults: bool) -> tuple[dict, str]:
    """One design's page (run in a worker process); returns its index row and path."""
    params = design.params
    roads, passive_runs, fr_passive = _passive_reference(params)
    plant = design.build_plant()
    evs = {sc: evaluate(design, roads[sc], passive=passive_runs[sc]) for sc in _SCEN}
    runs = {sc: e.result for sc, e in evs.items()}
    keys = [k for k in runs["iso-c-60"].metrics if k != "comfort" and k not in tables.POWER_METRICS]
    rel = {sc: ratios(e.metrics, e.passive, keys=keys) for sc, e in evs.items()}
    metrics = [{"name": key, "unit": METRIC_UNITS.get(key, ""),
                "cells": [tables.metric_cell(key, runs[sc].metrics[key], rel[sc].get(key)) for sc in _SCEN]}
               for key in keys]
    grid = evaluate_grid(design, REPORT_GRID) if design.controller is not None else None
    row = _row(design, evs, grid, bound_efficiency(design))
    name = design.name
    figures = []
    G = _linear(design, plant)
    if G is not None:
        inv = invariant_point(tyre_stiffness=params.tyre_stiffness, unsprung_mass=params.unsprung_mass,
                              body_mass=plant.body_mass)
        figures.append((_bode_caption(design),
                        plots.bode_road({name: frequency_responses(G, omega=_OMEGA), "passive": fr_passive},
                                        invariant=inv)))
    figures += [
        ("Alleyne's 5 cm bump, nonlinear plant",
         plots.time_compare({name: runs["bump5"], "passive": passive_runs["bump5"]},
                            [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3),
                             ("tyre_force_dyn", "dyn. tyre load [kN]", 1e-3)], title=SCENARIOS["bump5"].description,
                            t_max=1.5)),
        ("The seed's scenario, a 5 cm road step, nonlinear plant",
         plots.time_compare({name: runs["step5"], "passive": passive_runs["step5"]},
                            [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3)],
                            title=SCENARIOS["step5"].description, t_max=2.0)),
        ("ISO 8608 class C road, first 5 s, nonlinear plant",
         plots.time_compare({name: runs["iso-c-60"], "passive": passive_runs["iso-c-60"]},
                            [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3)],
                            title=SCENARIOS["iso-c-60"].description, t_max=5.0)),
    ]
    if plant.has_supply:
        figures.append(("Hydraulics on the ISO road: supply and chamber pressures, spool (first 5 s)",
                        plots.time_compare({name: runs["iso-c-60"]},
                                           [("p_supply", "supply [MPa]", 1e-6), ("p_a", "p_a [MPa]", 1e-6),
                                            ("p_b", "p_b [MPa]", 1e-6), ("spool_pos", "spool [-]", 1.0)],
                                           title="valve saturation and supply droop show here", t_max=5.0)))
    figures += _data_figures(design)
    power = None
    if plant.has_supply:
        m = runs["iso-c-60"].metrics
        power = {"rows": tables.power_rows(m), "bump_rows": tables.power_rows(runs["bump5"].metrics),
                 "acc_in": m["accumulator_energy_in"], "acc_out": m["accumulator_energy_out"],
                 "relief_lpm": m["relief_flow_mean"] * 6e4, "error": m["power_balance_error"],
                 "figure": plots.power_flows(runs["iso-c-60"], title=SCENARIOS["iso-c-60"].description, t_max=5.0)}
    modes = tables.mode_rows(modal_analysis(plant.linearize()))
    why = sorted({(m["name"], c["why"]) for m in metrics for c in m["cells"] if c["why"]})
    html = ENV.get_template("design.html.j2").render(
        name=name, row=row, params=params, param_rows=_param_rows(params), figures=figures, metrics=metrics,
        scenarios=[{"short": _SHORT[s], "full": SCENARIOS[s].description} for s in _SCEN], modes=modes,
        op=plant.reference.as_dict(), op_rows=tables.op_rows(plant), hydraulic=plant.has_supply, round_off=tables.ROUND_OFF,
        warnings={SCENARIOS[sc].description: r.warnings for sc, r in runs.items()}, linear=G is not None,
        data=tables.design_rows(design, plant), why=why, nav=nav, generated=stamp(), has_faults=has_faults,
        power=power, scenario_iso=SCENARIOS["iso-c-60"].description, scenario_bump=SCENARIOS["bump5"].description)
    path = out / page_file(name)
    write_atomic(path, html)
    return row, str(path)


def _bode_caption(design: Design) -> str:
    """What the Bode curves are: the linear law closed around the plant (without a road preview's
    feed-forward, which a road-height -> output response cannot show)."""
    if design.controller is None:
        return "Road responses of the linearised passive car (magnitude and phase)"
    text = "Road responses, linear closed loop against passive (magnitude and phase)"
    if getattr(design.controller, "wants_road", False):
        text += (": the design's linear law without its preview feed-forward (the controller also reads the road "
                 "ahead; that part of its action is not in these curves, only in the time responses below)")
    if isinstance(getattr(design.controller, "inner", design.controller), ScheduledGain):
        text += (": the smooth-road gain of the schedule (on rough roads the gain moves to the class C LQR's "
                 "with the measured RMS travel; the time responses below show the scheduled law)")
    return text


def _loop_caption(ls: LoopShapes) -> str:
    """The loop-shapes caption: margins, orders, and where |Gs Ks| crosses 1 or that it never does."""
    text = (f"Loop shapes: G, Gs and the achieved loop; eps = {ls.eps:.3f} (gamma_min {ls.gamma_min:.3f}), "
            f"controller order {ls.order} (reduced from {ls.order_full}). ")
    fc = plots.crossovers(ls.loop["f"], ls.loop["L"])
    if fc:
        return text + "Crossover (|Gs Ks| = 1) at " + ", ".join(f"{f:.3g} Hz" for f in fc) + "."
    L = np.asarray(ls.loop["L"], float)
    if L.min() > 1.0:
        return text + f"|Gs Ks| stays above 1 (at least {L.min():.2g}) over the plotted band: no crossover in it."
    k = int(np.argmax(L))
    return text + (f"|Gs Ks| never reaches 1 (at most {L[k]:.2g}, at {float(ls.loop['f'][k]):.2g} Hz): the loop has "
                   f"no crossover, so the outer H-infinity loop is a small correction to the inner LQR, which does "
                   f"most of the work. (Around a road-holding inner LQR, a loop with gain above 1 in the body band "
                   f"crosses over next to the plant's zero at the wheel-hop invariant point, where it costs tyre "
                   f"load: docs/designs.md.)")


def _data_figures(design: Design) -> list:
    """The figures of a design's typed data."""
    figs = []
    name = design.name
    cu = design.find(ConstraintUse)
    if cu is not None:
        e8 = evaluate(design, cu.scenario)
        r8, r8l = e8.result, evaluate(cu.reference, cu.scenario, passive=e8.passive_result).result
        budget = cu.travel_budget
        fb = f"; {r8.info['mpc_fallbacks']} fallbacks in {r8.info['mpc_solves']} solves" if "mpc_solves" in r8.info else ""
        figs.append((f"Constraint use on {SCENARIOS[cu.scenario].description}: travel budget ±{budget * 1e3:.0f} mm "
                     f"(peak {r8.metrics['susp_travel_peak'] * 1e3:.1f} mm; {cu.reference.name} "
                     f"{r8l.metrics['susp_travel_peak'] * 1e3:.1f} mm), valve command within ±1{fb}",
                     plots.time_compare({name: r8, cu.reference.name: r8l},
                                        [("susp_travel", "travel [mm]", 1e3), ("spool_pos", "spool [-]", 1.0),
                                         ("body_acc", "body acc [m/s²]", 1.0)],
                                        title=f"dashed limits: ±{budget * 1e3:.0f} mm", t_max=2.0,
                                        limits={"susp_travel": budget * 1e3, "spool_pos": 1.0})))
    ls = design.find(LoopShapes)
    if ls is not None:
        figs.append((_loop_caption(ls), plots.loop_shapes(ls.loop, eps=ls.eps)))
    rc = design.find(RobustnessCheck)
    if rc is not None:
        rob = robustness(design, scenario=rc.scenario)
        figs.append(("Robustness on the ISO road (nonlinear plant, controller designed for the nominal car): "
                     + "; ".join(f"{k}: acc x{v['body_acc_rms']:.3f}, dyn. travel x{v['susp_travel_dyn']:.3f}, "
                                 f"tyre x{v['tyre_load_rms_rel']:.3f}" for k, v in rob.items()),
                     plots.robustness(rob)))
    ps = design.find(ParetoSweep)
    if ps is not None:
        figs.append(("Weight selection: the Pareto sweep", plots.pareto(list(ps.points), ps.chosen, title=ps.title)))
    return figs


def report(designs=DEFAULT_DESIGNS, *, params: Parameters | None = None, out, progress: bool | None = None,
           workers: int | None = None, faults: bool = True, identification: bool = True) -> list[str]:
    """Write the report for ``designs`` (catalogue names built for ``params``, and Design values, mixed)
    under ``out``: ``index.html``, a page per design, (``faults=True``, with valve designs)
    ``faults.html`` and (``identification=True``, for a set with catalogue LQR weights) ``identification.html``,
    the worked identification example (:func:`hasctl.identification.study.demonstration`).  Returns the
    written paths.

    ``progress`` None or True: on a terminal one tqdm bar on stderr, otherwise (a log) one line per
    finished task, ``report: lqr.html (3/12)``; False: nothing.  The simulations inside draw no bars
    of their own.

    A catalogue name with no weights for ``params`` is left out with a note on the index (the catalogue
    never uses another car's weights).  Pages are built in ``workers`` processes (default: the CPU
    count, at most the number of pages); results are the same as in one process.
    """
    skipped, resolved = [], []
    for d in ([designs] if isinstance(designs, (str, Design)) else list(designs)):
        try:
            resolved += resolve([d], params)
        except WeightsMissing as exc:
            skipped.append(str(exc))
    if not resolved:
        raise ValueError("nothing to report: " + ("; ".join(skipped) if skipped else "no designs given"))
    resolve(resolved, None)            # distinct names
    if params is None:
        params = resolved[0].params
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"report output {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    valve = [d for d in resolved if d.commands_valve] if faults else []
    nav = [{"name": d.name, "file": page_file(d.name)} for d in resolved]
    # a page per design, and the fault study split by design (its page is written at the end); the
    # designs that solve an optimisation every move take longest: they go first
    tasks = [("design", d) for d in resolved] + [("faults", d) for d in valve]
    ident = identification and has_weights("lqr", params)
    if ident:
        tasks.append(("identification", params))
    order = sorted(range(len(tasks)), key=lambda i: (_cost_rank(tasks[i][1]), tasks[i][0] == "design"))
    workers = min(os.cpu_count() or 1, len(tasks)) if workers is None else max(1, int(workers))
    ok, why = picklable(resolved)
    if workers > 1 and not ok:
        warnings.warn(f"report: {why}; building the pages in this process (define the controller class at "
                      f"module level of an importable file to use worker processes)", stacklevel=2)
        workers = 1
    prog = Progress(len(tasks), enabled=progress)
    results = {}
    plotted = valve[0].name if valve else None
    args = (str(out), tuple(nav), bool(valve), plotted)
    label = [page_file(d.name) if kind == "design" else (IDENT_PAGE if kind == "identification" else
                                                          f"faults: {d.name}") for kind, d in tasks]
    try:
        if workers == 1:
            for i in order:
                with _no_terminal_bars():
                    results[i] = _task(tasks[i], *args)
                prog.done(label[i])
        else:
            import concurrent.futures as cf
            import multiprocessing as mp

            with cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
                futures = {pool.submit(_task, tasks[i], *args): i for i in order}
                for fut in cf.as_completed(futures):
                    results[futures[fut]] = fut.result()
                    prog.done(label[futures[fut]])
    finally:
        prog.close()
    n = len(resolved)
    rows = [results[i][0] for i in range(n)]
    pages = [results[i][1] for i in range(n)]
    if valve:
        pages.append(_faults_page(params, valve, nav, out, [results[i] for i in range(n, n + len(valve))]))
    if ident:
        pages.append(results[len(tasks) - 1])
    sets = ", ".join(sorted({d.params.name for d in resolved} - {params.name}))
    lim = {lim.metric: lim.bound for a in ("iso-comfort", "bump") for lim in ACCEPTANCE[a].limits}
    iso = {lim.metric: lim.bound for lim in ACCEPTANCE["iso-comfort"].limits}
    box = (iso["susp_travel_rms"], iso["body_acc_rms"])
    study = stored_bounds(params)
    index = ENV.get_template("index.html.j2").render(
        rows=rows, params=params, box=box, grid=REPORT_GRID, bound=study,
        tradeoff=plots.tradeoff([r for r, d in zip(rows, resolved) if d.controller is not None], box=box),
        comfort_power=plots.comfort_power([r for r in rows if r["power"]]) if any(r["power"] for r in rows) else None,
        derived=derived(params), nav=nav, generated=stamp(), changed=changed_fields(params), has_faults=bool(valve),
        lim=lim, skipped=skipped, sets=f"designs also on {sets}" if sets else "",
        identification=IDENT_PAGE if ident else None)
    write_atomic(out / "index.html", index)
    return [str(out / "index.html")] + pages


def build_report(*, designs=DEFAULT_DESIGNS, params: Parameters | None = None, out, progress: bool | None = None,
                 workers: int | None = None, faults: bool = True) -> list[str]:
    """:func:`report` with keyword arguments only."""
    return report(designs, params=params, out=out, progress=progress, workers=workers, faults=faults)


class Progress:
    """The report's progress on ``stream`` (default stderr): a tqdm bar on a terminal, else a line per
    finished task (``report: lqr.html (3/12)``), which reads well in a log; nothing when not ``enabled``."""

    def __init__(self, total: int, *, enabled: bool | None = None, stream=None):
        self.total, self.n = total, 0
        self.stream = sys.stderr if stream is None else stream
        self.on = enabled is None or bool(enabled)
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.bar = None
        if self.on and tty:
            from tqdm import tqdm
            self.bar = tqdm(total=total, desc="report", unit="page", file=self.stream, leave=False)

    def done(self, label: str) -> None:
        self.n += 1
        if self.bar is not None:
            self.bar.set_postfix_str(label, refresh=False)
            self.bar.update(1)
        elif self.on:
            print(f"report: {label} ({self.n}/{self.total})", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class _NotATerminal:
    """stderr as the simulations see it inside the report: writes pass through, ``isatty()`` is False
    (so that their automatic progress bars stay off and the report's bar is the only one)."""

    def __init__(self, stream):
        self._stream = stream

    def isatty(self) -> bool:
        return False

    def __getattr__(self, name):
        return getattr(self._stream, name)


@contextlib.contextmanager
def _no_terminal_bars():
    saved = sys.stderr
    sys.stderr = _NotATerminal(saved)
    try:
        yield
    finally:
        sys.stderr = saved


def _cost_rank(design) -> int:
    """0 for designs that optimise every move (slow pages) and the identification example, 1 for the rest."""
    if not isinstance(design, Design):
        return 0
    c = design.controller
    return 0 if c is not None and (getattr(c, "info", None) or {}).get("solves") is not None else 1


def _task(task, out, nav, has_faults, plotted):
    """A worker's task (module level, so that it pickles): a design page ``(row, path)``, or one design's
    part of the fault study (its rows; the time series too for the design the fault page plots)."""
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    if not isinstance(sys.stderr, _NotATerminal):       # a worker process: its simulations draw no bars
        sys.stderr = _NotATerminal(sys.stderr)
    kind, design = task
    if kind == "design":
        return _design_page(design, Path(out), list(nav), has_faults)
    if kind == "identification":
        ident, check = demonstration(design)
        path = Path(out) / IDENT_PAGE
        write_atomic(path, identification_html(ident, design_check=check, index=True, title=(
            f"Identification: the {design.name} model fitted to a rig whose valve, leakage, bulk modulus and damping "
            f"differ from it")))
        return str(path)
    study = fault_study([design], duration=FAULT_RUN[0], seed=FAULT_RUN[1], tail=FAULT_RUN[2])
    keep = design.name == plotted
    return {"rows": study["rows"], "runs": study["runs"] if keep else None,
            "passive": study["passive"] if keep else None}


def _faults_page(params, valve, nav, out, parts) -> str:
    """``faults.html`` from the per-design parts of the fault study, time plots of the first valve design."""
    duration, seed, tail = FAULT_RUN
    d0 = valve[0].name
    part = next(p for p in parts if p["runs"] is not None)
    runs = {k[1]: r for k, r in part["runs"].items() if k[0] == d0}
    runs["passive"] = part["passive"]
    figures = [(f"{d0}: healthy and with each fault (at 2 s), and the passive car; nonlinear plant",
                plots.time_compare(runs, [("body_acc", "body acc [m/s²]", 1.0), ("susp_travel", "travel [mm]", 1e3),
                                          ("p_supply", "supply [MPa]", 1e-6), ("spool_pos", "spool [-]", 1.0)],
                                   title=f"fault at 2 s; ISO 8608 class C, 60 km/h, seed {seed}"))]
    html = ENV.get_template("faults.html.j2").render(
        rows=[r for p in parts for r in p["rows"]], figures=figures, duration=duration, seed=seed, tail=tail,
        threshold=SUPPLY_THRESHOLD, target=TARGET_ACC_VS_PASSIVE, nav=nav, has_faults=True, generated=stamp(),
        params=params)
    path = out / "faults.html"
    write_atomic(path, html)
    return str(path)
