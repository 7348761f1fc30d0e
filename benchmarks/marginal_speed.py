"""Marginal closed-loop speed, as a user meets it: python benchmarks/marginal_speed.py [--repeats R]

For ``hasctl simulate --design D`` through the command line (a fresh process per run: import, design
build, road, run, metrics, JSON) for the LQR, the linear MPCs and the NMPC, the wall time of a 10 s and
a 100 s run on ISO 8608 class C at 60 km/h (medians of R runs); the marginal speed is 90 s of road over
the difference, which leaves out the fixed start-up.  Then 64 LQR runs of 10 s on different roads
through hasctl.simulate_many (wall, target <= 8 s on 2 cores).  Targets: LQR >= 40x, mpc and
mpc-preview >= 25x, nmpc >= 10x.
"""

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

TARGETS = {"lqr": 40.0, "mpc": 25.0, "mpc-preview": 25.0, "nmpc": 10.0}


def _wall(design, duration):
    exe = Path(sys.executable).with_name("hasctl")
    t0 = time.perf_counter()
    subprocess.run([str(exe), "simulate", "--design", design, "--road", "iso8608:C", "--duration", str(duration),
                    "--json"], check=True, capture_output=True)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    for design, target in TARGETS.items():
        _wall(design, 1.0)                                  # compile or load the cache first
        short = statistics.median(_wall(design, 10.0) for _ in range(a.repeats))
        long = statistics.median(_wall(design, 100.0) for _ in range(a.repeats))
        x = 90.0 / (long - short)
        print(f"{design:12s} 10 s run {short:5.2f} s, 100 s run {long:6.2f} s: marginal {x:6.1f}x real time "
              f"(target >= {target:g}x: {'met' if x >= target else 'NOT met'})", flush=True)
    import hasctl

    d = hasctl.registry.design("lqr", hasctl.parameters.upgraded())
    roads = [hasctl.roads.iso8608("C", speed=60 / 3.6, duration=10.0, seed=s) for s in range(64)]
    hasctl.simulate_many(d, roads[:2])
    walls = []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        hasctl.simulate_many(d, roads)
        walls.append(time.perf_counter() - t0)
    w = statistics.median(walls)
    print(f"64 LQR runs of 10 s (simulate_many, 2 threads): {w:.2f} s wall (target <= 8 s: {'met' if w <= 8 else 'NOT met'})")


if __name__ == "__main__":
    main()
