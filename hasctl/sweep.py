"""Robustness sweeps: many nonlinear closed-loop runs over parameter spread x designs (issue 10).

A sweep is a table of cases.  Each case perturbs the car (multipliers of :class:`~hasctl.parameters.
Parameters` fields: sprung mass, bulk modulus, piston clearance (leakage), relief pressure, ...) and the
road (ISO 8608 class, speed, seed) and runs one design on it; the controller is the design built for
the *nominal* parameters (a robustness sweep asks what a fixed controller does on a spread of cars).
Each run is the normal :func:`hasctl.simulate`, plus the passive car on the same perturbed car and road,
so that every row carries the ratios the acceptance limits use.

Cases come from a grid (every ``--vary FIELD=V1,V2,..`` list crossed) or Monte Carlo (``--vary
FIELD=LO:HI`` uniform multipliers, ``samples`` draws from ``seed``).  Execution: a local process pool
(default), or Dask distributed when a scheduler address is given.  Every finished case is appended to
``results.csv`` at once (failed runs with their error), so an interrupted sweep resumes where it
stopped (``resume=True`` skips the case ids already there); ``results.npz`` holds the same table.
Plant steps run in CasADi's VM in the workers (``HASCTL_JIT=off``): every perturbed car would
otherwise compile its own step (2 s of gcc for a 0.4 s run).

Examples
--------
>>> spec = SweepSpec(designs=("lqr",), vary={"sprung_mass": (0.8, 1.2)}, samples=3, duration=1.0)
>>> [round(c["sprung_mass"], 3) for c in cases(spec)]
[1.055, 0.908, 0.816]
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["SweepSpec", "cases", "run_case", "run_sweep", "parse_vary", "ACCEPT", "summarise"]

#: the acceptance limits a sweep row is checked against (ratios to the equally perturbed passive car;
#: issue 6's limits, travel as the dynamic travel)
ACCEPT = {"body_acc_rms": 0.85, "susp_travel_dyn": 1.0, "tyre_load_rms_rel": 1.2}
METRICS = ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel", "body_acc_peak", "susp_travel_peak")
ROAD_KEYS = ("road_class", "speed_kmh", "road_seed")


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep.  ``vary`` maps a Parameters field (or ``speed_kmh``) to a ``(lo, hi)`` range of
    multipliers (Monte Carlo) or a list of multipliers (grid); road classes, speeds and road seeds are
    crossed with every case (grid) or drawn (Monte Carlo)."""

    designs: tuple = ("lqr",)
    params: str = "upgraded"
    vary: dict = field(default_factory=dict)
    road_classes: tuple = ("C",)
    speeds_kmh: tuple = (60.0,)
    road_seeds: tuple = (1,)
    samples: int = 20
    seed: int = 0
    duration: float = 10.0

    def __post_init__(self):
        from . import registry
        from .parameters import Parameters, named

        named(self.params)
        for d in self.designs:
            registry.get(d)
        fields = {f.name for f in dataclasses.fields(Parameters)}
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
        if not all(math.isfinite(s) and s > 0 for s in self.speeds_kmh):
            raise ValueError(f"sweep: speeds {self.speeds_kmh!r} must be positive")
        if not (isinstance(self.samples, int) and self.samples >= 1):
            raise ValueError(f"sweep: samples {self.samples!r} must be a positive integer")
        if not (math.isfinite(self.duration) and 0 < self.duration <= 600):
            raise ValueError(f"sweep: duration {self.duration!r} s must be in (0, 600]")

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
        for d in spec.designs:
            rows.append(dict(c, design=d, case=f"{d}/{i}"))
    return rows


_CACHE: dict = {}


def run_case(case: dict, spec: SweepSpec) -> dict:
    """One case: the design built for the nominal set, on the perturbed car and road; never raises —
    a failure is returned in ``error``."""
    old = os.environ.get("HASCTL_JIT")
    os.environ["HASCTL_JIT"] = "off" if old is None else old
    try:
        return _run_case(case, spec)
    finally:
        if old is None:
            os.environ.pop("HASCTL_JIT", None)


