"""Closed-loop speed of the MPC designs with the nonlinear plant: python benchmarks/mpc_realtime.py

Issue 7 asks that every MPC design simulate faster than real time including the plant.  For each
registered MPC design (upgraded set) this runs ISO 8608 class C at 60 km/h (10 s, seed 7) three times
and prints the median wall time, the real-time factor (simulated seconds per wall second; above 1 is
faster than real time), the move interval, the solves and the fallbacks.  Compiled parts (the plant
step, the NMPC's linearisation) come from the hasctl.jit cache once built.
"""

import statistics
import time
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import registry  # noqa: E402
from hasctl.closedloop import simulate  # noqa: E402
from hasctl.parameters import upgraded  # noqa: E402
from hasctl.roads import iso8608  # noqa: E402


def main():
    for design, duration, repeats in (("mpc", 10.0, 3), ("mpc-preview", 10.0, 3), ("nmpc", 10.0, 3)):
        road = iso8608("C", speed=60 / 3.6, duration=duration, seed=7)
        plant, ctrl = registry.build(design, upgraded())
        walls = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = simulate(plant, ctrl, road)
            walls.append(time.perf_counter() - t0)
        wall = statistics.median(walls)
        ts = ctrl.inner.settings.ts
        print(f"{design:12s} {duration:4.0f} s of road in {wall:6.2f} s (median of {repeats}): "
              f"{duration / wall:5.2f}x real time ({'faster' if duration > wall else 'SLOWER'} than real time); "
              f"a move every {ts * 1e3:g} ms, {res.info.get('mpc_solves', 0)} solves, "
              f"{res.info.get('mpc_fallbacks', 0)} fallbacks", flush=True)


if __name__ == "__main__":
    main()
