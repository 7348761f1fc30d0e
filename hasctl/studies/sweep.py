"""Robustness sweeps: many nonlinear closed-loop runs over parameter spread x designs.

A sweep is a table of cases.  Each case perturbs the car (multipliers of :class:`~hasctl.parameters.
Parameters` fields: sprung mass, bulk modulus, piston clearance (leakage), relief pressure, ...) and the
road (ISO 8608 class, speed, seed) and runs one design on it; the controller is the design built for
the *nominal* parameters (a robustness sweep asks what a fixed controller does on a spread of cars).
Each run is :func:`hasctl.evaluate` (the design and the passive car on the same perturbed car and road),
so that every row carries the ratios the acceptance criterion uses (``acceptance``, default
``hinf-ls`` of :data:`hasctl.ACCEPTANCE`).  Designs are :class:`~hasctl.Design` values, the catalogue's or
a user's own; they reach the worker processes once each (pickled; a catalogue design or one loaded from a
script is rebuilt there by name).

Cases come from a grid (every ``--vary FIELD=V1,V2,..`` list crossed) or Monte Carlo (``--vary
FIELD=LO:HI`` uniform multipliers, ``samples`` draws from ``seed``).  Execution: a local process pool
(default), or Dask distributed when a scheduler address is given.  Every finished case is appended to
``results.csv`` at once (failed runs with their error), so an interrupted sweep resumes where it
stopped (``resume=True`` skips the case ids already there); ``results.npz`` holds the same table.
Every perturbed car runs the one compiled plant step of its model, with its parameters as a run-time
input (:mod:`hasctl.model.parametric`): nothing is compiled per car.  A worker runs an LTI design's
cases :data:`BATCH` at a time as one batch of closed loops (:func:`hasctl.simulate_many`), and their
passive cars as another; other designs case by case.

Examples
--------
>>> import hasctl
>>> d = hasctl.registry.design("passive", hasctl.parameters.thesis())
>>> spec = SweepSpec(designs=(d,), vary={"sprung_mass": (0.8, 1.2)}, samples=3, duration=1.0)
>>> [round(c["sprung_mass"], 3) for c in cases(spec)]
[1.055, 0.908, 0.816]
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import time
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..files import write_atomic
from ..synthesis.design import Design, picklable
from .acceptance import ACCEPTANCE
from .evaluate import evaluate
from .robustness import perturbed

__all__ = ["SweepSpec", "cases", "run_case", "run_sweep", "parse_vary", "summarise", "num"]

METRICS = ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel", "body_acc_peak", "susp_travel_peak")
ROAD_KEYS = ("road_class", "speed_kmh", "road_seed")


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep.  ``vary`` maps a Parameters field (or ``speed_kmh``) to a ``(lo, hi)`` range of
    multipliers (Monte Carlo) or a list of multipliers (grid); road classes, speeds and road seeds are
    crossed with every case (grid) or drawn (Monte Carlo)."""

    designs: tuple = ()
    vary: dict = field(default_factory=dict)
    road_classes: tuple = ("C",)
    speeds_kmh: tuple = (60.0,)
    road_seeds: tuple = (1,)
    samples: int = 20
    seed: int = 0
    duration: float = 10.0
    #: the acceptance criterion a row's ``meets`` checks (:data:`hasctl.ACCEPTANCE`)
    acceptance: str = "hinf-ls"

    def __post_init__(self):
        import dataclasses

        from ..model.parameters import Parameters

        object.__setattr__(self, "designs", tuple(self.designs))
        if not self.designs:
            raise ValueError("sweep: give at least one design")
        for d in self.designs:
            if not isinstance(d, (Design, _Named)):
                raise ValueError(f"sweep: designs must be hasctl.Design values, not {type(d).__name__} "
                                 f"(hasctl.sweep builds catalogue names)")
        names = [d.name for d in self.designs]
        if len(set(names)) != len(names):
            raise ValueError(f"sweep: two designs share a name: {', '.join(names)}")
        if self.acceptance not in ACCEPTANCE:
            raise ValueError(f"sweep: unknown acceptance criterion {self.acceptance!r}; "
                             f"criteria: {', '.join(ACCEPTANCE)}")
        fields = {f.name for f in dataclasses.fields(Parameters) if f.type in ("float", float)}
        for k, v in self.vary.items():
            if k not in fields:
                raise ValueError(f"sweep: {k!r} is not a Parameters field (e.g. sprung_mass, oil_bulk_modulus, "
                                 f"piston_clearance, relief_cracking_pressure)")
            vals = list(v)
            if not vals or not all(isinstance(x, (int, float)) and math.isfinite(x) and x > 0 for x in vals):
                raise ValueError(f"sweep: {k!r} needs positive finite multipliers, got {v!r}")
        for c in self.road_classes:
            if c not in "ABCDEFGH" or len(c) != 1:
                raise ValueError(f"sweep: road class {c!r} is not one of A..H")
        if not all(math.isfinite(s) and 0 < s <= MAX_SPEED_KMH for s in self.speeds_kmh):
            raise ValueError(f"sweep: speeds {self.speeds_kmh!r} km/h must be in (0, {MAX_SPEED_KMH:g}]")
        if not all(isinstance(r, (int, np.integer)) and r >= 0 for r in self.road_seeds):
            raise ValueError(f"sweep: road seeds {self.road_seeds!r} must be non-negative integers")
        if not (isinstance(self.samples, int) and 1 <= self.samples <= MAX_CASES):
            raise ValueError(f"sweep: samples {self.samples!r} must be an integer in 1..{MAX_CASES}")
        grid = math.prod(len(list(v)) for v in self.vary.values()) * len(self.road_classes) * \
            len(self.speeds_kmh) * len(self.road_seeds) * len(self.designs)
        if not self.monte_carlo and grid > MAX_CASES:
            raise ValueError(f"sweep: the grid has {grid} cases, more than {MAX_CASES}")
        for d in self.designs:            # every corner of the ranges must be a valid car (checked before any run)
            if isinstance(d, Design):
                for k, v in self.vary.items():
                    for x in (v if not (isinstance(v, tuple) and len(v) == 2) else (min(v), max(v))):
                        try:
                            perturbed(d.params, {k: x})
                        except ValueError as exc:
                            raise ValueError(f"sweep: {k} x{x:g} is not a valid car for {d.name!r}: "
                                             f"{str(exc).splitlines()[0]}") from None
        if not (math.isfinite(self.duration) and 0 < self.duration <= 600):
            raise ValueError(f"sweep: duration {self.duration!r} s must be in (0, 600]")

    def describe(self) -> dict:
        """What defines the sweep's cases and runs (the designs by name), as JSON-ready values."""
        return {"designs": [d.name for d in self.designs], "vary": {k: list(v) for k, v in self.vary.items()},
                "monte_carlo": self.monte_carlo, "road_classes": list(self.road_classes),
                "speeds_kmh": list(self.speeds_kmh), "road_seeds": [int(r) for r in self.road_seeds],
                "samples": self.samples, "seed": self.seed, "duration": self.duration, "acceptance": self.acceptance}

    def fingerprint(self) -> str:
        """A hash of :meth:`describe` (``spec.json`` in the output folder): a resume must match it."""
        import hashlib

        return hashlib.sha256(json.dumps(self.describe(), sort_keys=True).encode()).hexdigest()[:16]

    @property
    def limits(self) -> dict[str, float]:
        """metric -> bound of the sweep's acceptance criterion."""
        return {lim.metric: lim.bound for lim in ACCEPTANCE[self.acceptance].limits}

    @property
    def design_names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.designs)

    def __getstate__(self):
        # the designs travel once per worker (run_sweep's initializer), not with every case
        state = dict(self.__dict__)
        state["designs"] = tuple(_Named(d.name) for d in self.designs)
        return state

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)

    @property
    def monte_carlo(self) -> bool:
        return any(isinstance(v, tuple) and len(v) == 2 for v in self.vary.values())


