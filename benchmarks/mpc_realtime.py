"""Closed-loop speed of the MPC designs with the nonlinear plant: python benchmarks/mpc_realtime.py [--quick]

Every MPC design should simulate faster than real time including the plant.  For each catalogue MPC
design (upgraded set) this runs ISO 8608 class C at 60 km/h (10 s, seed 7) three times and prints the
median wall time, the real-time factor (simulated seconds per wall second; above 1 is faster than real
time), the move interval, the solves and the fallbacks.  Compiled parts (the plant step, the NMPC's
linearisation) come from the hasctl.jit cache once built.  ``--quick``: a 2 s road, one run each.
"""

import argparse
import statistics
import time
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl import registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    duration, repeats = (2.0, 1) if a.quick else (10.0, 3)
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=duration, seed=7)
    for name in ("mpc", "mpc-preview", "nmpc", "nmpc-preview", "nmpc-scheduled"):
        d = registry.design(name, upgraded())
        plant = d.build_plant()
        walls = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = hasctl.simulate(plant, d.controller, road, noise=d.sensor_noise)
            walls.append(time.perf_counter() - t0)
        wall = statistics.median(walls)
        ts = d.details["ts"]
        print(f"{name:14s} {duration:4.0f} s of road in {wall:6.2f} s (median of {repeats}): "
              f"{duration / wall:5.2f}x real time ({'faster' if duration > wall else 'SLOWER'} than real time); "
              f"a move every {ts * 1e3:g} ms, {res.info.get('mpc_solves', 0)} solves, "
              f"{res.info.get('mpc_fallbacks', 0)} fallbacks", flush=True)


if __name__ == "__main__":
    main()
