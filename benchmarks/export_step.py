"""Time one step of the exported C controllers: python benchmarks/export_step.py [--quick]

LTI designs (lqr, lqg, skyhook, hinf-ls; upgraded set): exported (:func:`hasctl.export`), compiled with
gcc -O2, the harness's ``--bench 1000000`` run five times; printed: the median ns per step and the
memory from the header.

MPC designs (mpc, mpc-preview): exported (CasADi code generation, DAQP), compiled with gcc -O2, and fed
the measurements and road preview of a recorded closed loop (the 8 cm bump at 30 km/h for ``mpc``,
where the travel budget is active, ISO class C for ``mpc-preview``).  Printed side by side, on the same
records in one run: the C step's median time per move (median of 5 replays) and the Python
controller's (``LinearMPC.step`` with qpOASES, the same records), and their ratio; the state's memory
from the header and the code and constants of the compiled controller (``size``: text + data).
``--quick``: lqr and mpc only, fewer repeats.
"""

import argparse
import re
import shutil
import statistics
import subprocess
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl import registry  # noqa: E402
from hasctl.export.mpc import daqp_build_flags  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.model.roads import iso8608  # noqa: E402
from hasctl.studies.evaluate import scenario_road  # noqa: E402
from hasctl.synthesis.linear_mpc import previewed_road  # noqa: E402


def lti(gcc, names=("lqr", "lqg", "skyhook", "hinf-ls"), repeats=5):
    for d in names:
        with tempfile.TemporaryDirectory() as tmp:
            files = hasctl.export(registry.design(d, upgraded()), out=tmp)
            exe = Path(tmp) / "harness"
            subprocess.run([gcc, "-std=c99", "-O2", *[f for f in files if f.endswith(".c")], "-o", str(exe)], check=True)
            ns = [float(subprocess.run([str(exe), "--bench", "1000000"], capture_output=True, text=True,
                                       check=True).stdout.split()[0]) for _ in range(repeats)]
            mem = re.search(r"Memory: ([^*]+)\.", Path(files[0]).read_text()).group(1)
            print(f"{d:11s} {statistics.median(ns):9.1f} ns per step (median of {repeats} x 1e6 steps); {mem}",
                  flush=True)


def mpc(gcc, names=("mpc", "mpc-preview"), repeats=3):
    roads = {"mpc": scenario_road("bump8-30"), "mpc-preview": iso8608("C", speed=60 / 3.6, duration=3.0, seed=3)}
    for d, road in ((n, roads[n]) for n in names):
        design = registry.design(d, upgraded())
        ctrl = design.controller                  # a SupplyMonitor around the LinearMPC
        inner = ctrl.inner
        res = hasctl.simulate(design.build_plant(), ctrl, road)
        M = np.column_stack([res.x[:, res.state_names.index(n)] for n in ctrl.measurements])[:-1]
        nv = inner.problem.move_function().size1_in(1)
        V = np.array([previewed_road(road if inner.preview else None, float(t), inner.dt, nv, inner.every)
                      for t in road.t[:-1]])
        py = []
        for _ in range(repeats):
            ctrl.reset()
            if inner.preview:
                inner.set_road(road)
            t0 = time.perf_counter()
            for t, m in zip(road.t[:-1], M):
                ctrl.step(float(t), m)
            py.append((time.perf_counter() - t0) / len(M) * inner.every)
        with tempfile.TemporaryDirectory() as tmp:
            files = hasctl.export(design, out=tmp)
            exe = Path(tmp) / "harness"
            srcs = [f for f in files if f.endswith(".c")]
            subprocess.run([gcc, "-std=c99", "-O2", *srcs, "-o", str(exe), *daqp_build_flags()], check=True)
            out = subprocess.run([str(exe), "--bench", "5"], input=np.hstack([M, V]).astype("<f8").tobytes(),
                                 capture_output=True, check=True).stdout.decode()
            us = float(re.search(r"([\d.]+) us per move", out).group(1))
            objs = []
            for src in srcs:
                if "harness" not in src:
                    obj = src[:-2] + ".o"
                    subprocess.run([gcc, "-std=c99", "-O2", "-c", src, "-o", obj, daqp_build_flags()[0]], check=True)
                    objs.append(obj)
            sz = subprocess.run(["size", "--totals", *objs], capture_output=True, text=True, check=True).stdout
            text, data, bss = (int(x) for x in sz.strip().splitlines()[-1].split()[:3])
            mem = re.search(r"Memory: (.+?)\. \*/", Path(files[0]).read_text()).group(1)
        pm = statistics.median(py) * 1e6
        print(f"{d:11s} C (DAQP) {us:7.1f} us per move | Python LinearMPC.step (qpOASES) {pm:7.1f} us per move | "
              f"Python / C = {pm / us:.1f}x | {len(M) // inner.every} moves, {road.name} | code and constants "
              f"{text + data} B, state {mem}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    gcc = shutil.which("gcc")
    if gcc is None:
        print("gcc not found: nothing to time")
        return
    if a.quick:
        lti(gcc, names=("lqr",), repeats=1)
        mpc(gcc, names=("mpc",), repeats=1)
    else:
        lti(gcc)
        mpc(gcc)


if __name__ == "__main__":
    main()
