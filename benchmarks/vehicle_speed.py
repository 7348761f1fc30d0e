"""The full vehicle's closed loop against real time: python benchmarks/vehicle_speed.py [--repeats N]

Each design of the full-vehicle catalogue (``--designs``; saloon set, shared supply) runs on the nonlinear full vehicle
(52 states) over the two-track ISO 8608 class C road at 60 km/h for 20 s, after one warm-up run (the
compiled step and the fused loop's chunks are built once per car); printed: the median wall time of
``--repeats`` runs (default 5) and the real-time factor (simulated time over wall time), side by side with
the quarter car's catalogue LQR on the same road's left track (12 states), and the ratio of the two costs.
"""

import argparse
import statistics
import time
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl.model.roads import two_track  # noqa: E402
from hasctl.registry import VEHICLE_CATALOGUE, design, vehicle_design  # noqa: E402


def timed(plant, controller, road, repeats):
    hasctl.simulate(plant, controller, road)          # warm-up: compile, build the loop
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        hasctl.simulate(plant, controller, road)
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--designs", default=",".join(VEHICLE_CATALOGUE),
                    help="full-vehicle designs, comma-separated (default: the whole catalogue)")
    args = ap.parse_args(argv)
    names = [n.strip() for n in args.designs.split(",") if n.strip()]
    unknown = [n for n in names if n not in VEHICLE_CATALOGUE]
    if unknown:
        ap.error(f"unknown full-vehicle design(s) {', '.join(unknown)}; designs: {', '.join(VEHICLE_CATALOGUE)}")
    v = hasctl.parameters.saloon()
    road = two_track("C", speed=60 / 3.6, duration=args.duration, seed=2, track=v.track_front, wheelbase=v.wheelbase)
    q = design("lqr", v.corner)
    wall_q = timed(q.build_plant(), q.controller, road.track("fl"), args.repeats)
    print(f"{'design':36s} {'states':>6s} {'wall [s]':>9s} {'x real time':>12s} {'/ quarter LQR':>14s}")
    print(f"{'quarter car lqr':36s} {12:6d} {wall_q:9.3f} {args.duration / wall_q:12.1f} {1.0:14.2f}")
    for name in names:
        d = vehicle_design(name, v)
        plant = d.build_plant()
        wall = timed(plant, d.controller, road, args.repeats)
        print(f"{'full vehicle ' + name:36s} {len(plant.state_names):6d} {wall:9.3f} {args.duration / wall:12.1f} "
              f"{wall / wall_q:14.2f}")


if __name__ == "__main__":
    main()
