"""The physical limit of a parameter set's hardware over several roads: python tools/bound_study.py
[--params SET] [--duration T] [--seeds 1,2,3] [--transcription shooting|collocation] [--window W [--commit C]]
[--at-design NAME] [--jobs J] [--max-iter N] [--resolve]

For each seed, :func:`hasctl.studies.bound.bound` on ISO 8608 class C at 60 km/h (the whole road known,
the acceptance limits, the designs' slew) and its replay through the reference simulation; writes
``hasctl/data/bounds.json``, which the report reads (the bound's row and each design's efficiency: the
bound's body-acceleration ratio over the design's, on the same roads).  Prints each solve's status,
iterations, time, and the NLP's and the replay's ratios.

``--at-design NAME`` asks instead how far the catalogue's design ``NAME`` is from the limit at its own
trade-off: on each road it runs the design, then solves the bound with the design's own RMS travel and tyre
load on that road as the limits, its run as the solver's start and, in each window, its own running budgets
(:func:`hasctl.studies.bound.bound`'s ``at_design``).  The rows go under
``sets[SET]["at_design"][NAME]`` with the design's ratios they were computed at, and leave the study at the
acceptance limits as it is (:func:`hasctl.studies.bound.stored_design_bounds` reads them).  ``--jobs J``
solves J roads at once, one process each.  ``--max-iter N`` is ipopt's iteration limit per NLP (default
:class:`~hasctl.studies.bound.BoundSettings`'s).  ``--resolve`` solves only the given seeds again and keeps
the stored study's other rows: allowed only where the settings are the stored ones but for a higher
``--max-iter`` and every window of each kept row converged (ipopt is deterministic, so a higher limit gives a
converged row again), so the study stays what its settings give.
"""

import argparse
import datetime
import json
import subprocess
import sys
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl.model.parameters import SETS, named  # noqa: E402
from hasctl.model.roads import iso8608  # noqa: E402
from hasctl.studies.bound import BOUND_DATA, RATIO_KEYS, BoundSettings, bound  # noqa: E402

def _settings(settings, at_design) -> dict:
    """The settings a study records."""
    out = {k: getattr(settings, k) for k in ("transcription", "substeps", "degree", "subintervals", "slew", "tol",
                                              "max_iter", "warm_start", "stop_margin", "window", "commit")}
    if at_design is not None:                    # the windows' budgets: the design's own running sums
        out["budgets"] = "design"
    return out


def _kept_rows(data: dict, a, settings, seeds: list) -> list:
    """The stored study's rows ``--resolve`` keeps (module docstring), or a one-line ValueError."""
    entry = data.get("sets", {}).get(a.params, {})
    study = entry if a.at_design is None else entry.get("at_design", {}).get(a.at_design)
    if not study or "bounds" not in study:
        raise ValueError(f"--resolve: no stored study for {a.params}" + (f" at {a.at_design}" if a.at_design else ""))
    new, old = _settings(settings, a.at_design), dict(study["settings"])
    if {**old, "max_iter": None} != {**new, "max_iter": None} or new["max_iter"] < old["max_iter"]:
        raise ValueError("--resolve: the settings differ from the stored study's beyond a higher --max-iter")
    keep = [r for r in study["bounds"] if r["road"]["seed"] not in seeds]
    if any(r["road"]["duration"] != a.duration for r in keep):
        raise ValueError(f"--resolve: the stored study's roads are not {a.duration:g} s long")
    bad = [r["road"]["seed"] for r in keep if not r["success"]]
    if bad:
        raise ValueError(f"--resolve: the stored rows of seeds {bad} did not converge everywhere; solve them too")
    return keep


