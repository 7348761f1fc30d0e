"""Sweep throughput with 1 and 2 local workers (target: 2 workers >= 1.7x 1 worker):
python benchmarks/sweep_scaling.py [--runs N] [--repeats R]

The same Monte Carlo sweep (lqr, sprung mass and bulk modulus spread, ISO 8608 class C at 60 km/h,
5 s per run, 64 runs) with ``workers=1`` and ``workers=2``, each repeated twice into a fresh folder;
prints runs per second (median) and the ratio.  Includes process start-up and the controller build in
each worker, as a user's sweep would.  A quick look: ``--runs 4 --repeats 1``.
"""

import argparse
import os
import statistics
import tempfile
import time
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.studies.sweep import SweepSpec, run_sweep  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args(argv)
    spec = SweepSpec(designs=(registry.design("lqr", upgraded()),),
                     vary={"sprung_mass": (0.7, 1.3), "oil_bulk_modulus": (0.5, 1.0)}, samples=a.runs, duration=5.0)
    rate = {}
    for workers in (1, 2):
        times = []
        for _ in range(a.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                res = run_sweep(spec, out=tmp, workers=workers)
                times.append(time.perf_counter() - t0)
                assert res["ran"] == a.runs and res["failed"] == 0
        rate[workers] = a.runs / statistics.median(times)
        print(f"{workers} worker(s): {a.runs} runs in {statistics.median(times):.2f} s (median of {a.repeats}) "
              f"= {rate[workers]:.2f} runs/s", flush=True)
    ratio = rate[2] / rate[1]
    print(f"2 workers / 1 worker: {ratio:.2f}x (target >= 1.7x: {'met' if ratio >= 1.7 else 'NOT met'}); "
          f"{os.cpu_count()} CPUs, load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
