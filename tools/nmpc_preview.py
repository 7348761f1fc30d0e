"""Linear against nonlinear MPC with road preview: python tools/nmpc_preview.py [--duration S]
(about 10 minutes, most of it the ipopt runs; --duration 1: about 3)

Upgraded set, the catalogue's LQR weights, ISO 8608 class C at 60 km/h, 4 s, seed 7, ratios to the
passive car: the linear MPC with 0.1 s of preview at 5 ms (the same horizon as the NMPC), the NMPC with
and without preview, each NMPC with one real-time iteration per move (the default) and with ipopt to
convergence.
"""

import argparse
import time
import warnings

warnings.filterwarnings("ignore")

import hasctl  # noqa: E402
from hasctl import evaluate, registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.studies.evaluate import passive_run  # noqa: E402
from hasctl.synthesis.nonlinear_mpc import NMPCSettings  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=4.0, help="road length [s]")
    a = ap.parse_args(argv)
    params = upgraded()
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=a.duration, seed=7)
    pas = passive_run(params, road)
    w = {k: registry.design("lqr", params).details[k] for k in ("limits", "command_limit")}
    syn = hasctl.synthesis
    cases = [("mpc, 0.1 s preview at 5 ms (the NMPC's horizon)", syn.mpc(params, **w, ts=5e-3, preview=0.1))]
    for solver in ("rti", "ipopt"):
        s = NMPCSettings(solver=solver)
        cases += [(f"nmpc ({solver}), 0.1 s preview", syn.nmpc(params, **w, preview=True, settings=s)),
                  (f"nmpc ({solver}), no preview", syn.nmpc(params, **w, settings=s))]
    for name, d in cases:
        t = time.time()
        r = evaluate(d, road, passive=pas).ratios
        ratios = {k: round(r[k], 3) for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")}
        print(f"{name:50s} {ratios} fallbacks {d.controller.info['fallbacks']} ({time.time() - t:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
