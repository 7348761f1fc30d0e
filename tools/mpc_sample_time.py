"""Why the linear MPCs move every 2 ms: python tools/mpc_sample_time.py [--quick]   (about 4 minutes)

``mpc`` and ``mpc-preview`` (upgraded set, the catalogue's LQR weights, horizon 20; the preview keeps
0.5 s in all, the rest of it in the terminal cost) at move intervals of 5, 2 and 1 ms on the nonlinear
plant, and ``mpc-preview`` at 2 ms with 50 moves (a 0.1 s constrained prediction, as at 5 ms).
Printed per case: ratios to passive on ISO 8608 class C at 60 km/h (``iso-c-60-short``: 10 s, seed 7,
not the acceptance road), the peak on Alleyne's 5 cm bump, the peak travel on the 8 cm bump at 30 km/h
(the travel budget of ``mpc`` holds it to about 42 mm), the median QP solve and the closed loop's
real-time factor with the plant.  ``--quick``: the first case only.
"""

import argparse
import time
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl import evaluate, registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.studies.evaluate import passive_run, scenario_road  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only mpc at 5 ms")
    a = ap.parse_args(argv)
    params = upgraded()
    weights = {k: registry.design("mpc", params).details[k] for k in ("limits", "command_limit")}
    roads = {s: scenario_road(s) for s in ("iso-c-60-short", "bump5", "bump8-30")}
    pas = {s: passive_run(params, r) for s, r in roads.items()}
    cases = [(p, ts, 20) for p in (0.0, 0.5) for ts in (5e-3, 2e-3, 1e-3)] + [(0.5, 2e-3, 50)]
    for preview, ts, horizon in cases[:1] if a.quick else cases:
        name = "mpc-preview" if preview else "mpc"
        d = hasctl.synthesis.mpc(params, **weights, ts=ts, horizon=horizon, preview=preview, name=name)
        t0 = time.perf_counter()
        iso = evaluate(d, roads["iso-c-60-short"], passive=pas["iso-c-60-short"]).ratios
        rt = roads["iso-c-60-short"].duration / (time.perf_counter() - t0)
        solve = 1e3 * np.median(d.controller.info["solve_times"])
        b5 = evaluate(d, roads["bump5"], passive=pas["bump5"])
        b8 = evaluate(d, roads["bump8-30"], passive=pas["bump8-30"])
        print(f"{name:11s} every {ts * 1e3:g} ms, {horizon} moves | ISO C 10 s: acc x{iso['body_acc_rms']:.3f} travel "
              f"x{iso['susp_travel_rms']:.3f} tyre x{iso['tyre_load_rms_rel']:.3f} | bump5 peak "
              f"x{b5.ratios['body_acc_peak']:.3f} | bump8 travel {1e3 * b8.metrics['susp_travel_peak']:.1f} mm | "
              f"solve {solve:.2f} ms, {rt:.2f}x real time", flush=True)


if __name__ == "__main__":
    main()
