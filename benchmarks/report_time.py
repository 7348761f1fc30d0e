"""Time the full report (target: at most 2 minutes): python benchmarks/report_time.py [--runs N] [--designs A,B]

Runs ``hasctl report`` (default: every catalogue design, upgraded set) ``--runs`` times (default 3) into a
temporary folder and prints each wall time and the median; the first run may include compiling the
plant steps into the cache.  ``--designs`` passes a smaller list (catalogue names, script.py:function)
for a quick look; the target applies to the default list.
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 120.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--designs", default=None, help="designs to report (default: the catalogue)")
    a = ap.parse_args(argv)
    exe = Path(sys.executable).with_name("hasctl")
    extra = ["--designs", a.designs] if a.designs else []
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.runs):
            t0 = time.perf_counter()
            subprocess.run([str(exe), "report", "--out", tmp, *extra], check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
    from hasctl.report import DEFAULT_DESIGNS

    what = a.designs or f"{len(DEFAULT_DESIGNS)} designs"
    med = statistics.median(times)
    print(f"hasctl report ({what}, upgraded set): runs " + ", ".join(f"{t:.1f} s" for t in times)
          + f"; median {med:.1f} s" + ("" if a.designs else
                                       f" (target <= {TARGET_S:g} s: {'met' if med <= TARGET_S else 'NOT met'})"))


if __name__ == "__main__":
    main()
