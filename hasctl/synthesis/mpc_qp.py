"""The linear MPC's quadratic programme, built once: a pure builder with no solver and no state.

:class:`MPCProblem` condenses the prediction of the LQR's design model (:func:`hasctl.synthesis.lq.lq_design`:
scaled, residualised, discretised at the MPC sample time) over the horizon into one QP
``min z'Hz/2 + g'z``, ``A z <= uba``, ``lbx <= z <= ubx`` whose constant data it holds and whose
changing parts (``g``, ``uba``) it assembles for a measured state and a previewed road, in numpy or in
CasADi symbols from the same code.  The runtime controller (:class:`hasctl.synthesis.linear_mpc.LinearMPC`),
the C export (:mod:`hasctl.export.mpc`) and the solver benchmark all use it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
from dataclasses import dataclass
import os
import sys

import casadi as ca
import numpy as np
import scipy.linalg

from ..model.plant import Plant
from .lq import lq_design

__all__ = ["MPCProblem", "MPCSettings", "samples_per_move", "checked_preview_road", "previewed_road",
           "kkt_residual", "quiet_stdout", "travel_budget", "TRAVEL_BUDGET_FRACTION", "preview_tail"]

#: the default travel budget of the MPCs, as a fraction of the half stroke (the travel from the reference
#: extension to a stop): 140 mm on Table 10's 0.35 m stroke.  The budget keeps the car off its stops; a
#: budget well inside the stroke (40 mm was tried) is met on class D roads by hard corrections that make
#: the ride worse than the passive car's (``docs/designs.md``)
TRAVEL_BUDGET_FRACTION = 0.8


def preview_tail(A, B, K, P, E, moves: int, *, direct=None) -> np.ndarray:
    """The LQ preview term's map from the road beyond the horizon to the terminal cost's linear term:
    with the road ``w`` known there, the cost-to-go at ``x_N`` is ``x'Px + 2 x's_N``,
    ``s_N = sum_j (Ac')^j (Ac' P E + direct) w_(N+j)``, ``Ac = A - B K`` (LQ preview control, Tomizuka 1975),
    from the recursion ``s_k = Ac' (P E w_k + s_(k+1)) + direct w_k``.  ``direct`` is ``S_xw - K' S_uw`` when the
    stage cost has cross terms ``2 x'S_xw w + 2 u'S_uw w`` with the road (its direct terms in the weighted
    outputs); default none.  Returns ``n x (moves nw)``, a column block per move (``n x 0`` for none)."""
    AcT = (A - B @ K).T
    M = AcT @ P @ E
    if direct is not None:
        M = M + np.asarray(direct, float)
    cols = []
    for _ in range(moves):
        cols.append(M)
        M = AcT @ M
    return np.hstack(cols) if cols else np.zeros((A.shape[0], 0))


def travel_budget(budget: float | None, params) -> float:
    """The MPC's travel budget [m]: ``budget`` when given, else :data:`TRAVEL_BUDGET_FRACTION` of the half
    stroke of ``params``.

    >>> import hasctl
    >>> round(travel_budget(None, hasctl.parameters.upgraded()), 6), travel_budget(0.04, None)
    (0.14, 0.04)
    """
    return float(budget) if budget is not None else TRAVEL_BUDGET_FRACTION * 0.5 * params.stroke


def samples_per_move(ts: float, dt: float, what: str) -> int:
    """Loop samples per controller move: ``ts / dt``, which must be a positive integer."""
    every = ts / dt
    if abs(every - round(every)) > 1e-9 or round(every) < 1:
        raise ValueError(f"{what} sample time {ts:g} s must be a multiple of the loop's dt {dt:g} s")
    return int(round(every))


def checked_preview_road(road, dt: float, what: str):
    """The road a preview controller is given, on the loop's grid."""
    if not np.isclose(road.dt, dt):
        raise ValueError(f"road sample time {road.dt:g} s differs from the {what}'s loop dt {dt:g} s")
    return road


def previewed_road(road, t: float, dt: float, moves: int, every: int) -> np.ndarray:
    """Road velocities a preview sensor sees from ``t``, averaged over each of ``moves`` intervals of
    ``every`` loop samples (zeros without a road)."""
    if road is None:
        return np.zeros(moves)
    k = int(round(t / dt))
    return road.preview(k, moves * every).reshape(moves, every).mean(axis=1)


