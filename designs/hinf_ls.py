"""Choose the hinf-ls weights: python designs/hinf_ls.py   (about 5 minutes; writes hasctl/data/hinf_ls.json)

Grid over the inner LQR's Bryson limits (travel, tyre load) and the outer loop's accelerometer weight
(gain k_acc, band-pass f_low..f_high); each candidate is built by hasctl.synthesis.hinfls.hinf_ls and
screened on the nonlinear plant (upgraded set) on a 30 s ISO 8608 class C road at 60 km/h, seed 11
(not the acceptance road, seed 2):

* feasible: eps >= 0.25, body acc <= 0.85, travel <= 0.97, tyre <= 1.17 x passive, and robust: with
  sprung mass +-30 % and bulk modulus / 2 every ratio (body acc, dynamic travel, tyre load, each to
  the equally perturbed passive car) within 9.5 % of its nominal (the LQR's worst is 10.7 %: the
  dynamic travel of the 30 % lighter car);
* chosen: the feasible candidate with the lowest peak body acceleration on Alleyne's 5 cm bump (the
  dynamic outer loop's contribution; issue 5's bump criterion), ties to the lowest ISO body acc.

Prints every candidate; the registry's ``hinf-ls`` reads the choice.
"""

import datetime
import itertools
import json
import subprocess
import time
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl.closedloop import simulate  # noqa: E402
from hasctl.evaluation import ROBUSTNESS_CASES, scenario_road  # noqa: E402
from hasctl.parameters import named  # noqa: E402
from hasctl.plant import HydraulicSuspension, PassiveSuspension  # noqa: E402
from hasctl.synthesis.hinfls import HinfLSSettings, hinf_ls  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "hasctl" / "data" / "hinf_ls.json"
GRID = {"susp_travel": (0.0178, 0.0316), "tyre_force_dyn": (1778.0, 3162.0),
        "k_acc": (0.05, 0.1, 0.2), "band": ((0.5, 8.0), (2.0, 5.0)), "k_travel": (0.0, 3e-3, 1e-2)}
F_TRAVEL = 0.3


def _ratios(res, pas):
    import numpy as np

    return {"body_acc_rms": res.metrics["body_acc_rms"] / pas.metrics["body_acc_rms"],
            "susp_travel_rms": res.metrics["susp_travel_rms"] / pas.metrics["susp_travel_rms"],
            "susp_travel_dyn": float(np.std(res.output("susp_travel")) / np.std(pas.output("susp_travel"))),
            "tyre_load_rms_rel": res.metrics["tyre_load_rms_rel"] / pas.metrics["tyre_load_rms_rel"]}


def main():
    import dataclasses

    t0 = time.time()
    params = named("upgraded")
    from hasctl.roads import iso8608

    road, bump = iso8608("C", speed=60 / 3.6, duration=30.0, seed=11), scenario_road("bump5")
    cars = {}
    for case, mult in ROBUSTNESS_CASES.items():
        p = dataclasses.replace(params, **{k: getattr(params, k) * m for k, m in mult.items()}) if mult else params
        cars[case] = (HydraulicSuspension(p), simulate(PassiveSuspension(p), None, road))
    pas_bump = simulate(PassiveSuspension(params), None, bump).metrics["body_acc_peak"]
    rows = []
    for tl, fl, ka, (f1, f2), kt in itertools.product(*GRID.values()):
        s = HinfLSSettings(inner_limits={"body_acc": 1.0, "susp_travel": tl, "tyre_force_dyn": fl}, k_acc=ka,
                           f_low=f1, f_high=f2, k_travel=kt, f_travel=F_TRAVEL)
        try:
            ctrl = hinf_ls(cars["nominal"][0], dt=1e-3, settings=s)
            rob = {case: _ratios(simulate(plant, ctrl, road), pas) for case, (plant, pas) in cars.items()}
            peak = simulate(cars["nominal"][0], ctrl, bump).metrics["body_acc_peak"] / pas_bump
        except Exception as exc:     # a candidate that fails is recorded, not fatal
            print(f"{tl} {fl} {ka} {f1} {f2} {kt}: failed: {exc}")
            continue
        nom = rob["nominal"]
        spread = max(abs(v[k] / nom[k] - 1) for v in rob.values()
                     for k in ("body_acc_rms", "susp_travel_dyn", "tyre_load_rms_rel"))
        ok = (ctrl.info["eps"] >= 0.25 and nom["body_acc_rms"] <= 0.85 and nom["susp_travel_rms"] <= 0.97
              and nom["tyre_load_rms_rel"] <= 1.17 and spread <= 0.095)
        row = {"settings": {"inner_limits": s.inner_limits, "k_acc": ka, "f_low": f1, "f_high": f2, "k_travel": kt,
                            "f_travel": F_TRAVEL},
               "eps": ctrl.info["eps"], "nominal": nom, "robust_spread": spread, "bump_peak": peak, "feasible": ok}
        rows.append(row)
        print(f"travel {tl} tyre {fl:6.0f} k_acc {ka:4.2f} band {f1}-{f2} Hz k_travel {kt:g}: eps {ctrl.info['eps']:.3f} acc "
              f"{nom['body_acc_rms']:.3f} travel {nom['susp_travel_rms']:.3f} tyre {nom['tyre_load_rms_rel']:.3f} "
              f"spread {100 * spread:4.1f} % bump {peak:.3f} {'FEASIBLE' if ok else ''}", flush=True)
    feasible = [r for r in rows if r["feasible"]]
    if not feasible:
        raise SystemExit("no feasible hinf-ls candidate: nothing written")
    choice = min(feasible, key=lambda r: (round(r["bump_peak"], 3), r["nominal"]["body_acc_rms"]))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    OUT.write_text(json.dumps({"generated_by": "designs/hinf_ls.py", "date": datetime.date.today().isoformat(),
                               "commit": commit, "grid": GRID, "choice": choice, "candidates": rows}, indent=1))
    print(f"chosen: {choice['settings']} eps {choice['eps']:.3f} bump {choice['bump_peak']:.3f}; "
          f"{len(feasible)} of {len(rows)} feasible; wrote {OUT} in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
