"""The full-preview bound on the nonlinear hydraulic plant, as far as it goes today:
python tools/bound_experiment.py [--duration T] [--subintervals M] [--hessian exact|gauss-newton|limited-memory]
                                 [--slew DU] [--max-iter K]

Solves the least RMS body acceleration any valve command history achieves on ISO 8608 class C at 60 km/h
(seed 1, upgraded set) within the ISO travel and tyre-load limits, by the collocation NLP of
:mod:`hasctl.studies.bound` warm-started from the LQR's run, then replays the optimal commands open loop
through the simulation at CVODES accuracy and prints both sets of ratios against the passive car, the
solver's status, iterations and time.  A bound counts only when ipopt converges and the replay agrees.

``--slew DU`` limits the command's change per sample.  Without it the optimiser chatters the valve and
rings the lines' lightly damped 600 Hz modes, which one collocation interval per sample does not
resolve: the NLP's unweighted body acceleration then disagrees with the replay (its Wk-weighted value,
travel and tyre load agree).  More intervals per sample resolve the modes but ipopt has not converged
on them; with a slew limit it converges on half a second of road and not yet on two.
"""

import argparse
import math
import time
import warnings
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

import hasctl
from hasctl.model.parameters import Parameters
from hasctl.model.roads import Road, iso8608
from hasctl.studies.bound import ACCEPTANCE, RATIO_KEYS, BoundSettings, PlaybackController, collocation_nlp

warnings.filterwarnings("ignore", category=RuntimeWarning)
SLEW = None


@dataclass
class Bound:
    """What :func:`bound` found: the optimal command history ``u`` (one per sample), the NLP's states
    ``x`` at the samples, its ``metrics`` and ``ratios`` against the ``passive`` run, the open-loop
    ``replay`` (a :class:`~hasctl.simulation.result.SimulationResult`) and its ``replay_ratios``, the
    solver's ``status``, ``iterations`` and ``solve_s``, and ``limits`` (the acceptance it was held to)."""

    u: np.ndarray
    x: np.ndarray
    metrics: dict
    ratios: dict
    replay: object
    replay_ratios: dict
    passive: object
    status: str
    iterations: int
    solve_s: float
    limits: dict
    road: Road
    info: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")

    def to_json(self) -> dict:
        """The contract's JSON: ``ratios``, ``replay_ratios`` and ``metrics`` beside the solver's account."""
        num = (int, float, np.floating, np.integer)
        return {"ratios": {k: float(v) for k, v in self.ratios.items()},
                "replay_ratios": {k: float(v) for k, v in self.replay_ratios.items()},
                "metrics": {k: float(v) for k, v in self.metrics.items() if isinstance(v, num)},
                "replay_metrics": {k: float(v) for k, v in self.replay.metrics.items() if isinstance(v, num)},
                "limits": dict(self.limits), "status": self.status, "iterations": self.iterations,
                "solve_s": self.solve_s, "road": self.road.name, "speed": self.road.speed,
                "duration": self.road.duration, "samples": len(self.u), **self.info}


