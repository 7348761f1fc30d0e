"""Write the closed-loop regression baselines: python designs/make_baselines.py

Runs every registered active design on the named parameter sets and the regression scenarios, and stores
the achieved metrics in tests/regression/baselines.json with this script's name, the date and the
commit.  tests/regression/test_baselines.py fails when a design gets more than 2 % worse.  Rerun this
script (and commit the JSON) when a design is improved on purpose.
"""

import datetime
import json
import subprocess
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl.evaluation import evaluate  # noqa: E402
from hasctl.parameters import named  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "tests" / "regression" / "baselines.json"
DESIGNS = ("valve-closed", "skyhook", "lqr", "lqg", "hinf-ls", "ideal-lqr", "mpc", "mpc-preview", "nmpc")
SETS = ("thesis", "upgraded", "large-accumulator")
SCENARIOS = ("iso-c-60-short", "bump5")
KEYS = ("body_acc_rms", "body_acc_peak", "susp_travel_rms", "susp_travel_peak", "tyre_load_rms_rel")


def main():
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    runs = []
    for d in DESIGNS:
        for s in SETS:
            if (d == "ideal-lqr" and s != "thesis") or ("mpc" in d and s == "thesis"):
                continue
            for sc in SCENARIOS:
                r = evaluate(d, named(s), sc)
                runs.append({"design": d, "params": s, "scenario": sc, "metrics": {k: r["metrics"][k] for k in KEYS}})
                print(d, s, sc, {k: round(v, 5) for k, v in runs[-1]["metrics"].items()}, flush=True)
    OUT.write_text(json.dumps({"generated_by": "designs/make_baselines.py", "date": datetime.date.today().isoformat(),
                               "commit": commit, "tolerance": 0.02, "runs": runs}, indent=1))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
