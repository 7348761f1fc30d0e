"""Real-time iteration (RTI) for :class:`~hasctl.synthesis.nonlinear_mpc.NonlinearMPC` (``solver="rti"``).

One Gauss-Newton SQP step of the multiple-shooting NLP per move (Diehl, Bock & Schlöder, "A real-time
iteration scheme for nonlinear optimization in optimal feedback control", SIAM J. Control Optim.
43, 2005), at the shifted previous plan:

1. linearise the RK4 step ``z+ = F(z, u, v)`` and the stage residuals ``r(z, u, v)`` (the stage cost
   is ``|r|^2``) along the guess ``(z_k, u_k)``, all stages in one CasADi call (``Function.map``);
   the guess's shooting gaps ``F(z_k, u_k) - z_(k+1)`` stay in the linear model (multiple shooting);
2. condense the states out (``dz_(k+1) = A_k dz_k + B_k du_k + gap_k``, ``dz_0`` = the measured state
   minus the guess's) and build the Gauss-Newton QP in the moves and the travel slacks: the terminal
   cost ``z_N' P z_N`` exactly, ``|u| <= 1`` hard, the travel budget soft (exact penalty) as in the NLP;
3. solve the dense QP with qpOASES and check its KKT residual (a failed check: the LQR fallback).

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
    from the scaled state, ``budget``, ``penalty`` and ``horizon`` as the NLP's.
    """

    def __init__(self, *, F: ca.Function, resid: ca.Function, P: np.ndarray, travel: np.ndarray, budget: float,
                 penalty: float, horizon: int, kkt_tol: float = 1e-6):
        N, n = horizon, F.size1_in(0)
        self.N, self.n, self.P, self.budget, self.penalty, self.kkt_tol = N, n, np.asarray(P), budget, penalty, kkt_tol
        self.travel = np.asarray(travel, float).reshape(1, n)
        z, u, v = ca.SX.sym("z", n), ca.SX.sym("u"), ca.SX.sym("v")
        zn, r = F(z, u, v), resid(z, u, v)
        lin = ca.Function("lin", [z, u, v], [zn, ca.jacobian(zn, z), ca.jacobian(zn, u), r, ca.jacobian(r, z),
                                             ca.jacobian(r, u)])
        self._lin = compiled(lin.map(N))          # gcc-compiled and cached (hasctl.jit): 10x the CasADi VM
        self.nr = r.shape[0]
        nz = N + (N - 1)                                       # moves, then slacks of stages 1..N-1
        na = 2 * (N - 1)
        sp_h, sp_a = ca.Sparsity.dense(nz, nz), ca.Sparsity.dense(na, nz)
        with quiet_stdout():
            self._qp = ca.conic("rti_qp", "qpoases", {"h": sp_h, "a": sp_a},
                                {"printLevel": "none", "error_on_fail": False})

    def solve(self, z0: np.ndarray, zg: np.ndarray, ug: np.ndarray, v: np.ndarray) -> dict:
        """One RTI step from the measured scaled state ``z0`` at the guess ``zg`` ((N+1) x n), ``ug``
        (N), road ``v`` (N); returns the new plan ``u`` (N), ``z`` ((N+1) x n) and solver data."""
        N, n = self.N, self.n
        t0 = time.perf_counter()
        zn, A, B, r, Jz, Ju = (np.asarray(M) for M in self._lin(zg[:N].T, ug.reshape(1, N), v.reshape(1, N)))
        A = A.reshape(n, N, n).transpose(1, 0, 2)              # map stacks the outputs horizontally
        B = B.T.reshape(N, n)
        Jz = Jz.reshape(self.nr, N, n).transpose(1, 0, 2)
        Ju = Ju.T.reshape(N, self.nr)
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
        H += Z[N].T @ self.P @ Z[N]
        g += Z[N].T @ self.P @ zN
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
