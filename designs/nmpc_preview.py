"""Linear against nonlinear MPC with road preview: python designs/nmpc_preview.py  (about 2 minutes)

Upgraded set, the LQR weights, ISO 8608 class C at 60 km/h, 4 s, seed 7, ratios to the passive car:
the linear MPC with 0.1 s of preview at 5 ms (the same horizon as the NMPC), the NMPC with and
without preview, each NMPC with one real-time iteration per move (the default) and with ipopt to
convergence.
"""

import time
import warnings

warnings.filterwarnings("ignore")

from hasctl import registry  # noqa: E402
from hasctl.closedloop import simulate  # noqa: E402
from hasctl.parameters import upgraded  # noqa: E402
from hasctl.roads import iso8608  # noqa: E402
from hasctl.synthesis.mpc import LinearMPC  # noqa: E402
from hasctl.synthesis.nmpc import NMPCSettings, NonlinearMPC  # noqa: E402


def main():
    params = upgraded()
    plant, pas = registry.plant("lqr", params), registry.plant("passive", params)
    road = iso8608("C", speed=60 / 3.6, duration=4.0, seed=7)
    p0 = simulate(pas, None, road).metrics
    c = registry.choices()["sets"]["upgraded"]["lqr"]
    kw = dict(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    cases = [("mpc, 0.1 s preview at 5 ms (the NMPC's horizon)", LinearMPC(**kw, preview=True))]
    for solver in ("rti", "ipopt"):
        s = NMPCSettings(solver=solver)
        cases += [(f"nmpc ({solver}), 0.1 s preview", NonlinearMPC(**kw, preview=True, settings=s)),
                  (f"nmpc ({solver}), no preview", NonlinearMPC(**kw, settings=s))]
    for name, K in cases:
        t = time.time()
        r = simulate(plant, K, road)
        ratios = {k: round(r.metrics[k] / p0[k], 3) for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")}
        print(f"{name:50s} {ratios} fallbacks {K.info['fallbacks']} ({time.time() - t:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
