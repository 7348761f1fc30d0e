"""How far the preview MPC's weights move it on class C: python tools/preview_weights.py   (about 2 minutes)

Runs ``mpc-preview`` (:func:`hasctl.registry.with_weights`) with each Bryson weight set of a 3 x 3 x 3 grid
(travel 0.0316-0.316 m, tyre load 3162-31623 N, command limit 1-10) on ISO 8608 class C at 60 km/h (20 s,
seed 1) and prints its body acceleration, travel and tyre load against the passive car.  It shows that
the design's comfort on class C stops near 0.55 x passive whatever the weights, well inside the travel
limit, while the physical limit of the same hardware (``hasctl bound``) is near 0.37: the preview MPC is
limited by its linear prediction model, not by the limits.
"""

import itertools
import sys
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.registry import with_weights  # noqa: E402
from hasctl.studies.grid import RoadGrid, evaluate_grid  # noqa: E402


def main() -> int:
    grid = RoadGrid(classes=("C",), speeds_kmh=(60,), duration=20.0, seed=1, bump=False)
    print(f"{'travel [m]':>10s} {'tyre [N]':>9s} {'u_max':>6s} | body acc  travel  tyre load (x passive)")
    for tr, ty, cl in itertools.product((0.0316, 0.1, 0.316), (3162.3, 10000.0, 31623.0), (1.0, 3.16, 10.0)):
        d = with_weights("mpc-preview", upgraded(), limits={"body_acc": 1.0, "susp_travel": tr, "tyre_force_dyn": ty},
                         command_limit=cl)
        r = evaluate_grid(d, grid).table()[0]
        print(f"{tr:10.4g} {ty:9.5g} {cl:6.3g} | {r['body_acc_rms']:8.3f} {r['susp_travel_rms']:7.3f} "
              f"{r['tyre_load_rms_rel']:10.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
