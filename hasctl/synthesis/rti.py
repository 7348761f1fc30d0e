"""Real-time iteration (RTI) for :class:`~hasctl.synthesis.nonlinear_mpc.NonlinearMPC` (``solver="rti"``).

One Gauss-Newton SQP step of the multiple-shooting NLP per move (Diehl, Bock & Schlöder, "A real-time
iteration scheme for nonlinear optimization in optimal feedback control", SIAM J. Control Optim.
43, 2005), at the shifted previous plan:

1. linearise the RK4 step ``z+ = F(z, u, v)`` and the stage residuals ``r(z, u, v)`` (the stage cost
   is ``|r|^2``) along the guess ``(z_k, u_k)``, all stages in one CasADi call (``Function.map``);
   the guess's shooting gaps ``F(z_k, u_k) - z_(k+1)`` stay in the linear model (multiple shooting);
2. condense the states out (``dz_(k+1) = A_k dz_k + B_k du_k + gap_k``, ``dz_0`` = the measured state
   minus the guess's) and build the Gauss-Newton QP in the moves and the travel slacks: the terminal
   cost ``z_N' P z_N`` exactly (with road preview beyond the horizon, ``+ 2 s' z_N``, ``s = T w_tail``
   the LQ preview term), ``|u| <= 1`` hard, the travel budget soft (exact penalty) as in the NLP;
3. solve the dense QP with qpOASES and check its KKT residual (a failed check: the LQR fallback).

With a cost schedule (``rough``: the NMPC's rough-road cost, :class:`~hasctl.synthesis.nonlinear_mpc.CostSchedule`)
the stage weights, the terminal weight and the fallback gain are blended by the move's ``blend`` ``a``:
``W(a) = (1 - a) W + a W_rough`` (the residual rows scaled by ``sqrt(1 - a + a W_rough / W)``),
``P(a) = (1 - a) P + a P_rough``, ``K(a) = (1 - a) K + a K_rough``.

The plan (moves and predicted states) is kept for the next move's guess.  With the same cost and
constraints as the ipopt NLP, a converged RTI is that NLP's solution; in closed loop it does one step
per move, which is what makes it real time.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..jit import compiled
from .mpc_qp import kkt_residual, quiet_stdout

__all__ = ["RTISolver"]


class RTISolver:
    """The condensed Gauss-Newton QP of one RTI step (see the module).

    ``F(z, u, v)`` the discrete model and ``resid(z, u, v)`` the stage residuals (CasADi Functions of
    the scaled state), ``P`` the terminal weight, ``travel`` the row giving the travel [budget units]
    from the scaled state, ``budget``, ``penalty`` and ``horizon`` as the NLP's; ``tail`` (``n x L``) maps
    the road previewed beyond the horizon to the terminal cost's linear term ``s`` (none by default);
    ``rough`` (optional) the rough-road cost of a schedule: ``{"q2": W_rough / W per residual row, "P": P_rough,
    "K": K_rough}`` (module docstring).
    """

    def __init__(self, *, F: ca.Function, resid: ca.Function, P: np.ndarray, travel: np.ndarray, budget: float,
                 penalty: float, horizon: int, kkt_tol: float = 1e-6, tail: np.ndarray | None = None,
                 rough: dict | None = None):
        N, n = horizon, F.size1_in(0)
        self.N, self.n, self.P, self.budget, self.penalty, self.kkt_tol = N, n, np.asarray(P), budget, penalty, kkt_tol
        self.tail = np.zeros((n, 0)) if tail is None else np.asarray(tail, float).reshape(n, -1)
        self.rough = None if rough is None else {"q2": np.asarray(rough["q2"], float).ravel(),
                                                 "P": np.asarray(rough["P"], float), "K": np.asarray(rough["K"], float)}
        if self.rough is not None and self.tail.shape[1]:
            raise ValueError("a cost schedule with road preview beyond the horizon is not supported")
        self.travel = np.asarray(travel, float).reshape(1, n)
        z, u, v = ca.SX.sym("z", n), ca.SX.sym("u"), ca.SX.sym("v")
        zn, r = F(z, u, v), resid(z, u, v)
        lin = ca.Function("lin", [z, u, v], [zn, ca.jacobian(zn, z), ca.jacobian(zn, u), r, ca.jacobian(r, z),
                                             ca.jacobian(r, u)])
        self._lin_sx = lin
        self._F_sx = ca.Function("F", [z, u, v], [zn])
        self._lin = compiled(lin.map(N))          # gcc-compiled and cached (hasctl.jit): 10x the CasADi VM
        self.nr = r.shape[0]
        nz = N + (N - 1)                                       # moves, then slacks of stages 1..N-1
        na = 2 * (N - 1)
        sp_h, sp_a = ca.Sparsity.dense(nz, nz), ca.Sparsity.dense(na, nz)
        with quiet_stdout():
            self._qp = ca.conic("rti_qp", "qpoases", {"h": sp_h, "a": sp_a},
                                {"printLevel": "none", "error_on_fail": False})

    def blended(self, blend: float) -> tuple[np.ndarray, np.ndarray]:
        """The residual rows' scale and the terminal weight at ``blend`` (ones and ``P`` without a schedule)."""
        if self.rough is None:
            return np.ones(self.nr), self.P
        a = float(blend)
        return np.sqrt((1.0 - a) + a * self.rough["q2"]), (1.0 - a) * self.P + a * self.rough["P"]

    def solve(self, z0: np.ndarray, zg: np.ndarray, ug: np.ndarray, v: np.ndarray, blend: float = 0.0) -> dict:
        """One RTI step from the measured scaled state ``z0`` at the guess ``zg`` ((N+1) x n), ``ug``
        (N), road ``v`` (N, then the tail's L) and the schedule's ``blend``; returns the new plan ``u``
        (N), ``z`` ((N+1) x n) and solver data."""
        N, n = self.N, self.n
        t0 = time.perf_counter()
        v = np.asarray(v, float)
        zn, A, B, r, Jz, Ju = (np.asarray(M) for M in self._lin(zg[:N].T, ug.reshape(1, N), v[:N].reshape(1, N)))
        A = A.reshape(n, N, n).transpose(1, 0, 2)              # map stacks the outputs horizontally
        B = B.T.reshape(N, n)
        Jz = Jz.reshape(self.nr, N, n).transpose(1, 0, 2)
        Ju = Ju.T.reshape(N, self.nr)
        rho, P = self.blended(blend)
        if self.rough is not None:
            r, Jz, Ju = rho[:, None] * r, rho[None, :, None] * Jz, rho[None, :] * Ju
        gaps = zn.T - zg[1:]
        # condensing: dz_k = Zk du + qk
        Z = np.zeros((N + 1, n, N))
        q = np.zeros((N + 1, n))
        q[0] = z0 - zg[0]
        for k in range(N):
            Z[k + 1] = A[k] @ Z[k]
            Z[k + 1][:, k] += B[k]
            q[k + 1] = A[k] @ q[k] + gaps[k]
        G = np.einsum("kri,kin->krn", Jz, Z[:N])                  # Gauss-Newton on the stage residuals
        G[np.arange(N), :, np.arange(N)] += Ju
        rk = r.T + np.einsum("kri,ki->kr", Jz, q[:N])
        H = np.einsum("krn,krm->nm", G, G)
        g = np.einsum("krn,kr->n", G, rk)
        zN = zg[N] + q[N]
        H += Z[N].T @ P @ Z[N]
        g += Z[N].T @ P @ zN
        if self.tail.shape[1]:
            g += Z[N].T @ (self.tail @ v[N:])                   # the previewed tail's 2 s' z_N
        nz = 2 * N - 1
        Hq = np.zeros((nz, nz))
        Hq[:N, :N] = 2.0 * H
        Hq[N:, N:] = 2.0 * np.eye(N - 1)                        # the NLP's slack cost: penalty s + s^2
        gq = np.concatenate([2.0 * g, self.penalty * np.ones(N - 1)])
        T = np.einsum("i,kin->kn", self.travel[0], Z[1:N])       # travel of dz_k, k = 1..N-1
        t_hat = (zg[1:N] + q[1:N]) @ self.travel[0]
        I = np.eye(N - 1)
        Aq = np.block([[T, -I], [-T, -I]])
        uba = np.concatenate([self.budget - t_hat, self.budget + t_hat])
        lba = -np.inf * np.ones_like(uba)
        lbx = np.concatenate([-1.0 - ug, np.zeros(N - 1)])
        ubx = np.concatenate([1.0 - ug, np.inf * np.ones(N - 1)])
        args = {"h": Hq, "g": gq, "a": Aq, "lba": lba, "uba": uba, "lbx": lbx, "ubx": ubx}
        sol = self._qp(**args)
        w = np.asarray(sol["x"]).ravel()
        kkt = kkt_residual(Hq, gq, Aq, lba, uba, lbx, ubx, w, np.asarray(sol["lam_a"]).ravel(),
                           np.asarray(sol["lam_x"]).ravel())
        ok = bool(self._qp.stats()["success"]) and np.all(np.isfinite(w)) and \
            kkt <= self.kkt_tol * max(1.0, np.abs(gq[:N]).max())
        du = w[:N]
        z_plan = zg + q + np.einsum("kij,j->ki", Z, du)
        return {"u": ug + du, "z": z_plan, "success": ok, "kkt": kkt, "time": time.perf_counter() - t0}

    def step_functions(self, *, nm: int, xref: np.ndarray, sx: np.ndarray, idx, K: np.ndarray, name: str):
        """The RTI move as CasADi Functions for generated C (:mod:`hasctl.codegen.nmpc`), by the same
        arithmetic as :meth:`solve` and the controller's guess:

        * ``prep(m, v, plan_u, plan_z, has_plan, blend) -> (z0, ug, zg, H, g, A, uba, lbx, ubx, Z, q)``: the
          measured scaled state, the shifted plan (or zero moves simulated from ``z0``), the condensed
          QP (``lba = -inf``; ``Z`` the condensing matrices stacked, ``q`` the free responses);
        * ``post(z0, ug, zg, Z, q, H, g, A, uba, lbx, ubx, w, lam_x, lam_a, solved, blend) -> (u, ok, kkt,
          plan_u, plan_z)``: the KKT test of :func:`~hasctl.synthesis.mpc_qp.kkt_residual` (relative to the
          moves' linear term, as in :meth:`solve`), the first move (the LQR move ``-K z0`` when the check
          fails; ``K`` blended with the schedule's), clipped to [-1, 1], and the new plan.

        Every output is dense (generated C writes a matrix's structural zeros too).

        ``m`` is the plant's measured state, ``xref``, ``sx`` and ``idx`` map it to the scaled reduced
        state; ``v`` the previewed road over the horizon and its tail [m/s]; ``blend`` the cost schedule's
        (no effect without one).
        """
        N, n, L = self.N, self.n, self.tail.shape[1]
        MX = ca.MX
        m, v = MX.sym("m", nm), MX.sym("v", N + L)
        plan_u, plan_z, has_plan = MX.sym("plan_u", N), MX.sym("plan_z", n, N + 1), MX.sym("has_plan")
        blend = MX.sym("blend")
        z0 = (m[list(idx)] - xref) / sx
        F = self._F_sx
        # the guess: the plan shifted by one interval, or zero moves simulated from z0
        ug_shift = ca.vertcat(plan_u[1:], plan_u[N - 1])
        zg_shift = ca.horzcat(plan_z[:, 1:], F(plan_z[:, N], ug_shift[N - 1], v[N - 1]))
        cols = [z0]
        for k in range(N):
            cols.append(F(cols[-1], 0.0, v[k]))
        zg_roll = ca.horzcat(*cols)
        ug = ca.if_else(has_plan > 0.5, ug_shift, ca.DM.zeros(N), True)       # short-circuit: one branch runs
        zg = ca.if_else(has_plan > 0.5, zg_shift, zg_roll, True)
        zn, A, B, r, Jz, Ju = self._lin_sx.map(N)(zg[:, :N], ug.T, v[:N].T)
        P = ca.DM(self.P)
        if self.rough is not None:          # the schedule's blended stage rows and terminal weight
            rho = ca.sqrt((1.0 - blend) + blend * ca.DM(self.rough["q2"]))
            r, Jz, Ju = r * ca.repmat(rho, 1, N), Jz * ca.repmat(rho, 1, N * n), Ju * ca.repmat(rho, 1, N)
            P = (1.0 - blend) * P + blend * ca.DM(self.rough["P"])
        gaps = zn - zg[:, 1:]
        Zs, qs = [MX.zeros(n, N)], [z0 - zg[:, 0]]
        E = ca.DM.eye(N)
        for k in range(N):
            Ak = A[:, k * n:(k + 1) * n]
            Zs.append(ca.mtimes(Ak, Zs[k]) + ca.mtimes(B[:, k], E[k, :]))
            qs.append(ca.mtimes(Ak, qs[k]) + gaps[:, k])
        H, g = MX.zeros(N, N), MX.zeros(N)
        for k in range(N):
            Jzk = Jz[:, k * n:(k + 1) * n]
            G = ca.mtimes(Jzk, Zs[k]) + ca.mtimes(Ju[:, k], E[k, :])
            rk = r[:, k] + ca.mtimes(Jzk, qs[k])
            H += ca.mtimes(G.T, G)
            g += ca.mtimes(G.T, rk)
        zN = zg[:, N] + qs[N]
        H += ca.mtimes([Zs[N].T, P, Zs[N]])
        g += ca.mtimes([Zs[N].T, P, zN])
        if L:
            g += ca.mtimes(Zs[N].T, ca.mtimes(ca.DM(self.tail), v[N:]))
        Hq = ca.blockcat([[2.0 * H, MX.zeros(N, N - 1)], [MX.zeros(N - 1, N), 2.0 * ca.DM.eye(N - 1)]])
        gq = ca.vertcat(2.0 * g, self.penalty * ca.DM.ones(N - 1))
        trow = ca.DM(self.travel)
        T = ca.vertcat(*[ca.mtimes(trow, Zs[k]) for k in range(1, N)])
        t_hat = ca.vertcat(*[ca.mtimes(trow, zg[:, k] + qs[k]) for k in range(1, N)])
        I = ca.DM.eye(N - 1)
        Aq = ca.blockcat([[T, -I], [-T, -I]])
        uba = ca.vertcat(self.budget - t_hat, self.budget + t_hat)
        lbx = ca.vertcat(-1.0 - ug, ca.DM.zeros(N - 1))
        ubx = ca.vertcat(1.0 - ug, ca.inf * ca.DM.ones(N - 1))
        Zst = ca.horzcat(*Zs)                        # n x (N+1)N
        q = ca.horzcat(*qs)                          # n x (N+1)
        prep = ca.Function(f"{name}_prep", [m, v, plan_u, plan_z, has_plan, blend],
                           [ca.densify(e) for e in (z0, ug, zg, Hq, gq, Aq, uba, lbx, ubx, Zst, q)],
                           ["m", "v", "plan_u", "plan_z", "has_plan", "blend"],
                           ["z0", "ug", "zg", "H", "g", "A", "uba", "lbx", "ubx", "Z", "q"])
        # post
        nz, na = 2 * N - 1, 2 * (N - 1)
        z0s, ugs, zgs = MX.sym("z0", n), MX.sym("ug", N), MX.sym("zg", n, N + 1)
        Zss, qss = MX.sym("Z", n, (N + 1) * N), MX.sym("q", n, N + 1)
        Hs, gs, As = MX.sym("H", nz, nz), MX.sym("g", nz), MX.sym("A", na, nz)
        ubas, lbxs, ubxs = MX.sym("uba", na), MX.sym("lbx", nz), MX.sym("ubx", nz)
        w, lam_x, lam_a, solved = MX.sym("w", nz), MX.sym("lam_x", nz), MX.sym("lam_a", na), MX.sym("solved")
        blend_post = MX.sym("blend")
        kkt = _kkt_moves_bounded(Hs, gs, As, ubas, lbxs, ubxs, N, w, lam_a, lam_x)
        finite = ca.mmax(ca.fabs(w)) < 1e300             # false for a NaN as well
        ok = ca.logic_and(ca.logic_and(solved > 0.5, finite),
                          kkt <= self.kkt_tol * ca.fmax(1.0, ca.norm_inf(gs[:N])))
        du = w[:N]
        plan_z_new = zgs + qss + ca.horzcat(*[ca.mtimes(Zss[:, k * N:(k + 1) * N], du) for k in range(N + 1)])
        u_rti = ugs[0] + du[0]
        Kb = ca.DM(K).reshape((1, n))
        if self.rough is not None:
            Kb = (1.0 - blend_post) * Kb + blend_post * ca.DM(self.rough["K"]).reshape((1, n))
        u_lqr = -ca.mtimes(Kb, z0s)
        u = ca.fmin(ca.fmax(ca.if_else(ok, u_rti, u_lqr), -1.0), 1.0)
        post = ca.Function(f"{name}_post", [z0s, ugs, zgs, Zss, qss, Hs, gs, As, ubas, lbxs, ubxs, w, lam_x, lam_a,
                                            solved, blend_post],
                           [ca.densify(e) for e in (u, ok, kkt, ugs + du, plan_z_new)],
                           ["z0", "ug", "zg", "Z", "q", "H", "g", "A", "uba", "lbx", "ubx", "w", "lam_x", "lam_a",
                            "solved", "blend"], ["u", "ok", "kkt", "plan_u", "plan_z"])
        return prep, post


