"""The physical-limit NLP on the hydraulic plant with its solver settings open:
python tools/bound_experiment.py [--duration T] [--subintervals M] [--hessian exact|limited-memory]
                                 [--slew DU|none] [--max-iter K] [--print-level L] [--window W [--commit C]]

Runs :func:`hasctl.studies.bound.bound` on ISO 8608 class C at 60 km/h (seed 1, upgraded set) and prints
the NLP's and the replay's ratios against the passive car, the solver's status, iterations and time, to
see what each setting does (``--slew none``: no limit on the command's change per sample, with which the
optimiser rings the lines' 600 Hz modes and the replay disagrees; ``--window W``: the road in overlapping
windows of W s, to compare with the one-NLP bound on the same road).
"""

import argparse
import time
import warnings

import hasctl
from hasctl.model.roads import iso8608
from hasctl.studies.bound import RATIO_KEYS, BoundSettings, bound

warnings.filterwarnings("ignore", category=RuntimeWarning)


def _value(text):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--subintervals", type=int, default=2)
    ap.add_argument("--transcription", default="collocation", choices=("collocation", "shooting"))
    ap.add_argument("--substeps", type=int, default=8, help="ROS2 steps per sample (shooting)")
    ap.add_argument("--degree", type=int, default=3, help="Radau collocation points per interval")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--hessian", default="exact", choices=("exact", "limited-memory"))
    ap.add_argument("--max-iter", type=int, default=400)
    ap.add_argument("--slew", default="0.2", help="largest change of the command per sample, or none")
    ap.add_argument("--print-level", type=int, default=0, help="ipopt's output (5: every iteration)")
    ap.add_argument("--ipopt", action="append", default=[], metavar="NAME=VALUE", help="a further ipopt option")
    ap.add_argument("--window", type=float, default=None, help="solve in windows of W s (default: one NLP)")
    ap.add_argument("--commit", type=float, default=None, help="seconds each window keeps (default W/2)")
    a = ap.parse_args(argv)
    road = iso8608("C", speed=60 / 3.6, duration=a.duration, seed=a.seed)
    slew = None if a.slew == "none" else float(a.slew)
    t0 = time.perf_counter()
    b = bound(hasctl.parameters.upgraded(), road, settings=BoundSettings(
        transcription=a.transcription, substeps=a.substeps, degree=a.degree, subintervals=a.subintervals, hessian=a.hessian, max_iter=a.max_iter, print_level=a.print_level, slew=slew,
        ipopt=tuple((k, _value(v)) for k, v in (o.split("=", 1) for o in a.ipopt)), window=a.window, commit=a.commit))
    print(f"{a.duration:g} s of road, {a.transcription}, degree {a.degree}, {a.substeps} substeps, {a.subintervals} interval(s) per sample, {a.hessian} Hessian, slew {a.slew}: "
          f"{b.status} after {b.iterations} iterations"
          + (f" in {b.info['windows']} windows of {b.info['window']:g} s" if "windows" in b.info else "")
          + f", {b.solve_s:.1f} s (total {time.perf_counter() - t0:.1f} s)")
    print("NLP    " + "  ".join(f"{k} {b.ratios[k]:.4f}" for k in RATIO_KEYS))
    print("replay " + "  ".join(f"{k} {b.replay_ratios[k]:.4f}" for k in RATIO_KEYS))


if __name__ == "__main__":
    main()
