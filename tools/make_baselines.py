"""Write the closed-loop regression baselines: python tools/make_baselines.py [--designs A,B]

Runs every active catalogue design on the named parameter sets and the regression scenarios
(:func:`hasctl.evaluate` of :func:`hasctl.registry.design`), and stores the achieved metrics in
tests/regression/baselines.json with this script's name, the date and the commit.  A design the catalogue
holds no weights for on a set (``registry.WeightsMissing``, e.g. hinf-ls outside ``upgraded``) is skipped.
tests/regression/test_baselines.py fails when a metric moves by more than the tolerance (2 %) either way:
worse is a regression, much better usually means the road no longer reaches the plant.  Rerun this script
(and commit the JSON) when a design is changed on purpose; ``--designs`` reruns only those designs and keeps
the other designs' baselines.
"""

import argparse
import datetime
import json
import subprocess
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import evaluate, registry
from hasctl.model.parameters import named

SCRIPT = "tools/make_baselines.py"
OUT = Path(__file__).resolve().parents[1] / "tests" / "regression" / "baselines.json"
DESIGNS = ("valve-closed", "skyhook", "lqr", "lqr-scheduled", "lqg", "hinf-ls", "ideal-lqr", "mpc", "mpc-preview", "nmpc",
           "nmpc-scheduled", "nmpc-preview")
SETS = ("thesis", "upgraded", "large-accumulator")
SCENARIOS = ("iso-c-60-short", "bump5")
KEYS = ("body_acc_rms", "body_acc_peak", "susp_travel_rms", "susp_travel_peak", "tyre_load_rms_rel")
TOLERANCE = 0.02


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", default=",".join(DESIGNS), help="designs to rerun, comma-separated (default all)")
    args = ap.parse_args(argv)
    chosen = [d.strip() for d in args.designs.split(",") if d.strip()]
    bad = [d for d in chosen if d not in DESIGNS]
    if bad or not chosen:
        ap.error(f"--designs: {', '.join(bad) or repr(args.designs)} not among {', '.join(DESIGNS)}")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            check=False).stdout.strip()
    kept = [r for r in json.loads(OUT.read_text())["runs"] if r["design"] not in chosen] if OUT.exists() else []
    runs = []
    for d in DESIGNS:
        if d not in chosen:
            runs += [r for r in kept if r["design"] == d]
            continue
        for s in SETS:
            if (d == "ideal-lqr" and s != "thesis") or ("mpc" in d and s == "thesis"):
                continue
            try:
                design = registry.design(d, named(s))
            except registry.WeightsMissing as exc:
                print(f"{d} {s}: skipped ({str(exc).split(';')[0]})", flush=True)
                continue
            for sc in SCENARIOS:
                ev = evaluate(design, sc)
                runs.append({"design": d, "params": s, "scenario": sc,
                             "metrics": {k: ev.metrics[k] for k in KEYS}})
                print(d, s, sc, {k: round(v, 5) for k, v in runs[-1]["metrics"].items()}, flush=True)
    OUT.write_text(json.dumps({"generated_by": SCRIPT, "date": datetime.date.today().isoformat(),
                               "commit": commit, "tolerance": TOLERANCE, "runs": runs}, indent=1))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
