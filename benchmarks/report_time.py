"""Time the full report, wall and CPU, warm and with an empty compile cache:
python benchmarks/report_time.py [--runs N] [--designs A,B] [--no-cold]

Runs ``hasctl report`` (default: every catalogue design, upgraded set) ``--runs`` times (default 3) into a
temporary folder with the user's compile cache (warm), and once with an empty cache (cold: every plant
step and MPC loop compiled), and prints each run's wall time and CPU seconds (the report's processes
together) with the medians.  Targets for the default list: warm <= 90 CPU s, cold <= 200 CPU s.
``--designs`` passes a smaller list (catalogue names, script.py:function) for a quick look.
"""

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_CPU_WARM, TARGET_CPU_COLD = 90.0, 200.0


def _run(exe, out, extra, env=None):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([str(exe), "report", "--out", out, *extra], check=True, capture_output=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--designs", default=None, help="designs to report (default: the catalogue)")
    ap.add_argument("--no-cold", action="store_true", help="skip the run with an empty compile cache")
    a = ap.parse_args(argv)
    exe = Path(sys.executable).with_name("hasctl")
    extra = ["--designs", a.designs] if a.designs else []
    from hasctl.report import DEFAULT_DESIGNS

    what = a.designs or f"{len(DEFAULT_DESIGNS)} designs"
    with tempfile.TemporaryDirectory() as tmp:
        _run(exe, tmp, extra)                              # fill the user's cache first
        warm = [_run(exe, tmp, extra) for _ in range(a.runs)]
        cold = None
        if not a.no_cold:
            with tempfile.TemporaryDirectory() as cache:
                cold = _run(exe, tmp, extra, env=dict(os.environ, HASCTL_CACHE=cache))
    wall, cpu = statistics.median(w for w, _ in warm), statistics.median(c for _, c in warm)
    ok = "" if a.designs else f" (target <= {TARGET_CPU_WARM:g} CPU s: {'met' if cpu <= TARGET_CPU_WARM else 'NOT met'})"
    print(f"hasctl report ({what}, upgraded set), warm cache: runs " + ", ".join(f"{w:.1f} s / {c:.0f} CPU s" for w, c in warm)
          + f"; median {wall:.1f} s wall, {cpu:.0f} CPU s{ok}")
    if cold is not None:
        ok = "" if a.designs else \
            f" (target <= {TARGET_CPU_COLD:g} CPU s: {'met' if cold[1] <= TARGET_CPU_COLD else 'NOT met'})"
        print(f"hasctl report, empty compile cache: {cold[0]:.1f} s wall, {cold[1]:.0f} CPU s{ok}")


if __name__ == "__main__":
    main()
