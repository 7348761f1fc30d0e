"""An hour of road in bounded memory: python benchmarks/long_run.py [--minutes M] [--record R] [--design D] [--engine E]

Runs a catalogue design (default the LQR; upgraded set) on ISO 8608 class C at 60 km/h for M minutes
(default 60, 3.6 million 1 ms steps) on its default engine or E (fused, compiled, python) with the
trajectory kept every R-th sample (default 100), and prints the wall time,
the real-time factor and the process's peak resident memory (target: at most 1 GiB).  The metrics are
computed at the full rate as the run goes; for a check, the first minute is also run whole (record=1)
and its metrics compared with the same minute's metrics from a decimated run.
"""

import argparse
import resource
import time

import numpy as np

import hasctl
from hasctl import registry
from hasctl.model.parameters import upgraded


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--record", type=int, default=100)
    ap.add_argument("--design", default="lqr")
    ap.add_argument("--engine", default="auto", choices=hasctl.simulation.closedloop.ENGINES)
    a = ap.parse_args(argv)
    d = registry.design(a.design, upgraded())
    plant = d.build_plant()
    short = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=60.0, seed=11)
    full = hasctl.simulate(plant, d.controller, short, noise=d.sensor_noise, engine=a.engine)
    dec = hasctl.simulate(plant, d.controller, short, noise=d.sensor_noise, record=a.record, engine=a.engine)
    worst = max(abs(dec.metrics[k] - full.metrics[k]) / max(abs(full.metrics[k]), 1e-12)
                for k, v in full.metrics.items() if isinstance(v, float) and np.isfinite(v))
    print(f"one minute, record={a.record} against record=1: largest relative metric difference {worst:.1e}; "
          f"{len(dec.t)} of {len(full.t)} samples kept", flush=True)
    del full, dec
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=60.0 * a.minutes, seed=11)
    t0 = time.perf_counter()
    res = hasctl.simulate(plant, d.controller, road, noise=d.sensor_noise, record=a.record, engine=a.engine)
    wall = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"{a.design} on the {res.info['engine']} engine: "
          f"{a.minutes:g} min of road ({len(road.t) - 1} steps) in {wall:.1f} s = {road.duration / wall:.0f}x real time; "
          f"{len(res.t)} samples kept; peak resident memory {rss:.0f} MiB (target <= 1024 MiB: "
          f"{'met' if rss <= 1024 else 'NOT met'}); body_acc_rms {res.metrics['body_acc_rms']:.3f} m/s^2")


if __name__ == "__main__":
    main()
