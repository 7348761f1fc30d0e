"""Choose the catalogue's hinf-ls weights: python tools/hinf_ls.py [--params SET] [--out FILE] [--candidates N]

About 3 minutes for the 72 candidates (two cores, idle); writes ``hasctl/data/hinf_ls.json`` (``--out``
elsewhere; ``--candidates N`` screens only the first N, for a quick look: nothing is written unless a
candidate is feasible).  ``--params`` is the named set to choose them for (default ``upgraded``); the file
holds one choice, and the catalogue gives it to the set(s) listed under ``"sets"``.

Grid over the inner LQR's Bryson limits (travel, tyre load) and the outer loop's weights on the
accelerometer (gain k_acc, band-pass f_low..f_high) and the travel (k_travel); each candidate is a
:func:`hasctl.synthesis.hinf_ls` design, screened on the nonlinear plant on a 30 s ISO 8608 class C
road at 60 km/h, seed 11 (not the acceptance road, seed 2):

* feasible: eps >= 0.25; the ``ACCEPTANCE["hinf-ls"]`` ratios (body acc, dynamic travel, tyre load) with
  a screening margin (:data:`MARGIN`: the screening road is not the acceptance road); and robust: on the
  perturbed cars of :data:`hasctl.studies.robustness.ROBUSTNESS_CASES` (sprung mass +-30 %, bulk modulus
  / 2) every one of those ratios, each to the equally perturbed passive car, within 9.5 % of its nominal
  (the LQR's worst is 10.7 %: the dynamic travel of the 30 % lighter car);
* chosen: the feasible candidate with the lowest peak body acceleration on Alleyne's 5 cm bump (the
  dynamic outer loop's contribution; the ``bump`` criterion), ties to the lowest ISO body acc.

Prints every candidate; the catalogue's ``hinf-ls`` reads the choice.
"""

import argparse
import datetime
import itertools
import json
import subprocess
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl import ACCEPTANCE, evaluate  # noqa: E402
from hasctl.model.parameters import SETS, named  # noqa: E402
from hasctl.studies.evaluate import passive_run, scenario_road  # noqa: E402
from hasctl.studies.robustness import ROBUSTNESS_CASES, perturbed  # noqa: E402
from hasctl.synthesis.hinfls import HinfLSSettings  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "hasctl" / "data" / "hinf_ls.json"
GRID = {"susp_travel": (0.0178, 0.0316), "tyre_force_dyn": (1778.0, 3162.0),
        "k_acc": (0.05, 0.1, 0.2), "band": ((0.5, 8.0), (2.0, 5.0)), "k_travel": (0.0, 3e-3, 1e-2)}
F_TRAVEL = 0.3
EPS_MIN = 0.25
SPREAD_MAX = 0.095
#: screening margin below each ACCEPTANCE["hinf-ls"] bound (absolute, in ratio to passive)
MARGIN = {"body_acc_rms": 0.0, "susp_travel_dyn": 0.03, "tyre_load_rms_rel": 0.03}
KEYS = ("body_acc_rms", "susp_travel_rms", "susp_travel_dyn", "tyre_load_rms_rel")


def screen_limits() -> dict:
    """metric -> largest screened ratio: the hinf-ls criterion's bounds less :data:`MARGIN`."""
    return {lim.metric: lim.bound - MARGIN[lim.metric] for lim in ACCEPTANCE["hinf-ls"].limits}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="upgraded", choices=list(SETS), help="the named set to choose weights for")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--candidates", type=int, default=None, help="screen only the first N candidates")
    a = ap.parse_args(argv)
    t0 = time.time()
    params = named(a.params)
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=30.0, seed=11)
    bump = scenario_road("bump5")
    cars = {case: perturbed(params, mult) for case, mult in ROBUSTNESS_CASES.items()}
    passives = {case: passive_run(car, road) for case, car in cars.items()}
    pas_bump = passive_run(params, bump)
    limits = screen_limits()
    rows = []
    grid = list(itertools.product(*GRID.values()))[:a.candidates]
    for tl, fl, ka, (f1, f2), kt in grid:
        s = HinfLSSettings(inner_limits={"body_acc": 1.0, "susp_travel": tl, "tyre_force_dyn": fl}, k_acc=ka,
                           f_low=f1, f_high=f2, k_travel=kt, f_travel=F_TRAVEL)
        try:
            d = hasctl.synthesis.hinf_ls(params, settings=s, robustness=False)
            rob = {case: evaluate(d, road, params=car, passive=passives[case]).ratios for case, car in cars.items()}
            peak = evaluate(d, bump, passive=pas_bump).ratios["body_acc_peak"]
        except Exception as exc:     # a candidate that fails is recorded, not fatal
            print(f"{tl} {fl} {ka} {f1} {f2} {kt}: failed: {type(exc).__name__}: {exc}")
            continue
        nom = {k: rob["nominal"][k] for k in KEYS}
        spread = max(abs(v[k] / nom[k] - 1) for v in rob.values() for k in limits)
        eps = d.details["eps"]
        ok = eps >= EPS_MIN and all(nom[k] <= b for k, b in limits.items()) and spread <= SPREAD_MAX
        rows.append({"settings": {"inner_limits": s.inner_limits, "k_acc": ka, "f_low": f1, "f_high": f2,
                                  "k_travel": kt, "f_travel": F_TRAVEL},
                     "eps": eps, "nominal": nom, "robust_spread": spread, "bump_peak": peak, "feasible": ok})
        print(f"travel {tl} tyre {fl:6.0f} k_acc {ka:4.2f} band {f1}-{f2} Hz k_travel {kt:g}: eps {eps:.3f} acc "
              f"{nom['body_acc_rms']:.3f} dyn travel {nom['susp_travel_dyn']:.3f} tyre {nom['tyre_load_rms_rel']:.3f} "
              f"spread {100 * spread:4.1f} % bump {peak:.3f} {'FEASIBLE' if ok else ''}", flush=True)
    feasible = [r for r in rows if r["feasible"]]
    if not feasible:
        raise SystemExit(f"no feasible hinf-ls candidate among {len(rows)}: nothing written")
    choice = min(feasible, key=lambda r: (round(r["bump_peak"], 3), r["nominal"]["body_acc_rms"]))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    a.out.write_text(json.dumps({"generated_by": "tools/hinf_ls.py", "date": datetime.date.today().isoformat(),
                                 "commit": commit, "sets": [a.params], "grid": GRID, "choice": choice,
                                 "candidates": rows}, indent=1))
    print(f"chosen: {choice['settings']} eps {choice['eps']:.3f} bump {choice['bump_peak']:.3f}; "
          f"{len(feasible)} of {len(rows)} feasible; wrote {a.out} in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