@dataclass(frozen=True)
class MPCSettings:
    """Settings of :class:`LinearMPC` (SI)."""

    ts: float = 5e-3
    horizon: int = 20
    #: suspension travel kept within +-travel_budget [m] (soft); None: :func:`travel_budget` of the car
    travel_budget: float | None = None
    tyre_margin: float = 0.1
    penalty: float = 1e3            # exact-penalty price of a unit slack (scaled units)
    slack_quadratic: float = 1.0
    kkt_tol: float = 1e-6
    #: wall-clock budget per solve [s] before falling back to the LQR move; None (default) checks no
    #: time, so that simulations stay deterministic (a real-time target would set e.g. 1e-3)
    time_budget: float | None = None
    solver: str = "qpoases"
    #: preview beyond the horizon [s] (``mpc-preview`` only): the road there enters the terminal cost's
    #: exact linear term (LQ preview control), so the constrained horizon stays short
    preview_tail: float = 0.0
    #: the move is a flow command, turned into the spool command through the measured supply and port pressures
    #: (:mod:`hasctl.synthesis.flowlin`): the valve then passes the flow the model at rest predicts, so the
    #: prediction model is the plant's linearisation at its reference equilibrium
    flow_linearised: bool = False

    def __post_init__(self):
        for name in ("ts", "travel_budget", "penalty", "kkt_tol", "time_budget"):
            v = getattr(self, name)
            if v is None and name in ("time_budget", "travel_budget"):
                continue
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"MPCSettings.{name}: {v!r} must be positive")
        if not (isinstance(self.horizon, int) and self.horizon >= 1):
            raise ValueError(f"MPCSettings.horizon: {self.horizon!r} must be a positive integer")
        if not (np.isfinite(self.preview_tail) and self.preview_tail >= 0):
            raise ValueError(f"MPCSettings.preview_tail: {self.preview_tail!r} s must be non-negative")
        if not 0 <= self.tyre_margin < 1:
            raise ValueError(f"MPCSettings.tyre_margin: {self.tyre_margin!r} must be in [0, 1)")


