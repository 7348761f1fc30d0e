"""Time the full report (issue 8's target: at most 2 minutes): python benchmarks/report_time.py

Runs `hasctl report` (all designs, upgraded set) three times into a temporary folder and prints each
wall time and the median; the first run may include compiling the plant steps into the cache.
"""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main():
    exe = Path(sys.executable).with_name("hasctl")
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run([str(exe), "report", "--out", tmp], check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
    from hasctl.report import DEFAULT_DESIGNS

    print(f"hasctl report ({len(DEFAULT_DESIGNS)} designs, upgraded set): runs " + ", ".join(f"{t:.1f} s" for t in times)
          + f"; median {statistics.median(times):.1f} s (target <= 120 s: "
          + ("met" if statistics.median(times) <= 120 else "NOT met") + ")")


if __name__ == "__main__":
    main()
