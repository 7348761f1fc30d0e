"""Linear MPC on the residualised, scaled model: the runtime controller around its QP (:mod:`hasctl.synthesis.mpc_qp`).

Model: the LQR's design model (:func:`hasctl.synthesis.lq.lq_design`: scaled, residualised) discretised
at the MPC sample time ``ts`` (default 5 ms, a multiple of the loop's ``dt``); the command is held for
``ts``.  Cost over the horizon ``N``: the LQR's Bryson stage cost (outputs and command, with the
cross term) plus the terminal cost ``x_N' P x_N`` with P from the DARE, so that without active
constraints the first move *is* the discrete LQR move (``tests/test_mpc.py`` holds it to 1e-6).

Constraints: ``|u| <= 1`` (hard, the spool stroke); suspension travel within ``+-travel_budget``
(default 80 % of the half stroke, :func:`~hasctl.synthesis.mpc_qp.travel_budget`), dynamic tyre load
above ``-(1 - margin)`` of the static load (no lift-off) and the chamber pressures between the vapour
pressure and the relief setting — all soft, with slacks priced by an exact (L1) penalty plus a small
quadratic term, so the QP is always feasible.

Every solution is checked by its KKT residual (stationarity, primal feasibility, complementarity);
a solver failure, a residual above ``kkt_tol`` or an exceeded time budget falls back to the LQR move,
and ``info["fallbacks"]`` counts such steps.  ``mpc`` does not preview the road; ``mpc-preview``
(``preview=True``) adds the road velocity a preview sensor sees over the horizon (the road ahead at
the vehicle's speed, averaged over each MPC interval) to the prediction, and with ``preview_tail``
the road beyond the horizon to the terminal cost: with the road known there, the cost-to-go at x_N of
the unconstrained LQ problem is ``x'Px + 2 x's_N`` with ``s_N = sum_j (Ac')^(j+1) P E w_(N+j)``,
``Ac = Phi - Gam K`` (LQ preview control, Tomizuka 1975), so the QP stays 20 moves long while the
controller previews ``horizon * ts + preview_tail`` seconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..model.plant import Plant
from .mpc_qp import (MPCProblem, MPCSettings, checked_preview_road, kkt_residual, previewed_road, quiet_stdout,
                     samples_per_move)

__all__ = ["LinearMPC", "MPCProblem", "MPCSettings", "checked_preview_road", "kkt_residual", "previewed_road",
           "samples_per_move"]


@dataclass
class LinearMPC:
    """Linear MPC in the loop's protocol: ``reset()``, ``step(t, m) -> u`` (measures the full state)."""

    plant: Plant
    dt: float
    limits: dict
    command_limit: float = 1.0
    settings: MPCSettings = field(default_factory=MPCSettings)
    name: str = "mpc"
    preview: bool = False
    #: where the prediction model is linearised (None: the reference equilibrium; a QuasiLinearPoint:
    #: the Jacobians averaged over the closed loop's states, :func:`hasctl.model.operating.quasilinear_point`)
    op: object = None
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        s = self.settings
        self.problem = MPCProblem(self.plant, dt=self.dt, limits=self.limits, command_limit=self.command_limit,
                                  settings=s, preview=self.preview, name=self.name, op=self.op)
        q = self.problem
        self.settings = s = q.settings                      # the travel budget resolved
        self.every, self.measurements, self.commands = q.every, q.measurements, q.commands
        H, A = q.qp_constants["h"], q.qp_constants["a"]
        self._qp_sparsity = {"h": ca.DM(H).sparsity(), "a": ca.DM(A).sparsity()}
        # the constant matrices as CasADi DMs once: converting numpy arrays on every call cost about
        # 0.8 ms, more than the solve (benchmarks/mpc_speed.py)
        self._Hdm, self._Adm = ca.DM(H), ca.DM(A)
        self._road = None
        self.info = {"limits": dict(self.limits), "command_limit": self.command_limit, "settings": s,
                     "fallbacks": 0, "solves": 0, "solve_times": [], "kkt_max": 0.0, "active_travel": 0,
                     "lqr_gain_scaled": q.lqr_gain, "substeps": 8}
        self.reset()

    def linear_equivalent(self):
        """The unconstrained MPC, for linear analysis: the LQR of the same weights at the MPC's sample
        time ``ts`` (its move is held for ``ts``; without active constraints the move is this LQR's,
        ``tests/test_mpc.py``).  The road preview, a feedforward, is not in it."""
        from .lq import bryson_lqr

        return bryson_lqr(self.plant, dt=self.settings.ts, limits=self.limits, command_limit=self.command_limit,
                          op=self.op, name=f"{self.name} (unconstrained: LQR at {self.settings.ts * 1e3:g} ms)")

    def _new_solver(self) -> None:
        """A fresh QP solver: qpOASES keeps its working set between calls, so a run that reused the last
        run's solver would differ from a first run in the last digits (``reset`` makes runs repeatable)."""
        s = self.settings
        opts = {"printLevel": "none", "error_on_fail": False} if s.solver == "qpoases" else {"error_on_fail": False}
        with quiet_stdout():       # qpOASES prints its banner on stdout, which --json must keep clean
            self._solver = ca.conic("mpc_qp", s.solver, self._qp_sparsity, opts)

    # --- protocol ------------------------------------------------------------------------------
    def reset(self) -> None:
        self._new_solver()
        self._k = 0
        self._u = np.zeros(1)
        self._z0 = None
        self.info.update(fallbacks=0, solves=0, solve_times=[], kkt_max=0.0, active_travel=0)

    def _x0(self, m):
        return self.problem.x0(m)

    wants_road = property(lambda self: self.preview)

    def set_road(self, road) -> None:
        """The road a preview sensor sees (``mpc-preview``); the engine calls it before the run."""
        self._road = checked_preview_road(road, self.dt, "MPC")

    def _preview(self, t: float) -> np.ndarray:
        """Previewed (scaled) road velocities over the horizon and its tail, one per MPC interval."""
        q = self.problem
        return previewed_road(self._road if self.preview else None, t, self.dt, q.preview_moves, self.every) / q.road_scale

    def solve(self, x0: np.ndarray, v: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
        """First move (scaled) and solver data for the scaled design state ``x0`` and previewed
        (scaled) road velocities ``v`` over the horizon (default none)."""
        q = self.problem.qp(x0, v)
        g, uba, lba = q["g"], q["uba"], q["lba"]
        N = self.settings.horizon
        args = {"h": self._Hdm, "g": g, "a": self._Adm, "lba": lba, "uba": uba, "lbx": q["lbx"], "ubx": q["ubx"]}
        if self._z0 is not None:
            args["x0"] = self._z0
        t0 = time.perf_counter()
        if self.info.get("solves", 0) == 0:
            with quiet_stdout():
                sol = self._solver(**args)
        else:
            sol = self._solver(**args)
        dt = time.perf_counter() - t0
        z = np.asarray(sol["x"]).ravel()
        kkt = kkt_residual(q["h"], g, q["a"], lba, uba, q["lbx"], q["ubx"], z,
                           np.asarray(sol["lam_a"]).ravel(), np.asarray(sol["lam_x"]).ravel())
        ok = bool(self._solver.stats()["success"]) and np.all(np.isfinite(z))
        return z, {"time": dt, "kkt": kkt, "success": ok, "slack_travel": float(np.max(z[N:2 * N]))}

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        if self._k % self.every == 0:
            x0 = self._x0(m)
            z, st = self.solve(x0, self._preview(t))
            self.info["solves"] += 1
            self.info["solve_times"].append(st["time"])
            self.info["kkt_max"] = max(self.info["kkt_max"], st["kkt"] if np.isfinite(st["kkt"]) else np.inf)
            N = self.settings.horizon
            if st["success"] and st["kkt"] <= self.problem.kkt_tolerance(x0) \
                    and (self.settings.time_budget is None or st["time"] <= self.settings.time_budget):
                u = z[0]
                self._z0 = np.concatenate([z[1:N], z[N - 1:N], z[N:]])        # shifted warm start
                self.info["active_travel"] += int(st["slack_travel"] > 1e-9)
            else:
                u = self.problem.lqr_move(x0)                                 # LQR fallback
                self.info["fallbacks"] += 1
                self._z0 = None
            self._u = np.array([self.problem.valve_command(u, m)])
        self._k += 1
        return self._u.copy()
