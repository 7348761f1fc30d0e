"""Hardware sizing: the smallest hardware, and what it costs in power, that meets the limits (``hasctl size``).

A sizing run crosses ranges of hardware variables (:data:`HARDWARE`: piston bore, supply pressure, pump
displacement, accumulator volume, valve size) around a base parameter set, on the supply asked for
(:mod:`hasctl.model.supply`).  Each candidate is:

1. a consistent car, :func:`resize`: the chambers keep their dead length when the bore changes, the
   relief and the accumulator's gas follow the supply pressure, the relief's override the pump;
2. a controller chosen for *that* car by the registry's procedure for the limits asked
   (:mod:`hasctl.studies.selection` over the linear Pareto sweep of Bryson weights, with the design's own
   closed loop, :func:`hasctl.registry.with_weights`): on the acceptance grid for ``iso-grid`` (as the
   catalogue's weights are chosen), otherwise on class C, with the bump's peak limit when ``bump`` is
   asked (as ``lqr-class-c``); the winner's travel and tyre load within ``margin`` (0.98) of the limits
   on the selection's road, so that they hold on the acceptance's, another seed;
3. judged on the nonlinear plant: every criterion asked (:data:`hasctl.ACCEPTANCE`) and clean runs on the
   ISO road and Alleyne's bump (no cavitation, which the model does not have, and no travel stop:
   :data:`UNPHYSICAL`), and its power on the
   ``iso-comfort`` road (ISO 8608 class C at 60 km/h, 60 s, seed 2): the pump's mean shaft power (what the
   relief dumps included) and the valve's throttling loss (:mod:`hasctl.model.power`).

:func:`hasctl.size` runs it and writes the page (:mod:`hasctl.report.size_page`).  Then the two Pareto fronts (comfort against pump power, comfort against the objective's hardware
size) and the smallest candidate by the ``objective`` among those meeting every limit (:func:`best`).
Candidates run in a local process pool (or on a Dask scheduler); each finished one is appended to
``results.csv`` at once, so an interrupted run resumes where it stopped (``resume=True``, the same spec).

Examples
--------
>>> import hasctl
>>> p = resize(hasctl.parameters.upgraded(), piston_diameter=0.04, supply_pressure=8e6)
>>> round(p.piston_diameter, 3), p.relief_cracking_pressure, round(p.accumulator_bulk_modulus / 8e6, 2)
(0.04, 8000000.0, 1.4)
>>> spec = SizeSpec(vary={"piston_diameter": (0.04, 0.06), "supply_pressure": [8e6, 10e6]})   # a range, a list
>>> len(candidates(spec)), [round(v, 4) for v in spec.vary["piston_diameter"]]
(6, [0.04, 0.049, 0.06])
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..files import write_atomic
from ..model.parameters import (GAS_EXPONENT, HARDWARE, PILOT_FRACTION, RELIEF_OVER_COMPENSATOR, SUPPLIES, Parameters,
                                resize, upgraded)
from .acceptance import ACCEPTANCE

__all__ = ["HARDWARE", "OBJECTIVES", "SizeSpec", "resize", "GAS_EXPONENT", "PILOT_FRACTION", "RELIEF_OVER_COMPENSATOR",
           "candidates", "size_candidate", "run_size", "pareto",
           "best", "parse_ranges"]

def _size(key):
    return lambda row: float(row[key])


#: what a run can minimise: name -> (description, unit, the row's value)
OBJECTIVES = {
    "pump-power": ("mean pump shaft power on the ISO road", "W", _size("pump_power_mean")),
    "valve-loss": ("mean valve throttling loss on the ISO road", "W", _size("valve_loss_mean")),
    "accumulator-volume": ("accumulator gas volume", "m^3", _size("accumulator_volume")),
    "piston-area": ("piston area", "m^2", _size("piston_area")),
    "pump-flow": ("pump flow", "m^3/s", _size("pump_flow")),
    "supply-pressure": ("nominal supply pressure", "Pa", _size("supply_pressure")),
    "comfort": ("body-acceleration ratio on the ISO road", "-", _size("body_acc_rms")),
}
#: the sizes every row reports (the objective's among them)
SIZES = ("piston_area", "pump_flow", "accumulator_volume", "supply_pressure", "valve_full_area")
#: warnings that disqualify a candidate's run: the model holds no cavitation, and a travel stop is a hard hit
UNPHYSICAL = ("cavitation", "travel stop hit")
#: the designs whose weights a sizing run re-chooses (the LQ family: hasctl.registry.with_weights)
DESIGNS = ("lqr", "lqg", "mpc", "mpc-preview", "nmpc")


def parse_ranges(items, points: int = 3) -> dict:
    """``["piston_diameter=0.04:0.06", "supply_pressure=6e6,8e6"]`` -> the values of each variable (lists):
    ``LO:HI`` gives ``points`` geometrically spaced values, ``V1,V2,...`` the list; ValueError naming the item."""
    out = {}
    for item in items or ():
        name, sep, val = str(item).partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"--vary {item!r}: expected VARIABLE=LO:HI or VARIABLE=V1,V2,...")
        if name not in HARDWARE:
            raise ValueError(f"--vary {item!r}: {name!r} is not a hardware variable; variables: {', '.join(HARDWARE)}")
        try:
            if ":" in val:
                lo, hi = (float(x) for x in val.split(":"))
                if not (0 < lo < hi and math.isfinite(hi)):
                    raise ValueError
                vals = [float(v) for v in np.geomspace(lo, hi, points)]
            else:
                vals = [float(x) for x in val.split(",")]
                if not all(math.isfinite(v) and v > 0 for v in vals):
                    raise ValueError
        except ValueError:
            raise ValueError(f"--vary {item!r}: {val!r} is not LO:HI (0 < LO < HI) or a list of positive "
                             f"numbers [{HARDWARE[name][0]}]") from None
        out[name] = vals
    return out


@dataclass(frozen=True)
class SizeSpec:
    """What to size (module docstring).  ``vary`` maps a :data:`HARDWARE` variable to a list of its values
    or a ``(lo, hi)`` tuple (``points`` geometrically spaced values; kept as the list of them); ``limits`` names :data:`hasctl.ACCEPTANCE`
    criteria; ``supply`` sets ``Parameters.supply`` of the base (None: the base's own); ``screen``
    candidates of the weight selection run on the nonlinear plant."""

    design: str = "lqr"
    vary: dict = field(default_factory=dict)
    params: Parameters = field(default_factory=upgraded)
    supply: str | None = None
    limits: tuple = ("iso-comfort",)
    objective: str = "pump-power"
    screen: int = 8
    points: int = 3
    #: the re-chosen weights keep travel and tyre load within this fraction of the limits on the selection's
    #: road (so that they hold on the acceptance's road, another seed)
    margin: float = 0.98
    #: the re-chosen weights' mean pump shaft power on the selection's road(s) at most this [W] (None: free)
    power_limit: float | None = None
    #: the Bryson weights screened (:data:`hasctl.synthesis.tuning.GRID`'s keys; None: that grid, 210 designs)
    weights_grid: dict | None = None

    def __post_init__(self):
        if self.design not in DESIGNS:
            raise ValueError(f"size: design {self.design!r} has no weight selection to re-run; designs: "
                             f"{', '.join(DESIGNS)}")
        if not isinstance(self.params, Parameters):
            raise ValueError(f"size: params must be hasctl.Parameters, not {type(self.params).__name__}")
        if self.supply is not None and self.supply not in SUPPLIES:
            raise ValueError(f"size: supply {self.supply!r} is not one of {', '.join(SUPPLIES)}")
        limits = tuple(self.limits.split(",") if isinstance(self.limits, str) else self.limits)
        limits = tuple(s.strip() for s in limits if s.strip())
        for name in limits:
            if name not in ACCEPTANCE:
                raise ValueError(f"size: unknown acceptance criterion {name!r}; criteria: {', '.join(ACCEPTANCE)}")
        if not limits:
            raise ValueError(f"size: give at least one criterion to meet; criteria: {', '.join(ACCEPTANCE)}")
        object.__setattr__(self, "limits", limits)
        if self.objective not in OBJECTIVES:
            raise ValueError(f"size: objective {self.objective!r} is not one of {', '.join(OBJECTIVES)}")
        if not (isinstance(self.screen, int) and 1 <= self.screen <= 200):
            raise ValueError(f"size: screen {self.screen!r} must be an integer in 1..200")
        if not (isinstance(self.margin, (int, float)) and 0.5 <= self.margin <= 1):
            raise ValueError(f"size: margin {self.margin!r} must be in [0.5, 1]")
        if self.power_limit is not None and not (isinstance(self.power_limit, (int, float))
                                                 and 0 < self.power_limit < math.inf):
            raise ValueError(f"size: power limit {self.power_limit!r} W must be a positive number")
        if not (isinstance(self.points, int) and 2 <= self.points <= 20):
            raise ValueError(f"size: points {self.points!r} must be an integer in 2..20")
        if not self.vary:
            raise ValueError(f"size: vary at least one hardware variable ({', '.join(HARDWARE)})")
        if self.weights_grid is not None and set(self.weights_grid) != {"susp_travel", "tyre_force_dyn", "command"}:
            raise ValueError("size: weights_grid needs the keys susp_travel, tyre_force_dyn, command "
                             "(hasctl.synthesis.tuning.GRID)")
        vary = {}
        for k, v in self.vary.items():
            if k not in HARDWARE:
                raise ValueError(f"size: {k!r} is not a hardware variable; variables: {', '.join(HARDWARE)}")
            vals = [float(x) for x in (np.geomspace(v[0], v[1], self.points)
                                       if isinstance(v, tuple) and len(v) == 2 else v)]
            if not vals or not all(math.isfinite(x) and x > 0 for x in vals):
                raise ValueError(f"size: {k} needs positive values [{HARDWARE[k][0]}], got {v!r}")
            vary[k] = vals
        object.__setattr__(self, "vary", vary)
        n = math.prod(len(v) for v in vary.values())
        if n > 400:
            raise ValueError(f"size: {n} candidates; at most 400 (each re-chooses a controller)")
        base = self.base
        for k, vals in vary.items():            # every end of every range must be a valid car
            for x in (min(vals), max(vals)):
                try:
                    resize(base, **{k: x})
                except ValueError as exc:
                    raise ValueError(f"size: {k}={x:g} is not a valid car: {str(exc).splitlines()[0]}") from None

    @property
    def base(self) -> Parameters:
        """The base car, on the spec's supply."""
        p = self.params
        if self.supply is not None and self.supply != p.supply:
            p = dataclasses.replace(p, supply=self.supply)
            if self.supply == "load-sensing":
                from ..model.supply import nominal_supply_pressure

                p = dataclasses.replace(p, bypass_pilot_pressure=PILOT_FRACTION * nominal_supply_pressure(p))
        return p

    def describe(self) -> dict:
        """The spec as JSON-ready values (the base set by name and its fields)."""
        return {"design": self.design, "vary": {k: list(v) for k, v in self.vary.items()}, "params": self.params.name,
                "params_fields": {f.name: getattr(self.params, f.name) for f in dataclasses.fields(self.params)},
                "supply": self.base.supply, "limits": list(self.limits), "objective": self.objective,
                "screen": self.screen, "margin": self.margin, "power_limit": self.power_limit,
                "weights_grid": None if self.weights_grid is None else {k: list(v) for k, v in self.weights_grid.items()}}

    def fingerprint(self) -> str:
        import hashlib

        return hashlib.sha256(json.dumps(self.describe(), sort_keys=True).encode()).hexdigest()[:16]


def candidates(spec: SizeSpec) -> list[dict]:
    """Every combination of the spec's values, with a stable ``case`` id."""
    keys = list(spec.vary)
    return [dict(zip(keys, combo), case=str(i)) for i, combo in enumerate(itertools.product(*spec.vary.values()))]


def _choose(spec: SizeSpec, params: Parameters) -> tuple[object, dict]:
    """The design re-chosen for ``params`` by the registry's procedure for the spec's limits, and the choice."""
    from ..model.hydraulic import HydraulicSuspension
    from ..model.passive import PassiveSuspension
    from ..registry import with_weights
    from ..synthesis.tuning import sweep
    from .evaluate import scenario_road
    from .grid import SELECTION_GRID
    from .selection import select, select_on_grid

    plant, passive = HydraulicSuspension(params), PassiveSuspension(params)
    linear = sweep(plant, passive, dt=1e-3, grid=spec.weights_grid)
    build = lambda c: with_weights(spec.design, params, limits=c["limits"],  # noqa: E731
                                   command_limit=c["command_limit"], dt=1e-3)
    peak = {}
    if "bump" in spec.limits:
        (lim,) = ACCEPTANCE["bump"].limits
        peak = {"peak_limit": lim.bound}
    if "iso-grid" in spec.limits:
        c = select_on_grid(linear, build, plant, grid=SELECTION_GRID, screen=spec.screen, margin=spec.margin,
                           power_limit=spec.power_limit, **peak)
    else:
        if peak:
            peak["peak_road"] = scenario_road(ACCEPTANCE["bump"].limits[0].scenario)
        c = select(linear, build, plant, passive, screen=spec.screen, margin=spec.margin, power_limit=spec.power_limit,
                   **peak)
    return build(c), {"limits": c["limits"], "command_limit": c["command_limit"], "feasible": bool(c["feasible"])}


def size_candidate(case: dict, spec: SizeSpec) -> dict:
    """One candidate (module docstring); never raises: a failure is returned in ``error``."""
    from ..model.supply import nominal_supply_pressure
    from .evaluate import evaluate

    row = dict(case)
    t0 = time.perf_counter()
    try:
        p = resize(spec.base, **{k: v for k, v in case.items() if k in spec.vary})
        row.update(piston_area=p.piston_area, pump_flow=p.pump_flow, accumulator_volume=p.accumulator_volume,
                   supply_pressure=nominal_supply_pressure(p), valve_full_area=p.valve_full_area)
        design, choice = _choose(spec, p)
        row["weights"] = json.dumps(choice)
        iso = evaluate(design, "iso-c-60")
        m, r = iso.metrics, iso.ratios
        row.update(body_acc_rms=r["body_acc_rms"], susp_travel_rms=r["susp_travel_rms"],
                   tyre_load_rms_rel=r["tyre_load_rms_rel"],
                   **{k: m[k] for k in ("pump_power_mean", "pump_power_peak", "valve_loss_mean", "relief_loss_mean",
                                        "relief_flow_mean")})
        bump = evaluate(design, "bump5")
        row["bump_peak"] = bump.ratios["body_acc_peak"]
        fails = []
        for name in spec.limits:
            verdict = (ACCEPTANCE[name].check(iso) if name == "iso-comfort" else ACCEPTANCE[name].check(bump)
                       if name == "bump" else ACCEPTANCE[name].run(design)[0])
            if name == "iso-grid":
                row["grid_comfort"] = dict(verdict.values)["body_acc_rms"]
            fails += verdict.failures
        # a run the model cannot vouch for does not meet anything: cavitation (the model has none), a travel stop,
        # on the ISO road or on the bump (a car meets both)
        fails += [w.split(":")[0] + f" on {sc}" for sc, ev in (("iso-c-60", iso), ("bump5", bump))
                  for w in ev.warnings if w.startswith(UNPHYSICAL)]
        row.update(meets=not fails, failures=" | ".join(fails), error="",
                   warnings=" | ".join([f"iso-c-60: {w}" for w in iso.warnings] + [f"bump5: {w}" for w in bump.warnings]))
    except Exception as exc:                 # recorded, not lost: the run goes on
        row.update(meets=False, error=f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}",
                   trace=traceback.format_exc(limit=2)[-400:])
    row["wall_s"] = time.perf_counter() - t0
    return row