def parse_vary(items) -> dict:
    """``["sprung_mass=0.7:1.3", "oil_bulk_modulus=0.5,1"]`` -> ``{"sprung_mass": (0.7, 1.3),
    "oil_bulk_modulus": [0.5, 1.0]}``; ValueError with the item on bad input."""
    out = {}
    for item in items or ():
        name, sep, val = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--vary {item!r}: expected FIELD=LO:HI or FIELD=V1,V2,...")
        try:
            if ":" in val:
                lo, hi = (float(x) for x in val.split(":"))
                if not lo < hi:
                    raise ValueError
                out[name.strip()] = (lo, hi)
            else:
                out[name.strip()] = [float(x) for x in val.split(",")]
        except ValueError:
            raise ValueError(f"--vary {item!r}: {val!r} is not LO:HI (LO < HI) or a list of numbers") from None
    return out


def cases(spec: SweepSpec) -> list[dict]:
    """The sweep's cases: each a dict of multipliers, road keys, ``design`` and a stable ``case`` id."""
    rng = np.random.default_rng(spec.seed)
    out = []
    if spec.monte_carlo:
        for i in range(spec.samples):
            c = {}
            for k, v in spec.vary.items():
                c[k] = float(rng.uniform(*v)) if isinstance(v, tuple) and len(v) == 2 else float(rng.choice(v))
            c["road_class"] = str(rng.choice(list(spec.road_classes)))
            c["speed_kmh"] = float(rng.choice(list(spec.speeds_kmh)))
            c["road_seed"] = int(rng.choice(list(spec.road_seeds)))
            out.append(c)
    else:
        keys = list(spec.vary)
        for combo in itertools.product(*(spec.vary[k] for k in keys), spec.road_classes, spec.speeds_kmh,
                                       spec.road_seeds):
            c = dict(zip(keys, (float(x) for x in combo[:len(keys)])))
            c.update(road_class=combo[-3], speed_kmh=float(combo[-2]), road_seed=int(combo[-1]))
            out.append(c)
    rows = []
    for i, c in enumerate(out):
        for d in spec.design_names:
            rows.append(dict(c, design=d, case=f"{d}/{i}"))
    return rows


