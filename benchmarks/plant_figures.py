"""Measure the plant figures quoted in README.md (run: python benchmarks/plant_figures.py).

Prints the equilibrium residual for three loads, the drift of a 10 s run from the equilibrium,
the power-balance closure over Alleyne's bump with the valve moving, and the wall time of open-loop
runs (median of 5), so the README's numbers come from this machine.
"""

import dataclasses
import statistics
import time

import numpy as np

from hasctl import HydraulicSuspension, PassiveSuspension
from hasctl.model.parameters import thesis
from hasctl.simulation.openloop import power_audit, simulate_open_loop


def median_time(fn, n=5):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main():
    p = thesis()
    t0 = time.perf_counter()
    plant = HydraulicSuspension(p)
    print(f"build HydraulicSuspension (CasADi functions + equilibrium): {time.perf_counter() - t0:.3f} s")
    for scale in (0.7, 1.0, 1.3):
        pl = HydraulicSuspension(dataclasses.replace(p, sprung_mass=p.sprung_mass * scale))
        op = pl.equilibrium()
        print(f"equilibrium, sprung mass x{scale:.1f}: residual {op.residual:.2e} (state scales), "
              f"p_supply {op.state('p_supply') / 1e6:.3f} MPa, p_a = p_b = {op.state('p_a') / 1e6:.3f} MPa")
    t = np.linspace(0.0, 10.0, 10001)
    res = simulate_open_loop(plant, t=t, u=np.zeros((len(t), 2)))
    drift = max(np.max(np.abs(res.state(n) - plant.reference.state(n))) for n in ("spring_ext", "tyre_ext"))
    print(f"drift over 10 s from the equilibrium, zero input: {drift:.2e} m")
    tb = np.linspace(0.0, 1.5, 1501)
    v = np.where((tb >= 0.2) & (tb < 0.45), 0.025 * 8 * np.pi * np.sin(8 * np.pi * (tb - 0.2)), 0.0)
    u = np.column_stack([0.3 * np.sin(2 * np.pi * 3 * tb), v])
    for rtol in (1e-6, 1e-9, 1e-12):
        a = power_audit(simulate_open_loop(plant, t=tb, u=u, audit=True, rtol=rtol, atol=rtol * 1e-2))
        print(f"power balance over the 5 cm bump, rtol {rtol:.0e}: sources {a['sources']:.1f} J, "
              f"dissipated {a['dissipated']:.1f} J, stored {a['stored_change']:+.3f} J, "
              f"relative imbalance {a['relative']:.1e}")
    for name, pl, m in (("hydraulic", plant, 2), ("passive", PassiveSuspension(p), 1)):
        tt = np.linspace(0.0, 10.0, 10001)
        uu = np.zeros((len(tt), m))
        wall = median_time(lambda: simulate_open_loop(pl, t=tt, u=uu))
        print(f"open-loop {name}, 10 s on a 1 ms hold grid (CVODES, rtol 1e-8): median {wall:.3f} s "
              f"= {10.0 / wall:.0f}x real time")


if __name__ == "__main__":
    main()
