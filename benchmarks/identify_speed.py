"""The fit against the way a SciPy user fits an ODE model: python benchmarks/identify_speed.py [--repeats N]

Both fit the same four fields (valve gradient, piston clearance, bulk modulus, damping) of the upgraded
car's model to the same record: a 1 s multisine on a rig whose car differs in all four
(:data:`hasctl.identification.study.DEMO_TRUTH`), with the LQG's sensor noise.

* hasctl: :func:`hasctl.identify`, multiple shooting with ipopt (the compiled interval functions warm).
* the peer: single shooting with :func:`scipy.optimize.least_squares` (trust-region reflective, its
  finite-difference Jacobian), each residual a CVODES run of the full plant (:func:`hasctl.simulate_open_loop`,
  rtol 1e-6) from the prior's rest state, over the same log-ratio parameters and weights.

Printed: the median wall time of ``--repeats`` fits (default 3) for each, their ratio, the number of model
simulations the peer needed, and how far each estimate is from the truth in the fit's own standard errors.
"""

import argparse
import dataclasses
import statistics
import time
import warnings

import numpy as np
import scipy.optimize

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl.identification import experiments  # noqa: E402
from hasctl.identification.study import DEMO_FIT, rig  # noqa: E402


def peer_fit(record, prior, fields, noise):
    """Single shooting with scipy's least_squares (module docstring)."""
    sig = np.array([noise[m] for m in record.measured])
    calls = [0]

    def residual(s):
        calls[0] += 1
        p = dataclasses.replace(prior, **{f: getattr(prior, f) * np.exp(v) for f, v in zip(fields, s)})
        plant = hasctl.HydraulicSuspension(p)
        r = hasctl.simulate_open_loop(plant, t=record.t, u=record.inputs, rtol=1e-6)
        y = np.column_stack([r.output(m) for m in record.measured])
        return ((y - record.outputs) / sig).ravel()

    t0 = time.perf_counter()
    sol = scipy.optimize.least_squares(residual, np.zeros(len(fields)), method="trf", x_scale=1.0)
    wall = time.perf_counter() - t0
    est = {f: getattr(prior, f) * np.exp(v) for f, v in zip(fields, sol.x)}
    return wall, est, calls[0], sol.status


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    prior = hasctl.parameters.upgraded()
    true = rig(prior)
    record = experiments.synthesize(true, experiments.multisine(duration=1.0, amplitude=0.2, seed=0), seed=3)
    noise = experiments.SENSOR_NOISE
    hasctl.identify(record, prior, DEMO_FIT, noise=noise)              # warm-up: load the compiled functions
    ours = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        fit = hasctl.identify(record, prior, DEMO_FIT, noise=noise)
        ours.append(time.perf_counter() - t0)
    peers = [peer_fit(record, prior, DEMO_FIT, noise) for _ in range(args.repeats)]
    t_ours, t_peer = statistics.median(ours), statistics.median(p[0] for p in peers)
    _, est_peer, calls, status = peers[0]
    print(f"identification of {', '.join(DEMO_FIT)} from a 1 s multisine ({len(record.t)} samples, "
          f"{', '.join(record.measured)}); median of {args.repeats}")
    print(f"  {'':38s} {'wall [s]':>9s}  error / stderr per field")
    err = lambda est: "  ".join(f"{(est[f] - getattr(true, f)) / fit.stderr[f]:+6.2f}" for f in DEMO_FIT)  # noqa: E731
    print(f"  {'hasctl.identify (multiple shooting)':38s} {t_ours:9.2f}  {err(fit.estimate)}")
    print(f"  {'scipy least_squares + CVODES (single)':38s} {t_peer:9.2f}  {err(est_peer)}  "
          f"({calls} simulations, status {status})")
    print(f"  ratio (scipy / hasctl): {t_peer / t_ours:.1f}x")


if __name__ == "__main__":
    main()
