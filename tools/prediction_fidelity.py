"""How well each MPC's prediction model foresees the actuator force: python tools/prediction_fidelity.py
[--duration T] [--seed S]   (about 20 s)

Runs the catalogue's ``mpc-preview`` (upgraded set) on ISO 8608 class C at 60 km/h and, from states of that
run every 50 ms, predicts the actuator force ``A (p_a - p_b)`` 10 and 40 ms ahead (5 and 20 moves of 2 ms, the
run's own valve commands and road) with three models: the linear MPC's model linearised at the
equilibrium, its quasi-linear model (:mod:`hasctl.studies.quasilinear`), and the NMPC's reduced nonlinear
model (``nmpc-preview``'s discrete step: orifice law kept, supply frozen where the catalogue froze it,
lines quasi-static).  Prints the RMS prediction error against what the plant did, beside the force's own
RMS.
"""

import argparse
import sys
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

import numpy as np  # noqa: E402

from hasctl import evaluate, registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.model.roads import iso8608  # noqa: E402


def linear_force(problem, x_start, commands, roads):
    """The force the linear MPC's model predicts after the moves ``commands`` (SI) from the SI state."""
    d = problem.design
    x = problem.x0(x_start)
    for u, v in zip(commands, roads):
        x = d.model.A @ x + d.model.B @ np.array([u / problem._su, v / problem.road_scale])
    xs = x * problem._sx + problem.op.x[problem._slow]
    names = list(d.states)
    return problem.plant.params.piston_area * (xs[names.index("p_a")] - xs[names.index("p_b")])


def nmpc_force(ctrl, x_start, commands, roads):
    """The force the NMPC's reduced model predicts after the moves ``commands`` from the SI state."""
    z = (x_start[ctrl._idx] - ctrl._xref) / ctrl._sx
    for u, v in zip(commands, roads):
        z = np.asarray(ctrl._F(z, u, v)).ravel()
    xs = z * ctrl._sx + ctrl._xref
    return ctrl.plant.params.piston_area * (xs[5] - xs[6])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=5.0, help="road length [s] (default 5)")
    ap.add_argument("--seed", type=int, default=77, help="road seed (default 77)")
    a = ap.parse_args(argv)
    if not (a.duration >= 0.5):
        print("prediction_fidelity: --duration must be at least 0.5 s", file=sys.stderr)
        return 2
    p = upgraded()
    ql = registry.design("mpc-preview", p)
    eq = registry.with_weights("mpc-preview", p, **{k: ql.details[k] for k in ("limits", "command_limit")})
    nmpc = registry.design("nmpc-preview", p).controller.inner
    road = iso8608("C", speed=60 / 3.6, duration=a.duration, seed=a.seed)
    res = evaluate(ql, road).result
    X, U = res.x, res.u
    names = res.state_names
    force = p.piston_area * (X[:, names.index("p_a")] - X[:, names.index("p_b")])
    every = ql.controller.inner.problem.every
    print(f"mpc-preview on iso8608:C at 60 km/h, {a.duration:g} s, seed {a.seed}: actuator force RMS "
          f"{force.std():.1f} N; RMS error of the force predicted ahead from the run's states every 50 ms:")
    for moves in (5, 20):
        errs = {"equilibrium's linear model": [], "quasi-linear model": [], "NMPC's reduced model": []}
        for k in range(100, len(X) - every * moves - 1, 50):
            ks = range(k, k + every * moves, every)
            cmds = [U[j, 0] for j in ks]
            rds = [U[j:j + every, 1].mean() for j in ks]
            actual = force[k + every * moves]
            for label, pred in (("equilibrium's linear model", linear_force(eq.controller.inner.problem, X[k], cmds, rds)),
                                ("quasi-linear model", linear_force(ql.controller.inner.problem, X[k], cmds, rds)),
                                ("NMPC's reduced model", nmpc_force(nmpc, X[k], cmds, rds))):
                errs[label].append(pred - actual)
        print(f"  {moves * every * road.dt * 1e3:3.0f} ms ahead: " + ", ".join(f"{k} {np.sqrt(np.mean(np.square(v))):.1f} N"
                                                            for k, v in errs.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
