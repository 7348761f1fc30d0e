"""Why the linear MPCs move every 2 ms: python designs/mpc_sample_time.py   (about 2 minutes)

``mpc`` and ``mpc-preview`` (upgraded set, the LQR's weights, horizon 20; the preview keeps 0.5 s in
all, the rest of it in the terminal cost) at move intervals of 5, 2 and 1 ms on the nonlinear plant,
and ``mpc-preview`` at 2 ms with 50 moves (a 0.1 s constrained prediction, as at 5 ms).
Printed per case: ratios to passive on ISO 8608 class C at 60 km/h (10 s, seed 7: not the acceptance
road), the peak on Alleyne's 5 cm bump, the peak travel on the 8 cm bump at 30 km/h (issue 7: at most
42 mm for ``mpc``), the median QP solve and the closed loop's real-time factor with the plant.
"""

import time
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import registry  # noqa: E402
from hasctl.closedloop import simulate  # noqa: E402
from hasctl.evaluation import scenario_road  # noqa: E402
from hasctl.parameters import upgraded  # noqa: E402
from hasctl.synthesis.mpc import LinearMPC, MPCSettings  # noqa: E402


def main():
    params = upgraded()
    plant, passive = registry.plant("mpc", params), registry.plant("passive", params)
    c = registry.choices()["sets"]["upgraded"]["lqr"]
    roads = {s: scenario_road(s) for s in ("iso-c-60-short", "bump5", "bump8-30")}
    pas = {s: simulate(passive, None, r).metrics for s, r in roads.items()}
    cases = [(p, ts, 20) for p in (False, True) for ts in (5e-3, 2e-3, 1e-3)] + [(True, 2e-3, 50)]
    for preview, ts, horizon in cases:
        settings = MPCSettings(ts=ts, horizon=horizon, preview_tail=0.5 - horizon * ts if preview else 0.0)
        K = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                      settings=settings, preview=preview, name="mpc-preview" if preview else "mpc")
        t0 = time.perf_counter()
        iso = simulate(plant, K, roads["iso-c-60-short"]).metrics
        rt = roads["iso-c-60-short"].duration / (time.perf_counter() - t0)
        solve = 1e3 * np.median(K.info["solve_times"])
        b5 = simulate(plant, K, roads["bump5"]).metrics
        b8 = simulate(plant, K, roads["bump8-30"]).metrics
        p = pas["iso-c-60-short"]
        print(f"{K.name:11s} every {ts * 1e3:g} ms, {horizon} moves | ISO C 10 s: acc "
              f"x{iso['body_acc_rms'] / p['body_acc_rms']:.3f} travel "
              f"x{iso['susp_travel_rms'] / p['susp_travel_rms']:.3f} tyre "
              f"x{iso['tyre_load_rms_rel'] / p['tyre_load_rms_rel']:.3f} | bump5 peak "
              f"x{b5['body_acc_peak'] / pas['bump5']['body_acc_peak']:.3f} | bump8 travel "
              f"{1e3 * b8['susp_travel_peak']:.1f} mm | solve {solve:.2f} ms, {rt:.2f}x real time", flush=True)


if __name__ == "__main__":
    main()
