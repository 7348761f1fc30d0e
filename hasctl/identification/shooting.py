"""Multiple shooting on the full nonlinear plant: the fit's NLP, its derivatives, and the sensitivities.

The unknowns are the fitted parameters as log-ratios to the prior, ``s_i = ln(theta_i / theta_i,prior)``
(scale-free, and a parameter stays positive), one additive offset per offset signal (a sensor's zero, in
units of its noise), and the plant's scaled state at every sample of every record.  The records' samples
are the shooting nodes: each interval is the simulator's own integration, ``substeps`` L-stable ROS2 steps
of :func:`hasctl.simulation.integrators.rosenbrock_step_parametric` with the recorded inputs held, so the
stiff supply node and the 610 Hz line modes are damped as in every simulation.  The NLP

    min 1/2 sum_k sum_j ((y_j(z_k, u_k, theta) - y0_j - y_meas,jk) / sigma_j + b_j)^2
    s.t. z_k+1 = Phi(z_k, u_k, theta)    for every interval of every record

(``y0``: the prior's rest value of a deviation output, as the plant subtracts it) is solved by ipopt with
the constrained Gauss-Newton Hessian ``J_r' J_r`` (the residuals' Jacobian; the
constraints' curvature left out, as Bock's multiple shooting does), which converges in about ten
iterations where the exact Hessian's ten-fold cost per iteration buys nothing.  The constraints' Jacobian
is assembled from one compiled function that returns each interval's ``Phi`` with its Jacobians in the
state and in up to :data:`MAX_FIT` parameters (which ones is an input, so one library serves every
choice), compiled once per plant model and cached (:mod:`hasctl.jit`).

:func:`sensitivities` propagates ``dz_k / d(z_0, s)`` along a trajectory, ``S_k+1 = A_k S_k + [0, B_k]``,
for the Fisher information of the parameters with the initial states and the offsets as nuisances.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..jit import compiled
from ..model.parametric import SAFE_INDEX, THETA_NAMES, model_key, output_offsets, parametric_model
from ..simulation.integrators import ros2

__all__ = ["MAX_FIT", "SUBSTEP", "ShootingModel", "shooting_model", "solve", "sensitivities", "simulate", "width_for",
           "selection"]

#: the widths of the compiled Jacobians (parameters per interval function); a fit takes the narrowest that holds
#: its fields, and the widest is the most one fit estimates at once
WIDTHS = (4, 8)
MAX_FIT = WIDTHS[-1]
#: the longest integration substep [s]: the closed-loop simulator's (8 substeps of a 1 ms sample)
SUBSTEP = 0.125e-3
#: substeps that share one Rosenbrock Jacobian: all of an interval's (ROS2 is a W-method, second order for any
#: Jacobian).  The interval's Jacobian in the state then costs half as much, and the fits are the simulator's
#: (one Jacobian per substep) to two decimals of their standardised errors (tools/identification_study.py)
JACOBIAN_EVERY = 8
_CACHE: dict = {}


def width_for(nfit: int) -> int:
    """The narrowest compiled width (:data:`WIDTHS`) that holds ``nfit`` parameters."""
    return next(w for w in WIDTHS if w >= nfit)


def selection(fields) -> np.ndarray:
    """``E``: the run-time vector's rows of ``fields`` (numeric fields of Parameters), ``len(theta) x width``."""
    E = np.zeros((SAFE_INDEX + 1, width_for(len(fields))))
    for j, f in enumerate(fields):
        E[THETA_NAMES.index(f), j] = 1.0
    return E


@dataclass(frozen=True)
class ShootingModel:
    """One plant model's compiled interval functions (module docstring).

    ``step(z, u, s, t0, E, dt) -> z+`` and ``step_jac(...) -> (z+, dz+/dz, dz+/ds)`` with ``theta =
    t0 * exp(E s)`` (``E``: ``len(t0) x width`` selection); ``observe(z, u, s, t0, E) -> (y, dy/dz,
    dy/ds)``: the plant's raw outputs (before the reference offsets) and their Jacobians.
    """

    plant: object
    substeps: int
    width: int
    step: ca.Function
    step_jac: ca.Function
    observe: ca.Function

    @property
    def scale(self) -> np.ndarray:
        return np.asarray(self.plant.state_scale, float)

    @property
    def n(self) -> int:
        return len(self.plant.state_names)