@dataclass(frozen=True)
class _Named:
    """A design's place in a pickled spec: its name (the worker holds the design itself)."""

    name: str


#: the designs of the sweep running in this worker process, by name (set once by _init_worker)
_WORKER: dict = {}


def _init_worker(designs, parent: int | None = None) -> None:
    _die_with_parent(parent)
    _WORKER.clear()
    _WORKER.update({d.name: d for d in designs})


def _die_with_parent(parent: int | None = None) -> None:
    """Ask Linux to end this worker when the sweep's process ends, however it ends (even SIGKILL), so
    that no worker is left behind as an orphan (elsewhere a no-op); a worker whose sweep ended while it
    was starting (before it could ask) ends at once."""
    import ctypes
    import signal
    import sys

    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)     # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if parent is not None and os.getppid() != parent:
        os._exit(1)


def run_case(case: dict, spec: SweepSpec, designs=None) -> dict:
    """One case: the design (built for its nominal car) on the perturbed car and road; never raises —
    a failure is returned in ``error``."""
    return _run_case(case, spec, _pool(spec, designs))


def _pool(spec: SweepSpec, designs=None) -> dict:
    """Design name -> Design: the given designs, the spec's own, or a worker's (sent once at its start)."""
    return {d.name: d for d in designs} if designs is not None else (
        {d.name: d for d in spec.designs if isinstance(d, Design)} or _WORKER)


def _case_inputs(case: dict, spec: SweepSpec, design):
    """The perturbed car and the road of a case."""
    from ..model.roads import iso8608

    p = perturbed(design.params, {k: v for k, v in case.items() if k in spec.vary})
    road = iso8608(case["road_class"], speed=case["speed_kmh"] / 3.6, duration=spec.duration, seed=case["road_seed"])
    return p, road


def _fill(row: dict, ev, spec: SweepSpec) -> dict:
    ratios = ev.ratios
    for m in METRICS + ("susp_travel_dyn",):
        row[m] = ev.metrics[m]
        row[m + "_ratio"] = ratios[m]
    row["meets"] = ACCEPTANCE[spec.acceptance].check_ratios(ratios).passed
    row["warnings"] = " | ".join(ev.warnings)
    row["error"] = ""
    return row


def _run_case(case: dict, spec: SweepSpec, pool: dict) -> dict:
    row = dict(case)
    t0 = time.perf_counter()
    try:
        design = pool[case["design"]]
        p, road = _case_inputs(case, spec, design)
        _fill(row, evaluate(design, road, params=p), spec)
    except Exception as exc:                 # recorded, not lost: the sweep goes on
        row["error"] = f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
        row["meets"] = False
        row["trace"] = traceback.format_exc(limit=2)[-400:]
    row["wall_s"] = time.perf_counter() - t0
    return row


#: the most cases a sweep may have, and the fastest vehicle speed it takes [km/h]
MAX_CASES = 1_000_000
MAX_SPEED_KMH = 300.0

#: cases of one LTI design a worker runs as one batch (:func:`hasctl.simulate_many`)
BATCH = 8
#: simulated seconds below which a sweep of LTI designs runs in this process rather than in workers
SMALL_SWEEP_S = 300.0


