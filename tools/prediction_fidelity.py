"""How well each MPC's prediction model foresees the actuator force: python tools/prediction_fidelity.py
[--duration T] [--seed S]   (about a minute)

Runs the catalogue's ``mpc-preview`` (upgraded set) on ISO 8608 class C at 60 km/h and, from states of that
run every 50 ms, predicts the actuator force ``A (p_a - p_b)`` 10 and 40 ms ahead (5 and 20 moves of 2 ms, the
run's own valve commands and road) with four models: the linear MPC's model linearised at the equilibrium,
driven by the valve commands; the same model driven by the flow commands the flow-linearised valve turned
into those valve commands (:mod:`hasctl.synthesis.flowlin`: what the catalogue's design predicts with); the
quasi-linear model of the same weights (:func:`hasctl.studies.quasilinear.quasilinear_mpc` on
:func:`~hasctl.studies.quasilinear.fitting_roads`); and the NMPC's reduced nonlinear model (``nmpc-preview``'s
discrete step: orifice law kept, supply frozen where the catalogue froze it, lines quasi-static).  Prints the
RMS prediction error against what the plant did, beside the force's own RMS.
"""

import argparse
import sys
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

import numpy as np  # noqa: E402

from hasctl import evaluate, registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.model.roads import iso8608  # noqa: E402
from hasctl.studies.quasilinear import fitting_roads, quasilinear_mpc  # noqa: E402
from hasctl.synthesis import designs as syn  # noqa: E402


def linear_force(problem, x_start, commands, roads):
    """The force the linear MPC's model predicts after the moves ``commands`` (its model's input, SI: the valve
    command, or with a flow-linearised valve the flow command) from the SI state."""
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
    fl = registry.design("mpc-preview", p)
    w = {k: fl.details[k] for k in ("limits", "command_limit")}
    kw = registry.preview_kwargs("mpc-preview", w)
    eq = syn.mpc(p, **kw)
    ql, _ = quasilinear_mpc(p, roads=fitting_roads(), iterations=2, every=5, mpc=kw)
    nmpc = registry.design("nmpc-preview", p).controller.inner
    road = iso8608("C", speed=60 / 3.6, duration=a.duration, seed=a.seed)
    res = evaluate(fl, road).result
    X, U = res.x, res.u
    names = res.state_names
    force = p.piston_area * (X[:, names.index("p_a")] - X[:, names.index("p_b")])
    q = fl.controller.inner.problem
    every, i_spool = q.every, q.flow.index["spool"]

    def flow_command(j):
        """The flow command the map turned into the valve command applied at sample j."""
        m = X[j].copy()
        m[i_spool] = U[j, 0]
        return q.flow.flow_spool(m)

    print(f"mpc-preview on iso8608:C at 60 km/h, {a.duration:g} s, seed {a.seed}: actuator force RMS "
          f"{force.std():.1f} N; RMS error of the force predicted ahead from the run's states every 50 ms:")
    labels = ("equilibrium's linear model", "the same with the flow-linearised valve", "quasi-linear model",
              "NMPC's reduced model")
    for moves in (5, 20):
        errs = {k: [] for k in labels}
        for k in range(100, len(X) - every * moves - 1, 50):
            ks = range(k, k + every * moves, every)
            cmds = [U[j, 0] for j in ks]
            rds = [U[j:j + every, 1].mean() for j in ks]
            actual = force[k + every * moves]
            for label, pred in zip(labels, (linear_force(eq.controller.inner.problem, X[k], cmds, rds),
                                            linear_force(q, X[k], [flow_command(j) for j in ks], rds),
                                            linear_force(ql.controller.inner.problem, X[k], cmds, rds),
                                            nmpc_force(nmpc, X[k], cmds, rds))):
                errs[label].append(pred - actual)
        print(f"  {moves * every * road.dt * 1e3:3.0f} ms ahead: " + ", ".join(f"{k} {np.sqrt(np.mean(np.square(v))):.1f} N"
                                                            for k, v in errs.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
