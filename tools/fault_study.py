"""The faults of hasctl.model.faults on the catalogue's valve designs:
python tools/fault_study.py [--designs lqr,lqg,...] [--duration S]   (about 40 s)

Upgraded parameter set, ISO 8608 class C at 60 km/h, 8 s, seed 3; the fault at 2 s
(:func:`hasctl.studies.faults.fault_study`).  For each design and fault: when the supply monitor tripped,
the whole-run body-acceleration and travel RMS against the healthy run of the same design (degradation),
and over the last 3 s the body acceleration and travel against the passive car on the same road (after a
supply fault the car should ride on its spring and damper: ratios near 1), and the warnings the user sees.
"""

import argparse
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.studies.faults import fault_study  # noqa: E402

DESIGNS = "lqr,lqg,skyhook,hinf-ls,mpc"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", default=DESIGNS, help=f"catalogue names or script:function (default {DESIGNS})")
    ap.add_argument("--duration", type=float, default=8.0, help="road length [s] (the last 3 s are the tail)")
    a = ap.parse_args(argv)
    study = fault_study(registry.load(a.designs, upgraded()), duration=a.duration)
    print(f"{'design':8s} {'fault':17s} {'trip [s]':>8s} {'acc/healthy':>11s} {'trav/healthy':>12s} "
          f"{'acc/passive (last 3 s)':>22s} {'trav/passive':>12s}  first warnings")
    for r in study["rows"]:
        trip = f"{r['tripped_at']:.3f}" if r["tripped_at"] is not None else "-"
        print(f"{r['design']:8s} {r['fault']:17s} {trip:>8s} {r['acc_vs_healthy']:11.3f} {r['travel_vs_healthy']:12.3f} "
              f"{r['acc_vs_passive_tail']:22.3f} {r['travel_vs_passive_tail']:12.3f}  "
              f"{'; '.join(w[:60] for w in r['warnings'][:2])}", flush=True)


if __name__ == "__main__":
    main()
