"""The hardware behind the ``low-power`` set: python tools/size_study.py [--quick] [--workers N] [--runs A,B]

Two sizing runs of the catalogue's LQR (:func:`hasctl.studies.sizing.size`, what ``hasctl size`` runs), each
candidate's weights chosen again for its car on class C and the ``iso-comfort`` limits checked on the
nonlinear plant, the objective the pump's mean shaft power on the ISO road:

* the ``upgraded`` car's fixed pump with relief, over piston bore, supply (relief) pressure and pump
  displacement;
* the same car with a pressure-compensated pump (:mod:`hasctl.model.supply`), over bore and supply
  (compensator) pressure.

Writes ``hasctl/data/sizing.json`` (every candidate's row, each run's smallest candidate and its Pareto
front), which ``tools/make_results.py`` turns into the results' power section, and each run's
``size.html`` under ``sizing/``.  The pressure-compensated run's smallest candidate is
``hasctl.parameters.low_power()``.  About 15 minutes on two cores; ``--quick``: two candidates per run.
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

from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl import size  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "hasctl" / "data" / "sizing.json"
#: the runs: name -> (supply, the ranges: variable -> (lo, hi, points))
RUNS = {
    "fixed-pump": ("fixed-pump", {"piston_diameter": (0.025, 0.05, 3), "supply_pressure": (2.5e6, 10.3425e6, 3),
                                  "pump_displacement": (1.9019e-6, 7.6076e-6, 3)}),
    "pressure-compensated": ("pressure-compensated", {"piston_diameter": (0.01, 0.045, 7),
                                                      "supply_pressure": (1.5e6, 8e6, 6)}),
}
SCREEN = 8


def _values(lo, hi, n):
    import numpy as np

    return [float(v) for v in np.geomspace(lo, hi, n)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two candidates per run, written to --out only")
    ap.add_argument("--workers", type=int, default=None, help="local processes (default: one per CPU)")
    ap.add_argument("--out", default=str(OUT), help="the JSON to write (default hasctl/data/sizing.json)")
    ap.add_argument("--runs", default=",".join(RUNS), help="the runs to make (default all: " + ", ".join(RUNS)
                    + "); the others already in --out are kept")
    a = ap.parse_args(argv)
    chosen = [r.strip() for r in a.runs.split(",") if r.strip()]
    if not chosen or any(r not in RUNS for r in chosen):
        ap.error(f"--runs: {a.runs!r}; runs: {', '.join(RUNS)}")
    old = json.loads(Path(a.out).read_text()) if Path(a.out).is_file() else {}
    runs = {k: v for k, v in old.get("runs", {}).items() if k not in chosen}
    for name in chosen:
        supply, ranges = RUNS[name]
        vary = {k: _values(*v)[:2 if a.quick else None] for k, v in ranges.items()}
        if a.quick:
            vary = dict(list(vary.items())[:1])
        t0 = time.perf_counter()
        res = size("lqr", vary=vary, params=upgraded(), supply=supply, limits="iso-comfort", objective="pump-power",
                   screen=SCREEN, out=ROOT / "sizing" / name, workers=a.workers)
        b = res["best"]
        print(f"{name}: {len(res['rows'])} candidates in {time.perf_counter() - t0:.0f} s, "
              f"{sum(r['meets'] == 'True' for r in res['rows'])} meet iso-comfort; smallest pump power: "
              + (f"candidate {b['case']} " + ", ".join(f"{k}={float(b[k]):.4g}" for k in vary)
                 + f": {float(b['pump_power_mean']) / 1e3:.2f} kW, body acc x{float(b['body_acc_rms']):.3f}"
                 if b else "none meets the limits"), flush=True)
        runs[name] = {"supply": supply, "vary": vary, "rows": [{k: v for k, v in r.items() if k != "trace"}
                                                               for r in res["rows"]],
                      "best": b and b["case"], "pareto_power": [r["case"] for r in res["pareto_power"]],
                      "report": str(Path(res["report"]).relative_to(ROOT))}
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            check=False, cwd=ROOT).stdout.strip()
    runs = {k: runs[k] for k in RUNS if k in runs}
    data = {"generated_by": "tools/size_study.py", "date": datetime.date.today().isoformat(), "commit": commit,
            "design": "lqr", "base": "upgraded", "limits": ["iso-comfort"], "objective": "pump-power",
            "screen": SCREEN, "runs": runs}
    Path(a.out).write_text(json.dumps(data, indent=1))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