def shooting_model(plant, *, dt: float, nfit: int = MAX_FIT) -> ShootingModel:
    """The compiled interval functions for ``plant``'s model at the sample time ``dt``, for ``nfit`` fitted
    parameters (cached)."""
    substeps = max(1, math.ceil(dt / SUBSTEP - 1e-9))
    width = width_for(nfit)
    key = (model_key(plant), substeps, width, JACOBIAN_EVERY, tuple(plant.state_scale))
    if key in _CACHE:
        return dataclasses.replace(_CACHE[key], plant=plant)
    pm = parametric_model(plant)
    n, nu, nt = len(plant.state_names), len(plant.input_names), SAFE_INDEX + 1
    scale = ca.DM(plant.state_scale)
    z, u, s = ca.SX.sym("z", n), ca.SX.sym("u", nu), ca.SX.sym("s", width)
    t0, E, h = ca.SX.sym("t0", nt), ca.SX.sym("E", nt, width), ca.SX.sym("dt")
    theta = t0 * ca.exp(ca.mtimes(E, s))
    zn = ros2(lambda zz: pm.rhs(scale * zz, u, theta) / scale, z, [u, s, t0, E], dt=h, substeps=substeps,
               jacobian_every=JACOBIAN_EVERY)
    tag = f"{plant.name}_{substeps}" + ("" if width == MAX_FIT else f"_w{width}") + (
        "" if JACOBIAN_EVERY == 1 else f"_j{JACOBIAN_EVERY}")
    step = ca.Function(f"id_step_{tag}", [z, u, s, t0, E, h], [zn])
    step_jac = ca.Function(f"id_step_jac_{tag}", [z, u, s, t0, E, h], [zn, ca.jacobian(zn, z), ca.jacobian(zn, s)])
    y = pm.outputs(scale * z, u, theta)[: len(plant.output_names)]
    observe = ca.Function(f"id_observe_{plant.name}_w{width}", [z, u, s, t0, E], [y, ca.jacobian(y, z), ca.jacobian(y, s)])
    m = ShootingModel(plant=plant, substeps=substeps, width=width, step=compiled(step, flags=("-O1",)),
                      step_jac=compiled(step_jac, flags=("-O1",)), observe=observe)
    _CACHE[key] = m
    return m


@dataclass(frozen=True)
class Problem:
    """What one fit solves: the model, the records as arrays, the weights and the selections."""

    model: ShootingModel
    theta0: np.ndarray            # the prior car's run-time vector
    E: np.ndarray                 # nt x model.width selection of the fitted fields
    nfit: int
    lower: np.ndarray             # bounds on s
    upper: np.ndarray
    inputs: tuple                 # per record: (N, nu) held inputs
    measured: tuple               # per record: (N, ny) measurements, SI
    rows: np.ndarray              # the measured outputs' indices in plant.output_names
    sigma: np.ndarray             # (ny,) noise per measured output, SI
    offset_rows: np.ndarray       # (ny, nb) the offset each measured output carries (0/1)
    dt: float

    @property
    def nb(self) -> int:
        return self.offset_rows.shape[1]

    def pad(self, s) -> np.ndarray:
        out = np.zeros(self.model.width)
        out[: self.nfit] = s
        return out


def simulate(problem: Problem, s, z0_list) -> list[np.ndarray]:
    """Each record's scaled state trajectory ``(N, n)`` from ``z0`` with the parameters ``s``."""
    m, sp = problem.model, problem.pad(s)
    out = []
    for U, z0 in zip(problem.inputs, z0_list):
        Z = np.empty((len(U), m.n))
        Z[0] = z0
        F = _accumulated(m.step, len(U) - 1)
        Z[1:] = np.asarray(F(z0, U[:-1].T, sp, problem.theta0, problem.E, problem.dt)).T
        out.append(Z)
    return out


@functools.lru_cache(maxsize=16)
def _accumulated(step: ca.Function, n: int) -> ca.Function:
    return step.mapaccum(n)


def _offsets_model(problem: Problem) -> np.ndarray:
    return output_offsets(problem.model.plant)[problem.rows]