def _run_case(case: dict, spec: SweepSpec) -> dict:
    from . import registry
    from .closedloop import simulate
    from .parameters import named
    from .roads import iso8608

    row = dict(case)
    t0 = time.perf_counter()
    try:
        params = named(spec.params)
        key = (case["design"], spec.params)
        if key not in _CACHE:
            _CACHE[key] = registry.build(case["design"], params)[1]
        ctrl = _CACHE[key]
        mult = {k: v for k, v in case.items() if k in spec.vary}
        p = dataclasses.replace(params, **{k: getattr(params, k) * m for k, m in mult.items()})
        plant = registry.plant(case["design"], p)
        pas = registry.plant("passive", p)
        road = iso8608(case["road_class"], speed=case["speed_kmh"] / 3.6, duration=spec.duration,
                       seed=case["road_seed"])
        noise = (getattr(ctrl, "info", None) or {}).get("sensor_noise")
        res = simulate(plant, ctrl, road, noise=noise, name=case["design"])
        ref = simulate(pas, None, road)
        for m in METRICS:
            row[m] = res.metrics[m]
            row[m + "_ratio"] = res.metrics[m] / ref.metrics[m] if ref.metrics[m] else math.nan
        # dynamic travel (about the mean): a design holding the nominal ride height of a heavier car
        # carries a constant offset, which is levelling, not rattle (hasctl.evaluation.robustness)
        row["susp_travel_dyn"] = float(np.std(res.output("susp_travel")))
        row["susp_travel_dyn_ratio"] = row["susp_travel_dyn"] / float(np.std(ref.output("susp_travel")))
        row["meets"] = all(row[k + "_ratio"] <= v for k, v in ACCEPT.items())
        row["warnings"] = " | ".join(res.warnings)
        row["error"] = ""
    except Exception as exc:                 # recorded, not lost: the sweep goes on
        row["error"] = f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
        row["meets"] = False
        row["trace"] = traceback.format_exc(limit=2)[-400:]
    row["wall_s"] = time.perf_counter() - t0
    return row


COLUMNS_TAIL = tuple(m + s for m in METRICS + ("susp_travel_dyn",) for s in ("", "_ratio")) + (
    "meets", "warnings", "error", "wall_s")


def _columns(spec: SweepSpec) -> list[str]:
    return ["case", "design", *spec.vary, *ROAD_KEYS, *COLUMNS_TAIL]


def _read_done(path: Path) -> dict:
    if not path.exists():
        return {}
    with path.open() as f:
        return {r["case"]: r for r in csv.DictReader(f)}


