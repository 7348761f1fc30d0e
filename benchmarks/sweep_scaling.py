"""Sweep throughput: the default (one process, batches on a thread per CPU) against 1 and 2 worker
processes: python benchmarks/sweep_scaling.py [--runs N] [--repeats R]

The same Monte Carlo sweep (lqr, sprung mass and bulk modulus spread, ISO 8608 class C at 60 km/h,
5 s per run, 64 runs; each run also runs its perturbed passive car) with the default ``workers=None``,
``workers=1`` and ``workers=2``, each repeated into a fresh folder; prints runs per second (median),
the real-time factor per worker and the ratios.  Worker processes include their start-up and the
controller's rebuild, as a user's sweep would.  A quick look: ``--runs 8 --repeats 1``.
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
    for workers in (None, 1, 2):
        times = []
        for _ in range(a.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                res = run_sweep(spec, out=tmp, workers=workers)
                times.append(time.perf_counter() - t0)
                assert res["ran"] == a.runs and res["failed"] == 0
        rate[workers] = a.runs / statistics.median(times)
        label = "default (1 process, threads)" if workers is None else f"{workers} worker process(es)"
        print(f"{label:30s}: {a.runs} runs in {statistics.median(times):.2f} s (median of {a.repeats}) "
              f"= {rate[workers]:.2f} runs/s = {rate[workers] * spec.duration:.0f}x real time", flush=True)
    print(f"default / 1 worker: {rate[None] / rate[1]:.2f}x; 2 workers / 1 worker: {rate[2] / rate[1]:.2f}x; "
          f"{os.cpu_count()} CPUs, load average at end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