def run_cases(group: list, spec: SweepSpec, designs=None, threads: int = 1) -> list[dict]:
    """Cases of one design: an LTI design's (or the passive car's) as one batch of closed loops, and
    the passive cars as another (:func:`hasctl.simulate_many`, one mapped call per second of road);
    other designs, or a batch that fails, case by case (:func:`run_case`).  The rows are those of
    :func:`run_case`."""
    from ..simulation.batch import simulate_many
    from ..synthesis.designs import passive
    from .evaluate import Evaluation

    design = _pool(spec, designs).get(group[0]["design"])
    lti = design is not None and (design.controller is None or design.is_lti)
    if len(group) < 2 or not lti:
        return [run_case(c, spec, designs) for c in group]
    t0 = time.perf_counter()
    try:
        inputs = [_case_inputs(c, spec, design) for c in group]
        cars, roads = [p for p, _ in inputs], [r for _, r in inputs]
        runs = simulate_many(design, roads, params=cars, seed=[0] * len(group), threads=threads)
        refs = simulate_many(passive(design.params), roads, params=cars, seed=[0] * len(group), threads=threads,
                             name="passive")
    except Exception:                        # a batch that fails is run case by case, each error recorded
        return [run_case(c, spec, designs) for c in group]
    wall = (time.perf_counter() - t0) / len(group)
    rows = []
    for c, p, road, res, ref in zip(group, cars, roads, runs, refs):
        row = dict(c)
        try:
            _fill(row, Evaluation(design=design, road=road, params=p, result=res, passive_result=ref), spec)
        except Exception as exc:
            row["error"] = f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
            row["meets"] = False
        row["wall_s"] = wall
        rows.append(row)
    return rows


def _groups(pending: list, size: int) -> list[list]:
    """The pending cases in batches of ``size`` cases of one design (in case order within a design)."""
    by: dict = {}
    for c in pending:
        by.setdefault(c["design"], []).append(c)
    return [cs[i:i + size] for cs in by.values() for i in range(0, len(cs), size)]


COLUMNS_TAIL = tuple(m + s for m in METRICS + ("susp_travel_dyn",) for s in ("", "_ratio")) + (
    "meets", "warnings", "error", "wall_s")


def _columns(spec: SweepSpec) -> list[str]:
    return ["case", "design", *spec.vary, *ROAD_KEYS, *COLUMNS_TAIL]


def _read_done(path: Path) -> dict:
    """The finished rows of a results file; a torn last line (a sweep killed while writing it) is cut
    off the file, so that its case runs again and the next row starts on a line of its own."""
    if not path.exists():
        return {}
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        keep = data.rfind(b"\n") + 1
        with path.open("r+b") as f:
            f.truncate(keep)
    with path.open(newline="") as f:
        reader = csv.DictReader(f)
        return {r["case"]: r for r in reader if None not in r and None not in r.values()}