def _kkt_moves_bounded(H, g, A, uba, lbx, ubx, N, z, lam_a, lam_x):
    """:func:`~hasctl.synthesis.mpc_qp.kkt_residual` in CasADi symbols for the RTI QP: ``lba = -inf``,
    ``lbx`` finite, ``ubx`` finite on the ``N`` moves and infinite on the slacks after them."""
    az = ca.mtimes(A, z)
    ns = z.shape[0] - N
    stat = ca.norm_inf(ca.mtimes(H, z) + g + ca.mtimes(A.T, lam_a) + lam_x)
    gap_hi = ca.vertcat(ubx[:N] - z[:N], ca.MX.zeros(ns))        # an infinite bound cannot be active
    gap_lo = z - lbx
    prim = ca.fmax(ca.mmax(az - uba), ca.fmax(ca.mmax(-gap_lo), ca.mmax(-gap_hi)))
    comp_a = ca.mmax(ca.fabs(ca.if_else(lam_a > 0, lam_a * (uba - az), 0)))
    comp_x = ca.mmax(ca.fabs(ca.if_else(lam_x > 0, lam_x * gap_hi, -lam_x * gap_lo)))
    return ca.fmax(ca.fmax(stat, ca.fmax(prim, 0.0)), ca.fmax(comp_a, comp_x))