COLUMNS_TAIL = (*SIZES, "weights", "body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel", "bump_peak", "grid_comfort",
                "pump_power_mean", "pump_power_peak", "valve_loss_mean", "relief_loss_mean", "relief_flow_mean",
                "meets", "failures", "warnings", "error", "wall_s")


def _columns(spec: SizeSpec) -> list[str]:
    return ["case", *spec.vary, *COLUMNS_TAIL]


def _run_one(case, spec, parent=None):
    from .sweep import _die_with_parent

    _die_with_parent(parent)
    return size_candidate(case, spec)


def run_size(spec: SizeSpec, *, out, workers: int | None = None, scheduler: str | None = None, resume: bool = False,
             progress: bool = False) -> dict:
    """Run every candidate (those already in ``out/results.csv`` skipped with ``resume``); returns
    ``{"rows", "path", "ran", "skipped", "failed", "wall_s"}``."""
    import csv

    from .sweep import _read_done

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path, stamp = out / "results.csv", out / "spec.json"
    fp = spec.fingerprint()
    if resume and path.exists():
        old = json.loads(stamp.read_text()) if stamp.exists() else {}
        if old.get("fingerprint") != fp:
            raise ValueError(f"size: {out} holds a sizing run with another spec; resume it with the same options, "
                             f"or give another --out")
    todo = candidates(spec)
    done = _read_done(path) if resume else {}
    pending = [c for c in todo if c["case"] not in done]
    cols = _columns(spec)
    state = {"f": None, "w": None}
    new = []
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(pending), desc="size", unit="candidate", leave=False)

    def record(row):
        if state["f"] is None:              # opened at the first finished candidate
            fresh = not (resume and path.exists())
            f = path.open("w" if fresh else "a", newline="")
            w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
            if fresh:
                w.writeheader()
            write_atomic(stamp, json.dumps({"fingerprint": fp, "spec": spec.describe()}, indent=1))
            state.update(f=f, w=w)
        state["w"].writerow(row)
        state["f"].flush()
        new.append(row)
        if bar is not None:
            bar.update(1)

    try:
        if scheduler is not None:
            from distributed import Client, as_completed

            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise ValueError(f"size: cannot reach the Dask scheduler at {scheduler} "
                                 f"({str(exc).splitlines()[0][:120]})") from None
            for fut in as_completed(client.map(size_candidate, pending, spec=spec, pure=False)):
                record(fut.result())
            client.close()
        else:
            n = min(os.cpu_count() or 1, len(pending) or 1) if workers is None else max(1, int(workers))
            if n == 1:
                for c in pending:
                    record(size_candidate(c, spec))
            else:
                import concurrent.futures as cf
                import multiprocessing as mp

                with cf.ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn")) as pool:
                    futs = [pool.submit(_run_one, c, spec, os.getpid()) for c in pending]
                    for fut in cf.as_completed(futs):
                        record(fut.result())
    finally:
        if state["f"] is not None:
            state["f"].close()
        if bar is not None:
            bar.close()
    rows = sorted(_read_done(path).values(), key=lambda r: int(r["case"]))
    return {"rows": rows, "path": str(path), "ran": len(new), "skipped": len(todo) - len(pending),
            "failed": sum(1 for r in new if r.get("error")), "wall_s": time.perf_counter() - t0}


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _meets(row) -> bool:
    return str(row.get("meets")) in ("True", "true", "1")