@contextlib.contextmanager
def quiet_stdout():
    """Silence writes to stdout for the block: C-level ones (file descriptor 1) and CasADi's, which it
    routes through Python's ``sys.stdout`` (a redirected one, as under doctest, too)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def kkt_residual(H, g, A, lba, uba, lbx, ubx, x, lam_a, lam_x) -> float:
    """Largest violation of the KKT conditions of ``min x'Hx/2 + g'x, lba <= Ax <= uba, lbx <= x <= ubx``
    (CasADi's sign convention: ``H x + g + A' lam_a + lam_x = 0``, positive multipliers at upper bounds)."""
    stat = np.abs(H @ x + g + A.T @ lam_a + lam_x).max(initial=0.0)
    ax = A @ x
    prim = max(np.maximum(lba - ax, 0).max(initial=0.0), np.maximum(ax - uba, 0).max(initial=0.0),
               np.maximum(lbx - x, 0).max(initial=0.0), np.maximum(x - ubx, 0).max(initial=0.0))
    # complementarity: a positive multiplier needs the upper bound active, a negative one the lower
    def comp(lam, lo, hi, v):
        gap_hi = np.where(np.isfinite(hi), hi - v, 0.0)      # an infinite bound cannot be active
        gap_lo = np.where(np.isfinite(lo), v - lo, 0.0)
        return np.abs(np.where(lam > 0, lam * gap_hi, -lam * gap_lo))

    comp_a, comp_x = comp(lam_a, lba, uba, ax), comp(lam_x, lbx, ubx, x)
    return float(max(stat, prim, comp_a.max(initial=0.0), comp_x.max(initial=0.0)))


def _kkt_symbolic(H, g, A, uba, lbx, ubx, z, lam_a, lam_x):
    """:func:`kkt_residual` in CasADi symbols, for ``lba = -inf`` and the constant ``lbx``, ``ubx``."""
    az = ca.mtimes(A, z)
    stat = ca.norm_inf(ca.mtimes(H, z) + g + ca.mtimes(A.T, lam_a) + lam_x)
    fin_lo, fin_hi = np.isfinite(lbx), np.isfinite(ubx)
    lo, hi = np.where(fin_lo, lbx, 0.0), np.where(fin_hi, ubx, 0.0)
    prim = ca.fmax(ca.mmax(az - uba), ca.fmax(ca.mmax((lo - z) * fin_lo), ca.mmax((z - hi) * fin_hi)))
    comp_a = ca.mmax(ca.fabs(ca.if_else(lam_a > 0, lam_a * (uba - az), 0)))
    gap_hi, gap_lo = (hi - z) * fin_hi, (z - lo) * fin_lo
    comp_x = ca.mmax(ca.fabs(ca.if_else(lam_x > 0, lam_x * gap_hi, -lam_x * gap_lo)))
    return ca.fmax(ca.fmax(stat, ca.fmax(prim, 0.0)), ca.fmax(comp_a, comp_x))


class MPCProblem:
    """The condensed QP of the linear MPC for ``plant`` (module docstring).

    Parameters
    ----------
    plant : Plant
    dt : float
        The loop's sample time [s]; a move every ``settings.ts`` (a multiple of it).
    limits, command_limit
        The LQR's Bryson weights (the MPC's stage cost).
    settings : MPCSettings
    preview : bool
        Whether the previewed road enters the prediction (and ``settings.preview_tail`` the terminal cost).
    name : str
        Base of the generated functions' names.
    op : OperatingPoint, optional
        Where the prediction model is linearised (default: the plant's reference equilibrium); a
        :class:`~hasctl.model.operating.QuasiLinearPoint` gives the Jacobians averaged over the states the
        closed loop visits.
    """

    def __init__(self, plant: Plant, *, dt: float, limits: dict, command_limit: float = 1.0,
                 settings: MPCSettings | None = None, preview: bool = False, name: str = "mpc", op=None):
        self.plant, self.dt, self.limits, self.command_limit = plant, dt, dict(limits), command_limit
        s = MPCSettings() if settings is None else settings
        #: the settings with the travel budget in force [m] (:func:`travel_budget`)
        self.settings = s = dataclasses.replace(s, travel_budget=travel_budget(s.travel_budget, plant.params))
        self.travel_budget = s.travel_budget
        self.preview, self.name = bool(preview), name
        self.every = samples_per_move(s.ts, dt, "MPC")
        if s.flow_linearised and op is not None and op is not plant.reference:
            raise ValueError("MPC: a flow-linearised valve matches the model at the reference equilibrium; give no op")
        op = plant.reference if op is None else op
        #: the valve's flow-linearising map (settings.flow_linearised), else None
        self.flow = None
        if s.flow_linearised:
            from .flowlin import FlowLinearisation

            self.flow = FlowLinearisation(plant)
        d = lq_design(plant, dt=s.ts, limits=limits, command_limit=command_limit, op=op)
        #: the LQ design the QP is built from: its discrete, scaled, residualised model is the prediction model
        self.design = d
        sm, G = d.scaled, d.model
        self.measurements = plant.state_names
        self.commands = (d.command,)
        self._op = op
        self._slow = [plant.state_names.index(n) for n in d.states]
        self._sx = sm.sx[self._slow]
        j = plant.input_index(d.command)
        self._su = sm.su[j]
        Phi, Gam, Gr = G.A, G.B[:, [0]], G.B[:, [1]]
        n, N = Phi.shape[0], s.horizon
        # stage cost from the LQR design (y = Cz x + Dz u, Bryson weights) and the DARE terminal cost
        Q, R, Nx, P = d.Q, d.R, d.N, d.P
        self._K = d.gain
        # LQ preview beyond the horizon: with the road w known there, the cost-to-go at x_N is
        # x'Px + 2 x's_N, s_N = sum_j (Ac')^(j+1) P Gr w_(N+j), Ac = Phi - Gam K
        L = int(round(s.preview_tail / s.ts)) if preview else 0
        self._tail = preview_tail(Phi, Gam, self._K, P, Gr, L)          # n x L
        # condensed prediction x_k = Phi^k x0 + sum Phi^(k-1-i) Gam u_i, k = 1..N
        Phik = [np.linalg.matrix_power(Phi, k) for k in range(N + 1)]
        Sx = np.vstack([Phik[k] for k in range(1, N + 1)])
        Su = np.zeros((N * n, N))
        for k in range(1, N + 1):
            for i in range(k):
                Su[(k - 1) * n:k * n, [i]] = Phik[k - 1 - i] @ Gam
        Sv = np.zeros((N * n, N))          # the previewed road velocity enters like the command
        for k in range(1, N + 1):
            for i in range(k):
                Sv[(k - 1) * n:k * n, [i]] = Phik[k - 1 - i] @ Gr
        # state sequence x_0..x_{N-1} for the stage costs
        Sx0 = np.vstack([Phik[k] for k in range(N)])
        Su0 = np.vstack([np.zeros((n, N)), Su[:-n]])
        Sv0 = np.vstack([np.zeros((n, N)), Sv[:-n]])
        Qb = scipy.linalg.block_diag(*([Q] * N))
        Nb = scipy.linalg.block_diag(*([Nx] * N))
        Rb = np.kron(np.eye(N), R)
        Hu = Su0.T @ Qb @ Su0 + Rb + Su0.T @ Nb + Nb.T @ Su0
        SxN, SuN = Sx[-n:], Su[-n:]
        self._SuN = SuN
        self._Ft = SuN.T @ self._tail                                        # N x L: the tail's linear cost
        Hu += SuN.T @ P @ SuN
        self._Fu = Su0.T @ Qb @ Sx0 + Nb.T @ Sx0 + SuN.T @ P @ SxN          # g_u = Fu x0 + Fv v
        self._Fv = Su0.T @ Qb @ Sv0 + Nb.T @ Sv0 + SuN.T @ P @ Sv[-n:]
        self._jr = plant.input_index("road_velocity")
        self._sv = sm.su[self._jr]
        # constrained outputs on x_1..x_N: travel, tyre load, chamber pressures (scaled)
        out = list(G.output_labels)
        sy_of = {k: sm.sy[list(sm.physical.output_labels).index(k)] for k in ("susp_travel", "tyre_force_dyn", "p_a", "p_b")}
        Ct = G.C[[out.index("susp_travel")]]
        Cf = G.C[[out.index("tyre_force_dyn")]]
        Cpa, Cpb = G.C[[out.index("p_a")]], G.C[[out.index("p_b")]]
        blk = lambda C: np.kron(np.eye(N), C)
        self._rows = {"travel": (blk(Ct) @ Sx, blk(Ct) @ Su), "tyre": (blk(Cf) @ Sx, blk(Cf) @ Su),
                      "pa": (blk(Cpa) @ Sx, blk(Cpa) @ Su), "pb": (blk(Cpb) @ Sx, blk(Cpb) @ Su)}
        self._vrows = {"travel": blk(Ct) @ Sv, "tyre": blk(Cf) @ Sv, "pa": blk(Cpa) @ Sv, "pb": blk(Cpb) @ Sv}
        p = plant.params
        static_tyre = -p.tyre_stiffness * op.state("tyre_ext")
        self._bounds = {"travel": float(self.travel_budget / sy_of["susp_travel"]),       # floats: CasADi takes them too
                        "tyre_low": float(-(1 - s.tyre_margin) * static_tyre / sy_of["tyre_force_dyn"]),
                        "p_low": float((p.vapour_pressure - op.output("p_a")) / sy_of["p_a"]),
                        "p_high": float((p.return_pressure + p.relief_cracking_pressure - op.output("p_a"))
                                        / sy_of["p_a"])}
        # decision z = [u (N), s_travel (N), s_tyre (N), s_p (N)] (scaled); slacks >= 0
        ns = 3 * N
        nz = N + ns
        H = np.zeros((nz, nz))
        H[:N, :N] = Hu
        H[N:, N:] = s.slack_quadratic * np.eye(ns)
        self._H = 0.5 * (H + H.T) * 2.0      # qpsol minimises z'Hz/2 + g'z
        self._Huu_first = np.linalg.solve(self._H[:N, :N], np.eye(N)[:, 0])   # H_uu symmetric: row 0 of its inverse
        self._gs = np.concatenate([np.zeros(N), s.penalty * np.ones(ns)])
        I, Z = np.eye(N), np.zeros((N, N))
        Tt, Tf, Ta, Tb = (self._rows[k][1] for k in ("travel", "tyre", "pa", "pb"))
        self._A = np.block([[Tt, -I, Z, Z], [-Tt, -I, Z, Z], [-Tf, Z, -I, Z],
                            [Ta, Z, Z, -I], [-Ta, Z, Z, -I], [Tb, Z, Z, -I], [-Tb, Z, Z, -I]])
        # hard bound: the valve's stroke |u| <= 1 (command_limit is the cost's Bryson weight, not a bound)
        ulim = (1.0 if d.command == "valve_command" else np.inf) / self._su
        self._lbx = np.concatenate([-ulim * np.ones(N), np.zeros(ns)])
        self._ubx = np.concatenate([ulim * np.ones(N), np.inf * np.ones(ns)])

    # --- the parts of a move ----------------------------------------------------------------------
    @property
    def preview_moves(self) -> int:
        """Previewed road values a move takes: the horizon's and its tail's (one per MPC interval)."""
        return self.settings.horizon + self._tail.shape[1]

    def x0(self, m) -> np.ndarray:
        """The scaled design state from the measured full state ``m`` (SI); with a flow-linearised valve the
        spool as the flow command it passes."""
        m = np.array(m, float)
        if self.flow is not None:
            m[self.flow.index["spool"]] = self.flow.flow_spool(m)
        return (m - self._op.x)[self._slow] / self._sx

    def valve_command(self, u, m) -> float:
        """The valve command for the scaled move ``u`` and the measured full state ``m`` (SI), clipped to the
        stroke; with a flow-linearised valve the spool command that passes the move's flow."""
        v = float(np.clip(u * self._su, -1.0, 1.0))
        return v if self.flow is None else float(np.clip(self.flow.spool_command(v, m), -1.0, 1.0))

    def unconstrained_move(self, x0, v=None) -> float:
        """The first move (scaled) of the QP with no constraint active, ``-(H_uu^-1 g_u)[0]``: the MPC's move
        whenever it meets every constraint (the slacks, priced by a positive linear term, are then zero)."""
        return float(-self._Huu_first @ self.qp(x0, v)["g"][:self.settings.horizon])

    def lqr_move(self, x0) -> float:
        """The LQR's move (scaled) at the scaled design state ``x0``: the fallback."""
        return float(-(self._K @ x0)[0])

    def kkt_tolerance(self, x0) -> float:
        """The KKT residual a solution may have at ``x0`` (relative to the linear term's size)."""
        return self.settings.kkt_tol * max(1.0, float(np.abs(self._Fu @ x0).max()))

    @property
    def design_states(self) -> tuple[str, ...]:
        """The plant states the QP predicts (the slow states of the residualised design model)."""
        return tuple(self.plant.state_names[i] for i in self._slow)

    @property
    def op(self):
        """The operating point the QP is linearised at (default the plant's reference equilibrium)."""
        return self._op

    @property
    def bounds(self) -> dict:
        """The soft constraints' bounds in scaled units: ``travel``, ``tyre_low``, ``p_low``, ``p_high``."""
        return dict(self._bounds)

    @property
    def lqr_gain(self) -> np.ndarray:
        """The LQR's gain on the scaled design state (the unconstrained move is ``-lqr_gain @ x0``)."""
        return self._K

    @property
    def command_scale(self) -> float:
        """Valve command per scaled QP unit."""
        return float(self._su)

    @property
    def road_scale(self) -> float:
        """Road velocity [m/s] per scaled QP unit."""
        return float(self._sv)

    def qp_vectors(self, x0, v, *, mul, vcat):
        """The QP's ``g`` and ``uba`` (the parts that change each move) for the scaled state ``x0`` and
        the previewed scaled road ``v`` (horizon, then tail): numpy (``mul=np.dot``) or CasADi
        (``mul=ca.mtimes``), so that the Python controller and its C export assemble the same QP."""
        N, L = self.settings.horizon, self._tail.shape[1]
        vh, vt = v[:N], v[N:N + L]
        gu = 2.0 * (mul(self._Fu, x0) + mul(self._Fv, vh))     # the QP is z'Hz/2 + g'z with H = 2 Hu
        if L:
            gu = gu + 2.0 * mul(self._Ft, vt)
        b = self._bounds
        tr, fx, pa, pb = (mul(self._rows[k][0], x0) + mul(self._vrows[k], vh) for k in ("travel", "tyre", "pa", "pb"))
        uba = vcat([b["travel"] - tr, b["travel"] + tr, -b["tyre_low"] + fx,
                    b["p_high"] - pa, -b["p_low"] + pa, b["p_high"] - pb, -b["p_low"] + pb])
        return vcat([gu, self._gs[N:]]), uba

    def qp(self, x0: np.ndarray, v: np.ndarray | None = None) -> dict:
        """The QP of one move, ``min z'hz/2 + g'z``, ``lba <= a z <= uba``, ``lbx <= z <= ubx`` (numpy,
        scaled units), for the scaled design state ``x0`` and previewed scaled road ``v`` (horizon,
        then tail; default none, zeros past its end)."""
        nv = self.settings.horizon + self._tail.shape[1]
        v = np.zeros(nv) if v is None else np.asarray(v, float)
        if v.size < nv:
            v = np.concatenate([v, np.zeros(nv - v.size)])       # no road seen beyond the sensor's range
        g, uba = self.qp_vectors(x0, v, mul=np.dot, vcat=np.concatenate)
        return dict(self.qp_constants, g=g, uba=uba, lba=-np.inf * np.ones_like(uba))

    def qp_functions(self) -> tuple[ca.Function, ca.Function]:
        """The move around its QP solve, as two CasADi Functions for code generation
        (:mod:`hasctl.export.mpc`); the QP itself is ``min z'Hz/2 + g'z``, ``A z <= uba``,
        ``lbx <= z <= ubx`` with the constant :attr:`qp_constants`.

        * ``prep(m, road) -> (g, uba)``: ``m`` the measurements (SI, :attr:`measurements`), ``road`` the
          previewed road velocity [m/s] averaged over each of the ``horizon + tail`` MPC intervals ahead
          (``mpc``: ignored), assembled by the same code as :meth:`solve`;
        * ``post(m, road, z, lam_x, lam_a) -> (u, fallback, kkt, u_lqr)``: the valve command from the
          solution, or the LQR move ``u_lqr`` where its KKT residual fails the test of :meth:`step`
          (``fallback`` 1); CasADi's multiplier signs.
        """
        N, L = self.settings.horizon, self._tail.shape[1]
        nz, na = self._H.shape[0], self._A.shape[0]
        base = self.name.replace("-", "_")
        m = ca.MX.sym("m", len(self.measurements))
        road = ca.MX.sym("road", max(N + L, 1))
        z, lam_x, lam_a = ca.MX.sym("z", nz), ca.MX.sym("lam_x", nz), ca.MX.sym("lam_a", na)
        if self.flow is None:
            mx = m
        else:
            i = self.flow.index["spool"]
            mx = ca.vertcat(m[:i], self.flow.flow_spool(m), m[i + 1:])
        x0 = (mx[self._slow] - self._op.x[self._slow]) / self._sx
        v = road / self._sv if self.preview else ca.DM.zeros(N + L)
        g, uba = self.qp_vectors(x0, v, mul=ca.mtimes, vcat=lambda xs: ca.vertcat(*xs))
        prep = ca.Function(f"{base}_prep", [m, road], [g, uba], ["m", "road"], ["g", "uba"])
        kkt = _kkt_symbolic(ca.DM(self._H), g, ca.DM(self._A), uba, self._lbx, self._ubx, z, lam_a, lam_x)
        ok = kkt <= self.settings.kkt_tol * ca.fmax(1.0, ca.norm_inf(ca.mtimes(self._Fu, x0)))

        def stroke(u):
            return ca.fmin(ca.fmax(u, -1.0), 1.0)

        def valve(u):
            return stroke(u) if self.flow is None else stroke(self.flow.spool_command(stroke(u), m))

        u_mpc = valve(z[0] * self._su)
        u_lqr = valve(-ca.mtimes(self._K, x0)[0] * self._su)
        post = ca.Function(f"{base}_post", [m, road, z, lam_x, lam_a],
                           [ca.if_else(ok, u_mpc, u_lqr), 1 - ok, kkt, u_lqr],
                           ["m", "road", "z", "lam_x", "lam_a"], ["u", "fallback", "kkt", "u_lqr"])
        return prep, post

    @property
    def qp_constants(self) -> dict:
        """The QP's constant data (scaled): ``h`` (nz x nz), ``a`` (na x nz), ``lbx``, ``ubx``."""
        return {"h": self._H, "a": self._A, "lbx": self._lbx, "ubx": self._ubx}

    def move_function(self, *, solver: str = "daqp") -> ca.Function:
        """One whole move, ``(m, road) -> (u, fallback, kkt)``: :meth:`qp_functions` around a CasADi
        conic solver (default DAQP, Arnström et al. 2022) — the reference the C export is tested on."""
        prep, post = self.qp_functions()
        m, road = ca.MX.sym("m", prep.size1_in(0)), ca.MX.sym("road", prep.size1_in(1))
        g, uba = prep(m, road)
        H, A = ca.DM(self._H), ca.DM(self._A)
        with quiet_stdout():
            qp = ca.conic(f"{self.name.replace('-', '_')}_qp", solver, {"h": H.sparsity(), "a": A.sparsity()},
                          {"error_on_fail": False})
        sol = qp(h=H, g=g, a=A, lba=-ca.inf, uba=uba, lbx=self._lbx, ubx=self._ubx)
        u, fb, kkt, _ = post(m, road, sol["x"], sol["lam_x"], sol["lam_a"])
        return ca.Function(f"{self.name.replace('-', '_')}_move", [m, road], [u, fb, kkt], ["m", "road"],
                           ["u", "fallback", "kkt"])
