"""Full-preview optimal control on a plant's own equations: the collocation transcription and its check.

The physical limit of the hardware is the least RMS body acceleration that *any* command history achieves
with the whole road known (full preview), within the limits.  It is an optimal-control problem on the
plant's equations: :func:`collocation_nlp` transcribes it by direct collocation (Radau IIA,
``degree`` points per interval and ``subintervals`` intervals per sample, stiffly accurate), on the
simulator's scaled states, the command held over each sample as the simulation holds a controller's,
stage-wise ordered so the KKT system is banded; ipopt solves it with exact Hessians from CasADi.

:func:`lq_bound` is the theory it must reproduce: on a linear car with a quadratic cost the exact
finite-horizon non-causal LQ optimum, by the backward Riccati and feed-forward recursion of dynamic
programming (no optimiser).  :func:`lq_check` solves the linear ideal-force car (seed 5.3) both ways;
``tests/test_bound.py`` holds them together.  On the nonlinear hydraulic plant the same transcription
does not yet converge reliably beyond a fraction of a second of road (``tools/bound_experiment.py``
measures it), so no hydraulic bound is reported.

Examples
--------
>>> import hasctl
>>> from hasctl.roads import iso8608
>>> r = lq_check(hasctl.parameters.upgraded(), iso8608("C", speed=60 / 3.6, duration=0.2, seed=1))
>>> r["status"], abs(r["cost_nlp"] / r["cost_lq"] - 1) < 1e-6
('Solve_Succeeded', True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.parameters import Parameters
from ..model.roads import Road

__all__ = ["ACCEPTANCE", "RATIO_KEYS", "BoundSettings", "PlaybackController", "collocation_nlp", "lq_bound", "lq_check"]

#: the default limits: RMS travel and tyre load against the passive car on the same road
ACCEPTANCE = {"susp_travel_rms": 1.0, "tyre_load_rms_rel": 1.2}
#: the ratios a bound reports (against the passive car on the same road)
RATIO_KEYS = ("body_acc_rms", "body_acc_wk_rms", "susp_travel_rms", "tyre_load_rms_rel")


@dataclass(frozen=True)
class BoundSettings:
    """How the full-preview NLP is transcribed and solved (module docstring).

    ``degree``: Radau collocation points per interval, ``subintervals`` intervals per sample (the
    hydraulic lines ring at about 600 Hz, above the 500 Hz Nyquist frequency of a 1 kHz command: one
    interval per sample lets the optimiser excite them unseen); ``tol``: ipopt's tolerance; ``max_iter``: its
    iteration limit; ``warm_start``: the catalogue design whose closed-loop run starts the solver (None:
    the passive-like zero command); ``stop_margin``: what the travel keeps from the stops [m]; ``hessian``: ``"gauss-newton"`` (default),
    ``"exact"`` or ``"limited-memory"`` (ipopt's L-BFGS);
    ``linear_solver``: ipopt's (``mumps`` ships with CasADi); ``print_level``: ipopt's output (0 silent).
    """

    degree: int = 3
    subintervals: int = 4
    tol: float = 1e-7
    max_iter: int = 400
    warm_start: str | None = "lqr"
    stop_margin: float = 0.005
    hessian: str = "gauss-newton"
    linear_solver: str = "mumps"
    print_level: int = 0

    def __post_init__(self):
        if not (isinstance(self.degree, int) and 1 <= self.degree <= 5):
            raise ValueError(f"BoundSettings.degree {self.degree!r} must be an integer in 1..5")
        if not (isinstance(self.subintervals, int) and 1 <= self.subintervals <= 16):
            raise ValueError(f"BoundSettings.subintervals {self.subintervals!r} must be an integer in 1..16")
        if not (math.isfinite(self.tol) and self.tol > 0):
            raise ValueError(f"BoundSettings.tol {self.tol!r} must be positive")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise ValueError(f"BoundSettings.max_iter {self.max_iter!r} must be a positive integer")
        if self.hessian not in ("gauss-newton", "exact", "limited-memory"):
            raise ValueError(f"BoundSettings.hessian {self.hessian!r} is not one of gauss-newton, exact, limited-memory")
        if not (math.isfinite(self.stop_margin) and self.stop_margin >= 0):
            raise ValueError(f"BoundSettings.stop_margin {self.stop_margin!r} m must be non-negative")


class PlaybackController:
    """Plays a command history open loop: ``u[k]`` over sample ``k`` (measures nothing).

    Examples
    --------
    >>> c = PlaybackController([0.1, -0.2], dt=1e-3)
    >>> c.reset(); c.step(0.001, []).tolist()
    [-0.2]
    """

    measurements: tuple = ()

    def __init__(self, u, *, dt: float, commands=("valve_command",), name: str = "bound") -> None:
        self.u = np.asarray(u, float).reshape(-1)
        self.dt, self.commands, self.name = float(dt), tuple(commands), name
        self.info: dict = {}

    def reset(self) -> None:
        pass

    def step(self, t: float, m) -> np.ndarray:
        k = min(int(round(t / self.dt)), len(self.u) - 1)
        return self.u[k:k + 1].copy()


def _radau(degree: int):
    """Collocation coefficients ``(C, tau)``: ``C[j, r]`` the derivative of the j-th Lagrange basis
    polynomial (points 0 and the Radau points) at point r; the last point is the interval's end."""
    tau = np.r_[0.0, ca.collocation_points(degree, "radau")]
    C = np.zeros((degree + 1, degree + 1))
    for j in range(degree + 1):
        p = np.poly1d([1.0])
        for r in range(degree + 1):
            if r != j:
                p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        dp = np.polyder(p)
        C[j] = [dp(t) for t in tau]
    return C, tau


def _signal_rows(plant, names):
    return [plant.output_names.index(n) for n in names]


def collocation_nlp(plant, N: int, dt: float, degree: int, sub: int) -> dict:
    """The collocation NLP's pieces for ``N`` samples of ``sub`` Radau intervals each: the decision vector
    ``w`` (stage-wise: for each sample the state, the command and the collocation states; then the final
    state), the residuals (equalities), and the sampled outputs (body_acc, susp_travel, tyre_force_dyn) as
    functions of ``w`` and the road velocities ``v`` (a parameter).  Radau's last point is its interval's
    end, so the next interval starts there and needs no node of its own."""
    n, nu = len(plant.state_names), len(plant.input_names) - 1
    scale = ca.DM(plant.state_scale)
    C, _ = _radau(degree)
    h = dt / sub
    x, zc, u, vr = ca.SX.sym("x", n), ca.SX.sym("z", n, degree * sub), ca.SX.sym("u", nu), ca.SX.sym("v")
    f = lambda zz: plant.rhs(scale * zz, ca.vertcat(u, vr)) / scale
    res, start = [], x
    for m in range(sub):
        pts = [start] + [zc[:, m * degree + j] for j in range(degree)]
        for r in range(1, degree + 1):
            dz = sum(C[j, r] * pts[j] for j in range(degree + 1))
            res.append(h * f(pts[r]) - dz)
        start = pts[-1]
    interval = ca.Function("interval", [x, zc, u, vr], [ca.vertcat(*res), start])
    rows = _signal_rows(plant, ("body_acc", "susp_travel", "tyre_force_dyn"))
    yx = plant.output(scale * x, ca.vertcat(u, vr))
    outputs = ca.Function("outputs", [x, u, vr], [ca.vertcat(*[yx[i] for i in rows])])
    nz = n * degree * sub
    stage = n + nu + nz
    W = ca.MX.sym("w", stage * N + n)
    V = ca.MX.sym("v", 1, N)
    S = ca.reshape(W[:stage * N], stage, N)
    X, U, Z = S[:n, :], S[n:n + nu, :], S[n + nu:, :]
    XN = W[stage * N:]
    # each sample's collocation states are vec(n x degree sub) in its stage: reshaped, sample k's block is
    # the columns k*degree*sub .. , the layout the mapped interval function reads
    resid, ends = interval.map(N)(X, ca.reshape(Z, n, degree * sub * N), U, V)
    nxt = ca.horzcat(X[:, 1:], XN)
    g_eq = ca.vertcat(ca.vec(resid), ca.vec(ends - nxt))
    Y = outputs.map(N)(X, U, V)
    return {"w": W, "v": V, "g_eq": g_eq, "Y": Y, "stage": stage, "n": n, "nu": nu, "X": X, "U": U, "XN": XN}


def lq_bound(A, B, G, Cy, Dy, Q, r: float, w) -> tuple[np.ndarray, np.ndarray, float]:
    """The exact non-causal LQ optimum of ``x+ = A x + B u + G w_k`` from ``x_0 = 0`` with the whole
    disturbance ``w`` known: ``u`` minimising ``sum_k (y_k' Q y_k + r u_k^2)``, ``y_k = Cy x_k + Dy u_k``,
    over ``k = 0 .. N-1``; by the backward Riccati and feed-forward recursion of dynamic programming.
    Returns ``(u, x, cost)``.

    Examples
    --------
    >>> u, x, J = lq_bound(np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.eye(1), np.zeros((1, 1)),
    ...                    np.eye(1), 1.0, [1.0, 0.0])
    >>> round(J, 6)        # u_0 = -1/2 splits the disturbance, u_1 = 0 (nothing after it is costed): 1/4 + 1/4
    0.5
    """
    A, B, G, Cy, Dy, Q = (np.atleast_2d(np.asarray(M, float)) for M in (A, B, G, Cy, Dy, Q))
    w = np.asarray(w, float).reshape(len(w), -1)
    N, n = len(w), A.shape[0]
    Qxx, Qxu, Quu = Cy.T @ Q @ Cy, Cy.T @ Q @ Dy, Dy.T @ Q @ Dy + r * np.eye(B.shape[1])
    P, p = np.zeros((n, n)), np.zeros(n)         # the cost-to-go after the last sample: none
    Ks, ks = [None] * N, [None] * N
    for k in range(N - 1, -1, -1):
        c = P @ (G @ w[k]) + p
        Hxx = Qxx + A.T @ P @ A
        Hux = Qxu.T + B.T @ P @ A
        Huu = Quu + B.T @ P @ B
        hx, hu = A.T @ c, B.T @ c
        K = np.linalg.solve(Huu, Hux)
        kk = np.linalg.solve(Huu, hu)
        Ks[k], ks[k] = K, kk
        P = Hxx - Hux.T @ K
        P = 0.5 * (P + P.T)
        p = hx - Hux.T @ kk
    x = np.zeros((N + 1, n))
    u = np.zeros((N, B.shape[1]))
    cost = 0.0
    for k in range(N):
        u[k] = -(Ks[k] @ x[k] + ks[k])
        y = Cy @ x[k] + Dy @ u[k]
        cost += float(y @ Q @ y + r * u[k] @ u[k])
        x[k + 1] = A @ x[k] + B @ u[k] + G @ w[k]
    return u, x, cost


def lq_check(params: Parameters, road: Road, *, weights: dict | None = None, force_weight: float = 1e-8,
             settings: BoundSettings | None = None) -> dict:
    """The bound's NLP machinery against theory: on the linear ideal-force car (seed 5.3, bilateral tyre,
    no stops) with a quadratic cost ``sum_k (acc^2 + q_travel travel^2 + q_tyre F_tyre^2 + r F^2)`` over
    the samples and the whole road known, the same collocation NLP and ipopt against the exact
    non-causal LQ optimum of the ZOH-discretised car (:func:`lq_bound`).  Returns both costs, both force
    histories and the NLP's status."""
    from ..model.passive import IdealForceSuspension
    from ..synthesis.analysis import discretize

    settings = BoundSettings(warm_start=None) if settings is None else settings
    q = {"susp_travel": 1e3, "tyre_force_dyn": 1e-5, **(weights or {})}
    plant = IdealForceSuspension(params, tyre_contact="bilateral")
    dt, N = road.dt, len(road.t) - 1
    tr = collocation_nlp(plant, N, dt, settings.degree, settings.subintervals)
    n, nu, stage = tr["n"], tr["nu"], tr["stage"]
    Y, U = tr["Y"], tr["U"]
    J = ca.sumsqr(Y[0, :]) + q["susp_travel"] * ca.sumsqr(Y[1, :]) + q["tyre_force_dyn"] * ca.sumsqr(Y[2, :]) \
        + force_weight * ca.sumsqr(U)
    scale = np.asarray(plant.state_scale, float)
    z0 = plant.reference.x / scale
    lbw, ubw = np.full(stage * N + n, -np.inf), np.full(stage * N + n, np.inf)
    lbw[:n], ubw[:n] = z0, z0
    neq = tr["g_eq"].numel()
    w0 = np.r_[np.tile(np.r_[z0, np.zeros(nu), np.tile(z0, settings.degree * settings.subintervals)], N), z0]
    solver = ca.nlpsol("lq_check", "ipopt", {"x": tr["w"], "p": tr["v"], "f": J, "g": tr["g_eq"]},
                       {"ipopt": {"tol": 1e-10, "print_level": settings.print_level, "sb": "yes",
                                  "linear_solver": settings.linear_solver},
                        "print_time": False})
    sol = solver(x0=w0, p=road.velocity[:N][None, :], lbx=lbw, ubx=ubw, lbg=np.zeros(neq), ubg=np.zeros(neq))
    w = np.asarray(sol["x"]).ravel()
    u_nlp = w[:stage * N].reshape(N, stage)[:, n]
    Gd = discretize(plant, dt=dt)
    rows = [list(Gd.output_labels).index(k) for k in ("body_acc", "susp_travel", "tyre_force_dyn")]
    i_f, i_r = list(Gd.input_labels).index("actuator_force"), list(Gd.input_labels).index("road_velocity")
    Q = np.diag([1.0, q["susp_travel"], q["tyre_force_dyn"]])
    Cy, Dy = Gd.C[rows], Gd.D[rows][:, [i_f]]
    u_lq, _, J_lq = lq_bound(Gd.A, Gd.B[:, [i_f]], Gd.B[:, [i_r]], Cy, Dy, Q, force_weight, road.velocity[:N])
    return {"cost_nlp": float(sol["f"]), "cost_lq": J_lq, "u_nlp": u_nlp, "u_lq": u_lq.ravel(),
            "status": str(solver.stats().get("return_status"))}