def run_sweep(spec: SweepSpec, *, out, workers: int | None = None, scheduler: str | None = None,
              resume: bool = False, progress: bool = False, dask_client=None) -> dict:
    """Run every case (skipping those already in ``out/results.csv`` with ``resume``); returns
    ``{"rows", "path", "ran", "skipped", "failed", "wall_s"}``.

    ``workers`` local processes (default: a process per CPU; one process, its batches on a thread per CPU, for a
    sweep of LTI designs shorter than :data:`SMALL_SWEEP_S` simulated seconds); ``scheduler`` a Dask address
    (``tcp://host:port``) or ``dask_client`` a ``distributed.Client`` to run on instead.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.csv"
    fingerprint = spec.fingerprint()
    stamp = out / "spec.json"
    if resume and path.exists():
        old = json.loads(stamp.read_text()) if stamp.exists() else {}
        if old.get("fingerprint") != fingerprint:
            raise ValueError(f"sweep: {out} holds a sweep with another spec ({_spec_difference(old, spec)}); "
                             f"resume it with the same options, or give another --out")
    todo = cases(spec)
    done = _read_done(path) if resume else {}
    pending = [c for c in todo if c["case"] not in done]
    cols = _columns(spec)
    t0 = time.perf_counter()
    new = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(pending), desc="sweep", unit="run", leave=False)
    state = {"f": None, "w": None}

    def _open():
        """The results file, opened at the first finished run: a sweep that fails to start leaves the
        previous results as they were."""
        fresh = not (resume and path.exists())
        f = path.open("w" if fresh else "a", newline="")
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        if fresh:
            w.writeheader()
        write_atomic(stamp, json.dumps({"fingerprint": fingerprint, "spec": spec.describe()}, indent=1))
        state.update(f=f, w=w)

    def record(row):
        if state["f"] is None:
            _open()
        state["w"].writerow(row)
        state["f"].flush()
        new.append(row)
        if bar is not None:
            bar.update(1)

    try:
        if dask_client is not None or scheduler is not None:
            client = dask_client
            if client is None:
                from distributed import Client

                try:
                    client = Client(scheduler, timeout="10s")
                except (OSError, TimeoutError) as exc:
                    raise ValueError(f"sweep: cannot reach the Dask scheduler at {scheduler} "
                                     f"({str(exc).splitlines()[0][:120]})") from None
            from distributed import as_completed

            shared = client.scatter(list(spec.designs), broadcast=True)
            futs = client.map(run_case, pending, spec=spec, designs=shared, pure=False)
            for fut in as_completed(futs):
                record(fut.result())
            if dask_client is None:
                client.close()
        else:
            cpus = os.cpu_count() or 1
            all_lti = all(d.controller is None or d.is_lti for d in spec.designs if isinstance(d, Design))
            # a small sweep of LTI designs runs as batches on CasADi's threads in this process: worker
            # processes pay their start-up and the designs' rebuild, which a sweep of less than about
            # SMALL_SWEEP_S simulated seconds does not earn back (benchmarks/sweep_scaling.py)
            small = all_lti and len(pending) * spec.duration <= SMALL_SWEEP_S
            n = (1 if small else min(cpus, len(pending) or 1)) if workers is None else max(1, int(workers))
            threads = cpus if n == 1 else 1
            ok, why = picklable(spec.designs)
            if n > 1 and not ok:
                warnings.warn(f"sweep: {why}; running in this process", stacklevel=2)
                n = 1
            groups = _groups(pending, BATCH)
            if n == 1:
                for g in groups:
                    for row in run_cases(g, spec, designs=spec.designs, threads=threads):
                        record(row)
            else:
                import concurrent.futures as cf
                import multiprocessing as mp

                import signal

                with cf.ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"),
                                            initializer=_init_worker, initargs=(spec.designs, os.getpid())) as pool:
                    def _stop(signum, frame):          # SIGTERM (timeout, a batch scheduler): end the workers too
                        for proc in list(getattr(pool, "_processes", {}).values()):
                            proc.terminate()
                        raise SystemExit(128 + signum)

                    previous = signal.signal(signal.SIGTERM, _stop)
                    try:
                        for fut in cf.as_completed([pool.submit(run_cases, g, spec) for g in groups]):
                            for row in fut.result():
                                record(row)
                    finally:
                        signal.signal(signal.SIGTERM, previous)
    finally:
        if state["f"] is not None:
            state["f"].close()
    if bar is not None:
        bar.close()
    rows = list(_read_done(path).values())
    _write_npz(out / "results.npz", rows, cols)
    return {"rows": rows, "path": str(path), "ran": len(new), "skipped": len(todo) - len(pending),
            "failed": sum(1 for r in new if r.get("error")), "wall_s": time.perf_counter() - t0}


def _spec_difference(old: dict, spec: SweepSpec) -> str:
    """Which options differ between a stored spec and ``spec`` (for the refusal to resume)."""
    prev, now = old.get("spec") or {}, spec.describe()
    diff = [k for k in now if prev.get(k) != now[k]]
    return "differs in " + ", ".join(diff) if diff and prev else "no spec.json recorded"


def _write_npz(path: Path, rows: list[dict], cols: list[str]) -> None:
    arrays = {}
    for c in cols:
        vals = [r.get(c, "") for r in rows]
        try:
            arrays[c] = np.array([float(v) if v not in ("", None) else np.nan for v in vals])
        except (TypeError, ValueError):
            arrays[c] = np.array([str(v) for v in vals])
    np.savez_compressed(path, **arrays)


def num(v) -> float:
    """``float(v)``, nan when it is not a number (CSV cells)."""
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def summarise(rows: list[dict], spec: SweepSpec) -> dict:
    """Per design: runs, failures, fraction meeting the acceptance criterion, and the worst case per limit."""
    out = {}
    for d in spec.design_names:
        rs = [r for r in rows if r["design"] == d]
        ok = [r for r in rs if not r.get("error")]
        meets = [r for r in ok if str(r.get("meets")) in ("True", "true", "1")]
        worst = {}
        for m in spec.limits:
            vals = [(num(r[m + "_ratio"]), r) for r in ok]
            if vals:
                v, r = max(vals, key=lambda t: t[0])
                worst[m] = {"ratio": v, "case": r["case"], **{k: num(r[k]) for k in spec.vary},
                            **{k: r[k] for k in ROAD_KEYS}}
        out[d] = {"runs": len(rs), "failed": len(rs) - len(ok), "meets_fraction": len(meets) / len(ok) if ok else 0.0,
                  "worst": worst}
    return out
