"""Would an innovation test catch a frozen sensor on the LQG?  python tools/innovation_test.py  (about 30 s)

Replays the shipped LQG (upgraded set) on recorded closed-loop measurements with its sensor noise and
tracks, per sensor, the exponentially weighted mean (20 ms) of the normalised innovation squared,
((m - m0) - H xbar)^2 / std^2, with the filter's own H and innovation std (``info["innovation"]``).
It prints the largest value on each healthy road (ISO 8608 classes A-D at 30, 60, 100 km/h; 5 and
10 cm bumps) and, on class C at 60 km/h, the largest value after each sensor freezes at 2 s, and how
long until it exceeds 1.5 x the healthy worst.  A usable test needs the frozen values far above the
healthy ones; docs/faults.md says what this shows.
"""

import warnings

import numpy as np

import hasctl
from hasctl.roads import bump, iso8608
from hasctl.simulation.closedloop import _Noise

warnings.filterwarnings("ignore", category=RuntimeWarning)
TAU = 0.02


def replay(c, H, std, M):
    """The largest and the whole history of each sensor's weighted normalised innovation squared."""
    n, beta = H.shape[0], c.dt / TAU
    c.reset()
    q, hist = np.zeros(n), []
    for k, m in enumerate(M):
        e = (m[:n] - c.m0[:n]) - H @ c._xi
        q = (1 - beta) * q + beta * (e / std) ** 2
        hist.append(q.copy())
        c.step(k * c.dt, m)
    hist = np.array(hist)
    return hist.max(axis=0), hist


def measured(d, r, seed=0):
    c = d.controller
    M = np.column_stack([r.output(n) if n in r.output_names else r.x[:, r.state_names.index(n)]
                         for n in c.measurements])[:-1]
    sig = np.array([d.sensor_noise.get(n, 0.0) for n in c.measurements])
    return M + _Noise(sig, seed, len(M)).full()


def main():
    d = hasctl.registry.design("lqg", hasctl.parameters.upgraded())
    c = d.controller
    H, std = c.info["innovation"]["H"], c.info["innovation"]["std"]
    names = c.measurements[:H.shape[0]]
    print(f"{'road':16s} " + " ".join(f"{n:>11s}" for n in names))
    roads = [iso8608(k, speed=v / 3.6, duration=6.0, seed=11) for k in "ABCD" for v in (30, 60, 100)]
    roads += [bump(h, speed=10.0, duration=3.0) for h in (0.05, 0.1)]
    worst = np.zeros(len(names))
    for road in roads:
        r = hasctl.simulate(d.build_plant(), c, road, noise=d.sensor_noise)
        top, _ = replay(c, H, std, measured(d, r))
        worst = np.maximum(worst, top)
        label = f"{road.name} {3.6 * road.speed:.0f} km/h"
        print(f"{label:16s} " + " ".join(f"{v:11.2f}" for v in top), flush=True)
    print(f"{'healthy worst':16s} " + " ".join(f"{v:11.2f}" for v in worst))
    road = iso8608("C", speed=60 / 3.6, duration=4.0, seed=3)
    r = hasctl.simulate(d.build_plant(), c, road, noise=d.sensor_noise)
    k0 = 2000
    for i, n in enumerate(names):
        M = measured(d, r)
        M[k0:, i] = M[k0, i]
        _, hist = replay(c, H, std, M)
        above = np.flatnonzero(hist[k0:, i] > 1.5 * worst[i])
        when = f"{above[0]} ms" if len(above) else "never"
        print(f"{n} frozen at 2 s (class C, 60 km/h): largest {hist[k0:, i].max():.2f} (healthy worst "
              f"{worst[i]:.2f}); above 1.5 x the healthy worst: {when}")


if __name__ == "__main__":
    main()