def solve(job: tuple) -> dict:
    """One road's bound (a job of the pool): the row the JSON stores, and the lines to print."""
    params_name, duration, seed, settings, design_name = job
    params = named(params_name)
    road = iso8608("C", speed=60 / 3.6, duration=duration, seed=seed)
    t0 = time.perf_counter()
    b = bound(params, road, settings=settings, at_design=design_name)
    at = b.info.get("design_ratios")
    lines = [] if at is None else [f"seed {seed}: {design_name} " + "  ".join(f"{k} {v:.4f}" for k, v in at.items())]
    lines += [f"seed {seed}: {b.status} after {b.iterations} iterations, {b.solve_s:.0f} s solve, "
              f"{time.perf_counter() - t0:.0f} s in all",
              "  NLP    " + "  ".join(f"{k} {b.ratios[k]:.4f}" for k in RATIO_KEYS),
              "  replay " + "  ".join(f"{k} {b.replay_ratios[k]:.4f}" for k in RATIO_KEYS)]
    j = b.to_json()
    row = {"road": {"road_class": "C", "speed_kmh": 60.0, "duration": duration, "seed": seed},
           **{k: j[k] for k in ("ratios", "replay_ratios", "status", "iterations", "solve_s", "limits")},
           **({"windows": j["windows"], "window_statuses": j["window_statuses"]} if "windows" in j else {}),
           "success": b.success, **({"design_ratios": at} if at is not None else {})}
    return {"row": row, "lines": lines}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="upgraded", choices=tuple(SETS))
    ap.add_argument("--duration", type=float, default=1.0, help="road length [s] (default 1)")
    ap.add_argument("--seeds", default="1,2,3", help="road seeds (default 1,2,3)")
    ap.add_argument("--transcription", default="shooting", choices=("shooting", "collocation"))
    ap.add_argument("--window", type=float, default=None, help="solve in windows of W s (default: one NLP)")
    ap.add_argument("--commit", type=float, default=None, help="seconds each window keeps (default W/2)")
    ap.add_argument("--at-design", default=None, metavar="NAME",
                    help="the bound at this catalogue design's own travel and tyre load on each road")
    ap.add_argument("--jobs", type=int, default=1, help="roads solved at once (default 1)")
    ap.add_argument("--out", default=str(BOUND_DATA), help="the JSON to update (default hasctl/data/bounds.json)")
    ap.add_argument("--max-iter", type=int, default=None, help="ipopt's iteration limit per NLP")
    ap.add_argument("--resolve", action="store_true",
                    help="solve only --seeds again, keeping the stored study's converged rows (a higher --max-iter)")
    a = ap.parse_args(argv)
    if a.max_iter is not None and a.max_iter < 1:
        ap.error(f"--max-iter {a.max_iter} must be at least 1")
    if a.at_design is not None:
        from hasctl.studies.bound import check_at_design

        try:
            check_at_design(a.at_design, named(a.params), option="--at-design")
        except ValueError as exc:
            ap.error(str(exc))
    if a.jobs < 1:
        ap.error(f"--jobs {a.jobs} must be at least 1")
    seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    settings = BoundSettings(transcription=a.transcription, window=a.window, commit=a.commit,
                             **({} if a.at_design is None else {"warm_start": a.at_design}),
                             **({} if a.max_iter is None else {"max_iter": a.max_iter}))
    out = Path(a.out)
    data = json.loads(out.read_text()) if out.is_file() else {}
    keep = []
    if a.resolve:
        try:
            keep = _kept_rows(data, a, settings, seeds)
        except ValueError as exc:
            ap.error(str(exc))
    jobs = [(a.params, a.duration, seed, settings, a.at_design) for seed in seeds]
    if a.jobs > 1:
        import multiprocessing

        with multiprocessing.get_context("spawn").Pool(min(a.jobs, len(jobs))) as pool:
            done = pool.map(solve, jobs)
    else:
        done = list(map(solve, jobs))
    for d in done:
        print("\n".join(d["lines"]), flush=True)
    rows = sorted([d["row"] for d in done] + keep, key=lambda r: r["road"]["seed"])
    data = json.loads(out.read_text()) if out.is_file() else {}       # again: another run may have written it
    commit = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True,
                            check=False).stdout.strip()
    stamp = {"generated_by": "tools/bound_study.py", "date": datetime.date.today().isoformat(), "commit": commit}
    study = {"settings": _settings(settings, a.at_design), "bounds": rows}
    entry = data.setdefault("sets", {}).setdefault(a.params, {})
    if a.at_design is None:
        data.update(stamp)
        entry.update(study)
    else:
        entry.setdefault("at_design", {})[a.at_design] = {**stamp, **study}
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