def solve(problem: Problem, Z_init: list[np.ndarray], *, s0=None, max_iter: int = 100, tol: float = 1e-6,
          verbose: bool = False) -> dict:
    """Solve the NLP (module docstring) from the state guesses ``Z_init`` (each ``(N, n)``, scaled).

    Returns ``{"s", "b", "Z", "cost", "iterations", "status", "success", "seconds"}``.
    """
    m, p, nb, n = problem.model, problem.nfit, problem.nb, problem.model.n
    ny = len(problem.rows)
    Ns = [len(U) for U in problem.inputs]
    nw = p + nb + n * sum(Ns)
    w = ca.MX.sym("w", nw)
    s = w[:p]
    b = w[p: p + nb]
    W = m.width
    s_full = ca.vertcat(s, ca.DM.zeros(W - p)) if p < W else s
    t0, E, dt = ca.DM(problem.theta0), ca.DM(problem.E), problem.dt
    sig, P = ca.DM(problem.sigma), ca.DM(problem.offset_rows)
    off = _offsets_model(problem)
    g_parts, r_parts = [], []
    jg_trip, jr_trip = ([], []), ([], [])               # (rows, cols) per block; the values in jg_vals, jr_vals
    jg_vals, jr_vals = [], []
    g_row = r_row = 0
    col = p + nb
    for U, Y, N in zip(problem.inputs, problem.measured, Ns):
        Z = ca.reshape(w[col: col + n * N], n, N)
        Uk = ca.DM(U[:-1].T)
        _, A, B = m.step_jac.map(N - 1)(Z[:, :-1], Uk, s_full, t0, E, dt)
        g_parts.append(ca.vec(m.step.map(N - 1)(Z[:, :-1], Uk, s_full, t0, E, dt) - Z[:, 1:]))
        y, Cz, Cs = m.observe.map(N)(Z, ca.DM(U.T), s_full, t0, E)
        y = y[problem.rows.tolist(), :]
        r = (y - ca.repmat(ca.DM(off), 1, N) - ca.DM(Y.T)) / ca.repmat(sig, 1, N) + ca.repmat(ca.mtimes(P, b), 1, N)
        r_parts.append(ca.vec(r))
        # constraint Jacobian: block rows of n per interval
        k = np.arange(N - 1)
        rr, cc = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")      # A_k[i, j]: A is n x (n (N-1))
        _block(jg_trip, jg_vals, A, rows=g_row + k[:, None, None] * n + rr, cols=col + k[:, None, None] * n + cc,
               layout=(n, n, N - 1))
        if p:
            rr, cc = np.meshgrid(np.arange(n), np.arange(p), indexing="ij")
            _block(jg_trip, jg_vals, _cols(B, N - 1, p, W),
                   rows=g_row + k[:, None, None] * n + rr, cols=0 * k[:, None, None] + cc, layout=(n, p, N - 1))
        ident = g_row + np.arange(n * (N - 1))
        jg_trip[0].append(ident), jg_trip[1].append(col + n + np.arange(n * (N - 1)))
        jg_vals.append(ca.DM(-np.ones(n * (N - 1))))
        # residual Jacobian: block rows of ny per node
        k = np.arange(N)
        rows = problem.rows.tolist()
        rr, cc = np.meshgrid(np.arange(ny), np.arange(n), indexing="ij")
        _block(jr_trip, jr_vals, Cz[rows, :] / ca.repmat(sig, 1, n * N), rows=r_row + k[:, None, None] * ny + rr,
               cols=col + k[:, None, None] * n + cc, layout=(ny, n, N))
        if p:
            rr, cc = np.meshgrid(np.arange(ny), np.arange(p), indexing="ij")
            _block(jr_trip, jr_vals, _cols(Cs[rows, :], N, p, W) / ca.repmat(sig, 1, p * N),
                   rows=r_row + k[:, None, None] * ny + rr, cols=0 * k[:, None, None] + cc, layout=(ny, p, N))
        if nb:
            ii, jj = np.nonzero(problem.offset_rows)
            rows = (r_row + k[:, None] * ny + ii[None, :]).ravel()
            jr_trip[0].append(rows), jr_trip[1].append(np.tile(p + jj, N))
            jr_vals.append(ca.DM(np.ones(rows.size)))
        g_row += n * (N - 1)
        r_row += ny * N
        col += n * N
    g, r = ca.vertcat(*g_parts), ca.vertcat(*r_parts)
    Jg = _assemble(jg_trip, jg_vals, (g_row, nw))
    Jr = _assemble(jr_trip, jr_vals, (r_row, nw))
    f = 0.5 * ca.sumsqr(r)
    pp, lf, lg = ca.MX.sym("p", 0), ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g_row)
    opts = {"jac_g": ca.Function("jac_g", [w, pp], [g, Jg], ["x", "p"], ["g", "jac_g_x"]),
            "grad_f": ca.Function("grad_f", [w, pp], [f, ca.mtimes(Jr.T, r)], ["x", "p"], ["f", "grad_f_x"]),
            "hess_lag": ca.Function("hess_lag", [w, pp, lf, lg], [ca.triu(lf * ca.mtimes(Jr.T, Jr))],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
            "ipopt.print_level": 5 if verbose else 0, "print_time": bool(verbose), "ipopt.sb": "yes",
            "ipopt.max_iter": int(max_iter), "ipopt.tol": float(tol), "calc_lam_p": False, "no_nlp_grad": True}
    solver = ca.nlpsol("identify", "ipopt", {"x": w, "f": f, "g": g}, opts)
    x0 = np.concatenate([np.zeros(p) if s0 is None else np.asarray(s0, float), np.zeros(nb),
                         *[Zi.ravel() for Zi in Z_init]])
    lbx = np.full(nw, -np.inf)
    ubx = np.full(nw, np.inf)
    lbx[:p], ubx[:p] = problem.lower, problem.upper
    t_start = time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
    stats = solver.stats()
    x = np.asarray(sol["x"]).ravel()
    Zs, col = [], p + nb
    for N in Ns:
        Zs.append(x[col: col + n * N].reshape(N, n))
        col += n * N
    return {"s": x[:p], "b": x[p: p + nb], "Z": Zs, "cost": float(sol["f"]), "iterations": int(stats["iter_count"]),
            "status": str(stats["return_status"]), "success": bool(stats["success"]),
            "seconds": time.perf_counter() - t_start}


def _cols(C, N, p, width):
    """The first ``p`` of every ``width`` columns of a mapped ``(rows, width N)`` output, as ``(rows, p N)``."""
    return C[:, [j for kk in range(N) for j in range(kk * width, kk * width + p)]]


def _block(trip, vals, M, *, rows, cols, layout):
    """Nonzeros of a mapped ``(a, b N)`` MX output (block k = columns ``k b .. (k+1) b``) at ``rows, cols``
    (arrays ``(N, a, b)``)."""
    a, bcols, N = layout
    trip[0].append(np.broadcast_to(rows, (N, a, bcols)).ravel())
    trip[1].append(np.broadcast_to(cols, (N, a, bcols)).ravel())
    # M[i, k b + j] in column-major vec: index (k b + j) a + i; ordered (k, i, j)
    k, i, j = np.meshgrid(np.arange(N), np.arange(a), np.arange(bcols), indexing="ij")
    vals.append(ca.vec(M)[((k * bcols + j) * a + i).ravel().tolist()])


def _assemble(trip, vals, shape) -> ca.MX:
    rows = np.concatenate(trip[0]).astype(np.int64)
    cols = np.concatenate(trip[1]).astype(np.int64)
    v = ca.vertcat(*vals)
    order = np.lexsort((rows, cols))
    sp = ca.Sparsity.triplet(shape[0], shape[1], rows[order].tolist(), cols[order].tolist())
    if sp.nnz() != len(rows):
        raise RuntimeError("identification: duplicate Jacobian entries")
    return ca.MX(sp, v[order.tolist()])


def sensitivities(problem: Problem, s, b, Zs) -> tuple[np.ndarray, list[np.ndarray]]:
    """The weighted residuals' Jacobian in ``(z_0 of each record, s, b)`` and each record's weighted
    residuals ``(N, ny)`` at ``s, b, Zs``.

    Each record's ``dz_k / d(z_0, s)`` is propagated with the intervals' Jacobians (module docstring).
    """
    m, p, nb, n = problem.model, problem.nfit, problem.nb, problem.model.n
    sp = problem.pad(s)
    nrec = len(Zs)
    ncol = n * nrec + p + nb
    J_blocks, r_blocks = [], []
    off = _offsets_model(problem)
    for e, (U, Y, Z) in enumerate(zip(problem.inputs, problem.measured, Zs)):
        N = len(U)
        _, A, B = (np.asarray(v) for v in m.step_jac.map(N - 1)(Z[:-1].T, U[:-1].T, sp, problem.theta0, problem.E,
                                                                  problem.dt))
        y, Cz, Cs = (np.asarray(v) for v in m.observe.map(N)(Z.T, U.T, sp, problem.theta0, problem.E))
        S = np.zeros((n, n + p))
        S[:, :n] = np.eye(n)
        J = np.zeros((N, len(problem.rows), ncol))
        for k in range(N):
            Czk = Cz[problem.rows, k * n:(k + 1) * n]
            Csk = Cs[problem.rows, k * m.width: k * m.width + p]
            Jk = Czk @ S
            Jk[:, n:] += Csk
            J[k][:, e * n:(e + 1) * n] = Jk[:, :n]
            J[k][:, n * nrec: n * nrec + p] = Jk[:, n:]
            if k < N - 1:
                Ak = A[:, k * n:(k + 1) * n]
                Bk = B[:, k * m.width: k * m.width + p]
                S = Ak @ S
                S[:, n:] += Bk
        J /= problem.sigma[None, :, None]
        J[:, :, n * nrec + p:] = problem.offset_rows[None, :, :]
        resid = (y[problem.rows].T - off[None, :] - Y) / problem.sigma[None, :] + problem.offset_rows @ np.asarray(b)
        J_blocks.append(J.reshape(-1, ncol))
        r_blocks.append(resid)
    return np.vstack(J_blocks), r_blocks