def bound(params: Parameters, road: Road, *, acceptance: dict | None = None, preview: str = "full",
          settings: BoundSettings | None = None, replay: bool = True) -> Bound:
    """The least RMS body acceleration any valve command history achieves on ``road`` with the whole road
    known (module docstring); ``acceptance`` overrides :data:`ACCEPTANCE` (ratios against the passive car,
    keys ``susp_travel_rms``, ``tyre_load_rms_rel``)."""
    from hasctl.errors import ArgumentError
    from hasctl.model.hydraulic import HydraulicSuspension
    from hasctl.simulation.closedloop import simulate
    from hasctl.studies.evaluate import passive_run, ratios

    if not isinstance(params, Parameters):
        raise ArgumentError(f"params must be hasctl.Parameters, not {type(params).__name__}")
    if not isinstance(road, Road):
        raise ArgumentError(f"road must be a hasctl.roads.Road, not {type(road).__name__}")
    if preview != "full":
        raise ValueError(f"preview {preview!r}: only 'full' (the whole road known in advance) is a bound")
    settings = BoundSettings() if settings is None else settings
    if not isinstance(settings, BoundSettings):
        raise ArgumentError(f"settings must be a BoundSettings, not {type(settings).__name__}")
    limits = dict(ACCEPTANCE)
    for k, v in (acceptance or {}).items():
        if k not in ACCEPTANCE:
            raise ValueError(f"acceptance {k!r} is not one of {', '.join(ACCEPTANCE)}")
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"acceptance {k}={v!r} must be a positive ratio against the passive car")
        limits[k] = float(v)
    plant = HydraulicSuspension(params)
    dt, N = road.dt, len(road.t) - 1
    if N > 20000:
        raise ValueError(f"road of {N} samples: a bound takes at most 20000 (20 s at 1 kHz); use 5-10 s and seeds")
    pas = passive_run(params, road)
    tr = collocation_nlp(plant, N, dt, settings.degree, settings.subintervals)
    n, nu, stage = tr["n"], tr["nu"], tr["stage"]
    scale = np.asarray(plant.state_scale, float)
    Y = tr["Y"]
    acc, travel, tyre = Y[0, :], Y[1, :], Y[2, :]
    static = float(plant.reference.x[plant.state_index("tyre_ext")]) * -params.tyre_stiffness
    a0 = pas.metrics["body_acc_rms"]
    t_lim = (limits["susp_travel_rms"] * pas.metrics["susp_travel_rms"]) ** 2 * N
    f_lim = (limits["tyre_load_rms_rel"] * pas.metrics["tyre_load_rms_rel"] * static) ** 2 * N
    J = ca.sumsqr(acc) / (N * a0 ** 2)
    g = ca.vertcat(tr["g_eq"], ca.sumsqr(travel) / t_lim, ca.sumsqr(tyre) / f_lim)
    neq = tr["g_eq"].numel()
    lbg = np.r_[np.zeros(neq), -np.inf, -np.inf]
    ubg = np.r_[np.zeros(neq), 1.0, 1.0]
    if SLEW is not None:                  # the command's change per sample
        du = ca.vec(tr["U"][:, 1:] - tr["U"][:, :-1])
        g = ca.vertcat(g, du)
        lbg, ubg = np.r_[lbg, -SLEW * np.ones(du.numel())], np.r_[ubg, SLEW * np.ones(du.numel())]
    # simple bounds: the command; travel away from the stops and chamber pressures above vapour, at every
    # state variable (nodes and collocation points); the initial state fixed at the equilibrium
    x_ref = plant.reference.x
    offset = x_ref[plant.state_index("spring_ext")] - params.cylinder_reference_extension
    reach = 0.5 * params.stroke - abs(offset) - settings.stop_margin
    lo_x, hi_x = np.full(n, -np.inf), np.full(n, np.inf)
    i_s = plant.state_index("spring_ext")
    lo_x[i_s], hi_x[i_s] = (x_ref[i_s] - reach) / scale[i_s], (x_ref[i_s] + reach) / scale[i_s]
    for name in ("p_a", "p_b"):
        lo_x[plant.state_index(name)] = params.vapour_pressure / scale[plant.state_index(name)]
    pts = settings.degree * settings.subintervals
    lo_stage = np.r_[lo_x, -np.ones(nu), np.tile(lo_x, pts)]
    hi_stage = np.r_[hi_x, np.ones(nu), np.tile(hi_x, pts)]
    lbw, ubw = np.r_[np.tile(lo_stage, N), lo_x], np.r_[np.tile(hi_stage, N), hi_x]
    z0 = x_ref / scale
    lbw[:n], ubw[:n] = z0, z0
    w0 = _warm_start(plant, road, settings, N, n, nu, stage, scale)
    opts = {"ipopt": {"tol": settings.tol, "max_iter": settings.max_iter, "print_level": settings.print_level,
                      "linear_solver": settings.linear_solver, "mu_strategy": "adaptive", "sb": "yes"},
            "print_time": False}
    if settings.hessian == "gauss-newton":
        opts["hess_lag"] = _gauss_newton(tr, [acc, travel, tyre], [1.0 / (N * a0 ** 2), 1.0 / t_lim, 1.0 / f_lim], neq)
    elif settings.hessian == "limited-memory":
        opts["ipopt"]["hessian_approximation"] = "limited-memory"
    solver = ca.nlpsol("bound", "ipopt", {"x": tr["w"], "p": tr["v"], "f": J, "g": g}, opts)
    t0 = time.perf_counter()
    sol = solver(x0=w0, p=road.velocity[:N][None, :], lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
    solve_s = time.perf_counter() - t0
    stats = solver.stats()
    w = np.asarray(sol["x"]).ravel()
    S = w[:stage * N].reshape(N, stage)
    u = np.clip(S[:, n:n + nu].ravel(), -1.0, 1.0)
    X = np.vstack([S[:, :n], w[stage * N:stage * N + n][None, :]]) * scale
    # the NLP's own metrics, from its states (samples 0..N-1 carry the command applied from them)
    ys = np.asarray(ca.Function("y", [tr["w"], tr["v"]], [Y])(w[:stage * N + n], road.velocity[:N][None, :]))
    metrics = {"body_acc_rms": float(np.sqrt(np.mean(ys[0] ** 2))),
               "susp_travel_rms": float(np.sqrt(np.mean(ys[1] ** 2))),
               "tyre_load_rms_rel": float(np.sqrt(np.mean(ys[2] ** 2)) / static),
               "objective": float(sol["f"])}
    from hasctl.simulation.metrics import wk_filter
    metrics["body_acc_wk_rms"] = float(np.sqrt(np.mean(wk_filter(ys[0], dt) ** 2)))
    nlp_ratios = {k: metrics[k] / pas.metrics[k] for k in RATIO_KEYS}
    rep, rep_ratios = None, {}
    if replay:
        rep = simulate(plant, PlaybackController(u, dt=dt), road, engine="reference", name="bound")
        rep_ratios = {k: v for k, v in ratios(rep.metrics, pas.metrics).items() if k in RATIO_KEYS}
    return Bound(u=u, x=X, metrics=metrics, ratios=nlp_ratios, replay=rep, replay_ratios=rep_ratios, passive=pas,
                 status=str(stats.get("return_status")), iterations=int(stats.get("iter_count", 0)),
                 solve_s=solve_s, limits=limits, road=road,
                 info={"params": params.name, "degree": settings.degree, "warm_start": settings.warm_start})


def _gauss_newton(tr, residuals, weights, neq) -> ca.Function:
    """The Gauss-Newton Hessian of the Lagrangian, ``hess_lag(x, p, lam_f, lam_g)``: the objective and the
    two sum-of-squares constraints as ``2 w J' J`` (their multipliers, clipped at zero, weighting the
    constraints), the collocation equations' curvature left out.  Positive semi-definite by construction:
    the orifice laws and the metering edges' smoothing near null are strongly curved, and an exact Hessian
    there costs ipopt heavy regularisation and tiny steps."""
    w, v = tr["w"], tr["v"]
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", neq + 2)
    H = 0
    for r, (res, wt) in enumerate(zip(residuals, weights)):
        Jr = ca.jacobian(ca.vec(res), w)
        mult = lam_f if r == 0 else ca.fmax(lam_g[neq + r - 1], 0)
        H = H + 2 * wt * mult * ca.mtimes(Jr.T, Jr)
    return ca.Function("hess_lag", [w, v, lam_f, lam_g], [ca.triu(H)], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def _warm_start(plant, road, settings, N, n, nu, stage, scale) -> np.ndarray:
    """The decision vector of a causal design's closed-loop run (states at the samples, its commands,
    the collocation states set to the sample's state), or the equilibrium with zero command."""
    from hasctl import registry
    from hasctl.simulation.closedloop import simulate

    if settings.warm_start is None:
        X = np.tile(plant.reference.x, (N + 1, 1))
        U = np.zeros((N, nu))
    else:
        d = registry.design(settings.warm_start, plant.params, dt=road.dt)
        r = simulate(plant, d.controller, road)
        X, U = r.x, r.u[:N, :nu]
    Zs = X[:-1] / scale
    S = np.hstack([Zs, U, np.tile(Zs, settings.degree * settings.subintervals)])
    return np.r_[S.ravel(), X[-1] / scale]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.1)
    ap.add_argument("--subintervals", type=int, default=1)
    ap.add_argument("--hessian", default="exact", choices=("exact", "gauss-newton", "limited-memory"))
    ap.add_argument("--max-iter", type=int, default=300)
    ap.add_argument("--slew", type=float, default=None, help="largest change of the command per sample")
    a = ap.parse_args(argv)
    global SLEW
    SLEW = a.slew
    road = iso8608("C", speed=60 / 3.6, duration=a.duration, seed=1)
    t0 = time.perf_counter()
    b = bound(hasctl.parameters.upgraded(), road, settings=BoundSettings(
        subintervals=a.subintervals, hessian=a.hessian, max_iter=a.max_iter))
    print(f"{a.duration:g} s of road, {a.subintervals} interval(s) per sample, {a.hessian} Hessian: {b.status} after "
          f"{b.iterations} iterations, {b.solve_s:.1f} s (total {time.perf_counter() - t0:.1f} s)")
    print("NLP    " + "  ".join(f"{k} {b.ratios[k]:.4f}" for k in RATIO_KEYS))
    print("replay " + "  ".join(f"{k} {b.replay_ratios[k]:.4f}" for k in RATIO_KEYS))


if __name__ == "__main__":
    main()
