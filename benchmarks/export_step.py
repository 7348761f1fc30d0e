"""Time one step of the exported C controllers: python benchmarks/export_step.py

Exports lqr, lqg, skyhook and hinf-ls (upgraded set), compiles each with gcc -O2, runs the harness's
``--bench 1000000`` five times and prints the median ns per step and the memory from the header.
"""

import re
import shutil
import statistics
import subprocess
import tempfile
import warnings
from pathlib import Path

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl.export import export_design  # noqa: E402
from hasctl.parameters import upgraded  # noqa: E402


def main():
    gcc = shutil.which("gcc")
    if gcc is None:
        print("gcc not found: nothing to time")
        return
    for d in ("lqr", "lqg", "skyhook", "hinf-ls"):
        with tempfile.TemporaryDirectory() as tmp:
            files = export_design(d, upgraded(), out=tmp)
            exe = Path(tmp) / "harness"
            subprocess.run([gcc, "-std=c99", "-O2", *[f for f in files if f.endswith(".c")], "-o", str(exe)], check=True)
            ns = [float(subprocess.run([str(exe), "--bench", "1000000"], capture_output=True, text=True,
                                       check=True).stdout.split()[0]) for _ in range(5)]
            mem = re.search(r"Memory: ([^*]+)\.", Path(files[0]).read_text()).group(1)
            print(f"{d:8s} {statistics.median(ns):7.1f} ns per step (median of 5 x 1e6 steps); {mem}")


if __name__ == "__main__":
    main()
