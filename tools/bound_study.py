"""The physical limit of a parameter set's hardware over several roads: python tools/bound_study.py
[--params SET] [--duration T] [--seeds 1,2,3] [--transcription shooting|collocation] [--window W [--commit C]]

For each seed, :func:`hasctl.studies.bound.bound` on ISO 8608 class C at 60 km/h (the whole road known,
the acceptance limits, the designs' slew) and its replay through the reference simulation; writes
``hasctl/data/bounds.json``, which the report reads (the bound's row and each design's efficiency: the
bound's body-acceleration ratio over the design's, on the same roads).  Prints each solve's status,
iterations, time, and the NLP's and the replay's ratios.
"""

import argparse
import datetime
import json
import subprocess
import sys
import time
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl.model.parameters import SETS, named  # noqa: E402
from hasctl.model.roads import iso8608  # noqa: E402
from hasctl.studies.bound import BOUND_DATA, RATIO_KEYS, BoundSettings, bound  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="upgraded", choices=tuple(SETS))
    ap.add_argument("--duration", type=float, default=1.0, help="road length [s] (default 1)")
    ap.add_argument("--seeds", default="1,2,3", help="road seeds (default 1,2,3)")
    ap.add_argument("--transcription", default="shooting", choices=("shooting", "collocation"))
    ap.add_argument("--window", type=float, default=None, help="solve in windows of W s (default: one NLP)")
    ap.add_argument("--commit", type=float, default=None, help="seconds each window keeps (default W/2)")
    ap.add_argument("--out", default=str(BOUND_DATA), help="the JSON to update (default hasctl/data/bounds.json)")
    a = ap.parse_args(argv)
    seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    params = named(a.params)
    settings = BoundSettings(transcription=a.transcription, window=a.window, commit=a.commit)
    rows = []
    for seed in seeds:
        road = iso8608("C", speed=60 / 3.6, duration=a.duration, seed=seed)
        t0 = time.perf_counter()
        b = bound(params, road, settings=settings)
        print(f"seed {seed}: {b.status} after {b.iterations} iterations, {b.solve_s:.0f} s solve, "
              f"{time.perf_counter() - t0:.0f} s in all", flush=True)
        print("  NLP    " + "  ".join(f"{k} {b.ratios[k]:.4f}" for k in RATIO_KEYS))
        print("  replay " + "  ".join(f"{k} {b.replay_ratios[k]:.4f}" for k in RATIO_KEYS), flush=True)
        j = b.to_json()
        rows.append({"road": {"road_class": "C", "speed_kmh": 60.0, "duration": a.duration, "seed": seed},
                     **{k: j[k] for k in ("ratios", "replay_ratios", "status", "iterations", "solve_s", "limits")},
                     **({"windows": j["windows"], "window_statuses": j["window_statuses"]} if "windows" in j else {}),
                     "success": b.success})
    from pathlib import Path

    out = Path(a.out)
    data = json.loads(out.read_text()) if out.is_file() else {}
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=False).stdout.strip()
    data.update({"generated_by": "tools/bound_study.py", "date": datetime.date.today().isoformat(), "commit": commit})
    data.setdefault("sets", {})[a.params] = {
        "settings": {k: getattr(settings, k) for k in ("transcription", "substeps", "degree", "subintervals", "slew",
                                                      "tol", "max_iter", "warm_start", "stop_margin", "window",
                                                      "commit")},
        "bounds": rows}
    out.write_text(json.dumps(data, indent=1))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