def pareto(rows: list[dict], x: str, y: str = "body_acc_rms", *, feasible: bool = True) -> list[dict]:
    """The rows no other row beats in both ``x`` and ``y`` (smaller is better), by increasing ``x``, among
    those meeting every limit (``feasible``; all that ran when none does, so that the front shows how far
    the range is from the limits); failed rows left out."""
    ok = [r for r in rows if not r.get("error") and math.isfinite(_num(r.get(x))) and math.isfinite(_num(r.get(y)))]
    if feasible and any(_meets(r) for r in ok):
        ok = [r for r in ok if _meets(r)]
    ok.sort(key=lambda r: (_num(r[x]), _num(r[y])))
    front, best_y = [], math.inf
    for r in ok:
        if _num(r[y]) < best_y:
            front.append(r)
            best_y = _num(r[y])
    return front


def best(rows: list[dict], spec: SizeSpec) -> dict | None:
    """The smallest candidate by the spec's objective among those meeting every limit (None: none does);
    ties by comfort."""
    key = OBJECTIVES[spec.objective][2]
    ok = [r for r in rows if _meets(r) and not r.get("error")]
    return min(ok, key=lambda r: (key(r), _num(r["body_acc_rms"]))) if ok else None


def _size_column(spec: SizeSpec) -> str:
    """The row column the objective's hardware size is (for the size front; the pump power for a power
    objective, whose front is the power one: then the piston area)."""
    col = {"accumulator-volume": "accumulator_volume", "piston-area": "piston_area", "pump-flow": "pump_flow",
           "supply-pressure": "supply_pressure"}.get(spec.objective)
    return col or ("accumulator_volume" if "accumulator_volume" in spec.vary else "piston_area")
