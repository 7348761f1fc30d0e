"""The faults of hasctl.model.faults on the catalogue's valve designs:
python tools/fault_study.py [--designs lqr,lqg,...] [--duration S]   (about 2 min)

Upgraded parameter set, ISO 8608 class C at 60 km/h, 8 s, seed 3; the fault at 2 s
(:func:`hasctl.studies.faults.fault_study`).  For each design and fault: when and why the supervisor
tripped (latency after the fault), the whole-run body acceleration against the passive car on the same
road (the target: at most 1.2, no travel stop) and against the healthy run of the same design, and over
the last 3 s the body acceleration and travel against the passive car (once the fail-safe valve has
floated the cylinder the car rides on its spring and damper: ratios near 1).
"""

import argparse
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.studies.faults import fault_study  # noqa: E402

DESIGNS = "skyhook,lqr,lqg,hinf-ls,mpc,mpc-preview,nmpc"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", default=DESIGNS, help=f"catalogue names or script:function (default {DESIGNS})")
    ap.add_argument("--duration", type=float, default=8.0, help="road length [s] (the last 3 s are the tail)")
    a = ap.parse_args(argv)
    study = fault_study(registry.load(a.designs, upgraded()), duration=a.duration)
    print(f"{'design':11s} {'fault':17s} {'latency [ms]':>12s} {'cause':34s} {'acc/passive':>11s} {'stop':>4s} "
          f"{'acc/healthy':>11s} {'acc/passive (last 3 s)':>22s} {'trav/passive':>12s}")
    for r in study["rows"]:
        lat = f"{1e3 * r['trip_latency']:.0f}" if r["trip_latency"] is not None else "-"
        print(f"{r['design']:11s} {r['fault']:17s} {lat:>12s} {(r['trip_cause'] or '-')[:34]:34s} "
              f"{r['acc_vs_passive']:11.3f} {'yes' if r['travel_stop'] else 'no':>4s} {r['acc_vs_healthy']:11.3f} "
              f"{r['acc_vs_passive_tail']:22.3f} {r['travel_vs_passive_tail']:12.3f}", flush=True)
    bad = [r for r in study["rows"] if not r["meets_target"]]
    print(f"{len(study['rows']) - len(bad)} of {len(study['rows'])} runs meet the target (<= 1.2 x passive, no travel "
          f"stop)" + ("; missed: " + ", ".join(f"{r['design']} {r['fault']}" for r in bad) if bad else ""))

if __name__ == "__main__":
    main()