def run_sweep(spec: SweepSpec, *, out, workers: int | None = None, scheduler: str | None = None,
              resume: bool = False, progress: bool = False, dask_client=None) -> dict:
    """Run every case (skipping those already in ``out/results.csv`` with ``resume``); returns
    ``{"rows", "path", "ran", "skipped", "failed", "wall_s"}``.

    ``workers`` local processes (default: the CPU count); ``scheduler`` a Dask address
    (``tcp://host:port``) or ``dask_client`` a ``distributed.Client`` to run on instead.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.csv"
    todo = cases(spec)
    done = _read_done(path) if resume else {}
    if not resume and path.exists():
        path.unlink()
    pending = [c for c in todo if c["case"] not in done]
    cols = _columns(spec)
    t0 = time.perf_counter()
    new = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(pending), desc="sweep", unit="run", leave=False)
    write_header = not path.exists()
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        if write_header:
            w.writeheader()

        def record(row):
            w.writerow(row)
            f.flush()
            new.append(row)
            if bar is not None:
                bar.update(1)

        if dask_client is not None or scheduler is not None:
            client = dask_client
            if client is None:
                from distributed import Client

                client = Client(scheduler)
            from distributed import as_completed

            futs = client.map(run_case, pending, spec=spec, pure=False)
            for fut in as_completed(futs):
                record(fut.result())
            if dask_client is None:
                client.close()
        else:
            n = min(os.cpu_count() or 1, len(pending) or 1) if workers is None else max(1, int(workers))
            if n == 1:
                for c in pending:
                    record(run_case(c, spec))
            else:
                import concurrent.futures as cf
                import multiprocessing as mp

                with cf.ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn")) as pool:
                    for fut in cf.as_completed([pool.submit(run_case, c, spec) for c in pending]):
                        record(fut.result())
    if bar is not None:
        bar.close()
    rows = list(_read_done(path).values())
    _write_npz(out / "results.npz", rows, cols)
    return {"rows": rows, "path": str(path), "ran": len(new), "skipped": len(todo) - len(pending),
            "failed": sum(1 for r in new if r.get("error")), "wall_s": time.perf_counter() - t0}


def _write_npz(path: Path, rows: list[dict], cols: list[str]) -> None:
    arrays = {}
    for c in cols:
        vals = [r.get(c, "") for r in rows]
        try:
            arrays[c] = np.array([float(v) if v not in ("", None) else np.nan for v in vals])
        except (TypeError, ValueError):
            arrays[c] = np.array([str(v) for v in vals])
    np.savez_compressed(path, **arrays)


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def summarise(rows: list[dict], spec: SweepSpec) -> dict:
    """Per design: runs, failures, fraction meeting :data:`ACCEPT`, and the worst case per metric."""
    out = {}
    for d in spec.designs:
        rs = [r for r in rows if r["design"] == d]
        ok = [r for r in rs if not r.get("error")]
        meets = [r for r in ok if str(r.get("meets")) in ("True", "true", "1")]
        worst = {}
        for m in ACCEPT:
            vals = [(_num(r[m + "_ratio"]), r) for r in ok]
            if vals:
                v, r = max(vals, key=lambda t: t[0])
                worst[m] = {"ratio": v, "case": r["case"], **{k: _num(r[k]) for k in spec.vary},
                            **{k: r[k] for k in ROAD_KEYS}}
        out[d] = {"runs": len(rs), "failed": len(rs) - len(ok), "meets_fraction": len(meets) / len(ok) if ok else 0.0,
                  "worst": worst}
    return out


def write_report(rows: list[dict], spec: SweepSpec, out) -> str:
    """``out/sweep.html``: per design the distribution of each ratio (box plots), the fraction of runs
    meeting :data:`ACCEPT`, the worst cases with their parameters, and the failed runs."""
    from jinja2 import Environment, FileSystemLoader, select_autoescape

    from .report import plots
    import matplotlib.pyplot as plt

    out = Path(out)
    keys = [("body_acc_rms", "RMS body acc"), ("susp_travel_dyn", "dynamic travel"),
            ("tyre_load_rms_rel", "RMS tyre load"), ("body_acc_peak", "peak body acc")]
    fig, axes = plt.subplots(1, len(keys), figsize=(11, 3.6))
    for ax, (k, lab) in zip(axes, keys):
        data = [[_num(r[k + "_ratio"]) for r in rows if r["design"] == d and not r.get("error")] for d in spec.designs]
        ax.boxplot(data, tick_labels=list(spec.designs))
        if k in ACCEPT:
            ax.axhline(ACCEPT[k], color="r", ls="--", lw=0.8, label=f"limit {ACCEPT[k]}")
            ax.legend(fontsize=7)
        ax.set_title(lab, fontsize=9)
        ax.set_ylabel("ratio to passive [-]")
        ax.tick_params(axis="x", labelsize=7, rotation=30)
    fig.tight_layout()
    box = plots.svg(fig)
    env = Environment(loader=FileSystemLoader(Path(__file__).parent / "report" / "templates"),
                      autoescape=select_autoescape(["html", "j2"]))
    html = env.get_template("sweep.html.j2").render(
        spec=spec, summary=summarise(rows, spec), box=box, accept=ACCEPT, n=len(rows),
        failed=[r for r in rows if r.get("error")], vary=list(spec.vary))
    path = out / "sweep.html"
    path.write_text(html)
    return str(path)
