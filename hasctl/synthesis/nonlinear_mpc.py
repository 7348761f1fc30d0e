"""Nonlinear MPC (``nmpc``): a CasADi NLP on a reduced nonlinear model that keeps the orifice law.

Reduced model (7 states ``spring_ext, tyre_ext, v_body, v_wheel, spool, p_a, p_b``): the full plant
(:class:`~hasctl.model.hydraulic.HydraulicSuspension`) with the supply pressure frozen at its reference
value (the accumulator holds it on the MPC's 0.1 s horizon) and the lines quasi-static (their 610 Hz
mode is far above the 200 Hz MPC rate: each chamber is one node with its port and line volume).  Kept:
the spool lag, the four turbulent metering edges with their laminar regularisation and null leakage,
the piston leakage, the volume-dependent chamber compliance, the quarter car (bilateral tyre, no travel
stops: smooth for the NLP).  :func:`reduced_model` returns it; ``tests/test_nmpc.py`` holds its
linearisation to the full plant's below 50 Hz.

NLP (multiple shooting, stage-wise ordered ``x0, u0, s0, x1, ...`` for structure exploitation): RK4
with ``substeps`` steps per interval ``ts``; stage cost the LQR's Bryson cost on body acceleration,
travel and dynamic tyre load and the command; terminal cost ``x_N' P x_N`` with P from the DARE of
the reduced model linearised and discretised at ``ts`` (so small-signal NMPC is the LQR); ``|u| <= 1``
hard; travel within ``travel_budget`` (default 80 % of the half stroke) soft (slack in mm with an exact penalty): always feasible.
Solved, by default, by one real-time iteration per move (``solver="rti"``, :mod:`hasctl.synthesis.rti`:
a Gauss-Newton SQP step at the shifted previous plan, condensed, qpOASES), or to convergence by
``ipopt`` or ``fatrop``, warm-started with the previous plan's moves shifted by one interval and the
shooting nodes they give from the measured state.  A solver failure or an exceeded time budget falls
back to the LQR move and is counted in ``info["fallbacks"]``.

For the NLP the metering edges' opening and the orifice law near zero pressure drop are smoothed more
than in the plant (:data:`NLP_EDGE_SMOOTHING`, :data:`NLP_TRANSITION_PRESSURE`): with the plant's
near-kinks ipopt stalled (maximum iterations) whenever the spool crossed null, 31 of 200 solves on the
8 cm bump, even with 1000 iterations.

The simulator runs the RTI move as generated C around DAQP (:mod:`hasctl.codegen.nmpc`, the same
moves as this module's Python to 1e-12, ``tests/test_compiled.py``); ``python benchmarks/mpc_realtime.py``
prints its time per move and the closed loop's real-time factor.  ipopt and fatrop, to convergence,
take tens of milliseconds per solve, far beyond the sample time: they are references, not real-time
solvers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..model.elements import laminar_flow, metering_edges, node_pressure_rate
from ..model.hydraulic import HydraulicSuspension
from ..model.quarter_car import QuarterCar
from .lq import dlqr
from .mpc_qp import (checked_preview_road, preview_tail, previewed_road, quiet_stdout, samples_per_move,
                     travel_budget)
from .rti import RTISolver

__all__ = ["NMPCSettings", "NonlinearMPC", "CostSchedule", "reduced_model", "REDUCED_STATES"]

REDUCED_STATES = ("spring_ext", "tyre_ext", "v_body", "v_wheel", "spool", "p_a", "p_b")


#: NLP solvers: ipopt (interior point, to convergence), fatrop, and "rti" (real-time iteration:
#: ``max_iter`` SQP steps of CasADi's sqpmethod with qpOASES per move, warm-started from the last plan)
SOLVERS = ("ipopt", "fatrop", "rti")


@dataclass(frozen=True)
class NMPCSettings:
    """Settings of :class:`NonlinearMPC` (SI)."""

    #: 2 ms moves, 20 of them (a 40 ms horizon), two RK4 steps of 1 ms each: one move of the compiled RTI
    #: takes about 0.16 ms (``benchmarks/mpc_realtime.py``), and the 2 ms hold costs less than 5 ms
    ts: float = 2e-3
    horizon: int = 20
    substeps: int = 2
    #: suspension travel kept within +-travel_budget [m] (soft); None: the linear MPC's default, 80 % of the
    #: half stroke (:func:`hasctl.synthesis.mpc_qp.travel_budget`)
    travel_budget: float | None = None
    penalty: float = 1e3
    #: "rti" (default: one real-time iteration per move, :mod:`hasctl.synthesis.rti`), or "ipopt" /
    #: "fatrop" to convergence (``max_iter``, ``tol``)
    solver: str = "rti"
    max_iter: int = 50
    tol: float = 1e-6
    #: wall-clock budget per solve [s]; None (default) checks no time, so runs stay deterministic
    time_budget: float | None = None
    #: road preview beyond the horizon [s] (with ``preview``): the road there enters the terminal cost's
    #: linear term, the LQ preview of the reduced model linearised at the reference (as the linear MPC's)
    preview_tail: float = 0.0
    #: the supply pressure the reduced model freezes [Pa, absolute]; None: the reference equilibrium's, where
    #: the whole pump flow passes the relief.  On a road the valve draws flow and the supply sits lower, so
    #: the metering edges see less pressure than at rest (:func:`hasctl.studies.quasilinear.frozen_supply_nmpc`
    #: finds the pressure the closed loop visits)
    supply_pressure: float | None = None

    def __post_init__(self):
        if not (np.isfinite(self.preview_tail) and self.preview_tail >= 0):
            raise ValueError(f"NMPCSettings.preview_tail: {self.preview_tail!r} s must be non-negative")
        if self.supply_pressure is not None and not (np.isfinite(self.supply_pressure) and self.supply_pressure > 0):
            raise ValueError(f"NMPCSettings.supply_pressure: {self.supply_pressure!r} Pa must be a positive pressure")
        for k in ("ts", "travel_budget", "penalty", "tol"):
            v = getattr(self, k)
            if v is None and k == "travel_budget":
                continue
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"NMPCSettings.{k}: {v!r} must be positive")
        for k in ("horizon", "substeps", "max_iter"):
            v = getattr(self, k)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"NMPCSettings.{k}: {v!r} must be a positive integer")
        if self.solver not in SOLVERS:
            raise ValueError(f"NMPCSettings.solver: {self.solver!r} is not one of {', '.join(map(repr, SOLVERS))}")
        if self.time_budget is not None and not (np.isfinite(self.time_budget) and self.time_budget > 0):
            raise ValueError(f"NMPCSettings.time_budget: {self.time_budget!r} must be positive or None")


#: the NLP's smoothing of the metering edges' opening and of the orifice law near zero pressure drop
#: (the plant's 1e-4 and 20 kPa are near-kinks that stall Newton steps when the spool crosses null)
NLP_EDGE_SMOOTHING = 0.02
NLP_TRANSITION_PRESSURE = 2.0e5


def reduced_model(plant: HydraulicSuspension, *, edge_smoothing: float | None = None,
                  transition_pressure: float | None = None, supply_pressure: float | None = None) -> ca.Function:
    """``f(x, u, v) -> (xdot, y)`` of the reduced model (module docstring); ``y`` = body acceleration,
    travel and dynamic tyre load (deviations from the plant's reference), SI units.  ``supply_pressure``:
    the frozen supply [Pa] (None: the reference equilibrium's).

    Examples
    --------
    >>> import hasctl
    >>> plant = hasctl.HydraulicSuspension(hasctl.parameters.upgraded())
    >>> f = reduced_model(plant)
    >>> x0 = [plant.reference.state(n) for n in REDUCED_STATES]
    >>> float(np.max(np.abs(np.asarray(f(x0, 0.0, 0.0)[0]) / plant.params.oil_bulk_modulus))) < 1e-6
    True
    """
    if not isinstance(plant, HydraulicSuspension):
        raise ValueError(f"nmpc needs the hydraulic plant, not {plant.name!r}")
    p, op = plant.params, plant.reference
    x, u, v = ca.SX.sym("x", 7), ca.SX.sym("u"), ca.SX.sym("v")
    s_ext, t_ext, v_b, v_w, spool, pa, pb = (x[i] for i in range(7))
    ps, p0 = (op.state("p_supply") if supply_pressure is None else float(supply_pressure)), p.return_pressure
    oil = {"p0": p0, "bulk_modulus": p.oil_bulk_modulus}
    dp_t = p.orifice_transition_pressure if transition_pressure is None else transition_pressure
    width = p.spool_edge_smoothing if edge_smoothing is None else edge_smoothing
    w_pa, w_at, w_pb, w_bt = metering_edges(spool, p_supply=ps, p_a=pa, p_b=pb, p_tank=p0, full_area=p.valve_full_area,
                                            edge_smoothing=width, cd=p.discharge_coefficient, rho=p.oil_density,
                                            dp_t=dp_t, null_conductance=p.null_leakage_conductance)
    q_a, q_b = w_pa - w_at, w_pb - w_bt
    w_leak = laminar_flow(pa - pb, p.leakage_conductance)
    va, vb = plant.volumes(s_ext)
    extra = p.port_volume + 0.5 * p.line_volume          # the port and the other half line join the chamber
    car = QuarterCar(p, body_mass=p.body_mass, tyre_contact="bilateral", stops=False)
    mech = car.equations(x[0:4], p.piston_area * (pa - pb), v)
    v_rel = mech["signals"]["susp_vel"]
    a = p.piston_area
    pa_dot = node_pressure_rate(pa, q_a - w_leak, volume=va + extra, volume_rate=a * v_rel, **oil)
    pb_dot = node_pressure_rate(pb, q_b + w_leak, volume=vb + extra, volume_rate=-a * v_rel, **oil)
    spool_dot = (ca.fmin(ca.fmax(u, -1.0), 1.0) - spool) / p.spool_time_constant
    xdot = ca.vertcat(mech["xdot"], spool_dot, pa_dot, pb_dot)
    sig = mech["signals"]
    y = ca.vertcat(sig["body_acc"],                       # zero at the reference: gravity balanced
                   s_ext - op.state("spring_ext"),
                   sig["tyre_force"] - (-p.tyre_stiffness * op.state("tyre_ext")))
    return ca.Function("reduced", [x, u, v], [xdot, y], ["x", "u", "v"], ["xdot", "y"])


@dataclass(frozen=True)
class CostSchedule:
    """A second, rough-road LQ cost for the NMPC and how it is blended in: the Bryson ``limits`` and
    ``command_limit`` of the rough road, and the roughness estimate's thresholds ``travel_lo`` /
    ``travel_hi`` [m] (RMS suspension travel), ``tau`` and ``attack`` [s]
    (:class:`hasctl.synthesis.scheduled.RoughnessEstimate`, as the road-scheduled LQR's).  Each move
    weighs the stage cost ``(1 - a) J_smooth + a J_rough`` with the estimate's blend ``a``, and the
    terminal weight and the LQR fallback are blended alike (:mod:`hasctl.synthesis.rti`)."""

    limits: dict
    command_limit: float
    travel_lo: float
    travel_hi: float
    tau: float = 1.0
    attack: float | None = None


def _weights(limits: dict, command_limit: float) -> np.ndarray:
    """The stage cost's weights on body acceleration, travel, dynamic tyre load and the command."""
    keys = ("body_acc", "susp_travel", "tyre_force_dyn")
    for k in limits:
        if k not in keys:
            raise ValueError(f"nmpc: a limit on {k!r}; the NMPC weighs body_acc, susp_travel, tyre_force_dyn")
    return np.array([1.0 / limits[k] ** 2 if k in limits else 0.0 for k in keys] + [1.0 / command_limit ** 2])


@dataclass
class NonlinearMPC:
    """The NMPC in the loop's protocol (measures the plant's full state; uses its 7 reduced states).
    With ``schedule`` (a :class:`CostSchedule`, ``solver="rti"`` only) its cost is blended with a rough-road
    cost on the measured travel's RMS."""

    plant: HydraulicSuspension
    dt: float
    limits: dict
    command_limit: float = 1.0
    settings: NMPCSettings = field(default_factory=NMPCSettings)
    name: str = "nmpc"
    preview: bool = False
    schedule: CostSchedule | None = None
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        # the travel budget in force [m] (:func:`hasctl.synthesis.mpc_qp.travel_budget`)
        self.settings = s = replace(self.settings, travel_budget=travel_budget(self.settings.travel_budget,
                                                                                self.plant.params))
        self.travel_budget = s.travel_budget
        self.every = samples_per_move(s.ts, self.dt, "NMPC")
        plant, op = self.plant, self.plant.reference
        wts = _weights(self.limits, self.command_limit)
        self.measurements = plant.state_names
        self.commands = ("valve_command",)
        self.u0 = op.u[[0]]
        self._idx = [plant.state_names.index(n) for n in REDUCED_STATES]
        self._xref = op.x[self._idx]
        self._sx = np.asarray(plant.state_scale, float)[self._idx]
        f = reduced_model(plant, edge_smoothing=NLP_EDGE_SMOOTHING, transition_pressure=NLP_TRANSITION_PRESSURE,
                          supply_pressure=s.supply_pressure)
        N, M, h = s.horizon, s.substeps, s.ts / s.substeps
        # scaled dynamics z = (x - xref) / sx
        z, uu, vv = ca.SX.sym("z", 7), ca.SX.sym("u"), ca.SX.sym("v")
        xs = self._xref + self._sx * z
        fz = lambda zz: f(self._xref + self._sx * zz, uu, vv)[0] / self._sx   # noqa: E731
        zk = z
        for _ in range(M):
            k1 = fz(zk)
            k2 = fz(zk + h / 2 * k1)
            k3 = fz(zk + h / 2 * k2)
            k4 = fz(zk + h * k3)
            zk = zk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        F = ca.Function("F", [z, uu, vv], [zk])
        self._F = F
        y = f(xs, uu, vv)[1]
        w = wts[:3]
        stage = ca.Function("stage", [z, uu, vv], [ca.sum1(w * y ** 2) + (uu / self.command_limit) ** 2])
        travel = ca.Function("travel", [z], [1e3 * (xs[0] - op.state("spring_ext"))])   # [mm]
        # terminal cost: DARE of the linearised, discretised reduced model with the same stage cost
        A = np.asarray(ca.Function("A", [z, uu, vv], [ca.jacobian(zk, z)])(0, 0, 0))
        B = np.asarray(ca.Function("B", [z, uu, vv], [ca.jacobian(zk, uu)])(0, 0, 0))
        yz = np.asarray(ca.Function("C", [z, uu, vv], [ca.jacobian(y, z)])(0, 0, 0))
        yu = np.asarray(ca.Function("D", [z, uu, vv], [ca.jacobian(y, uu)])(0, 0, 0))

        def terminal(wv):
            """The DARE's gain and weight for the stage cost of weights ``wv`` (outputs, command)."""
            Q = yz.T @ (wv[:3, None] * yz)
            R = yu.T @ (wv[:3, None] * yu) + wv[3]
            Nx = yz.T @ (wv[:3, None] * yu)
            Q = 0.5 * (Q + Q.T) + 1e-9 * np.trace(Q) * np.eye(7)
            K, P, _ = dlqr(A, B, Q, R, Nx)
            return np.asarray(K), np.asarray(P)

        K, P = terminal(wts)
        self._K = K
        # the cost schedule: its rough-road weights, terminal weight and gain, and the roughness estimate
        self.estimate = self._K_rough = None
        rough = None
        if self.schedule is not None:
            from .scheduled import SCHEDULE_SIGNAL, RoughnessEstimate

            sc = self.schedule
            if s.solver != "rti":
                raise ValueError(f"nmpc: a cost schedule needs the real-time iteration, not {s.solver!r}")
            w_r = _weights(sc.limits, sc.command_limit)
            if not np.array_equal(w_r > 0, wts > 0):
                raise ValueError("nmpc: the schedule's rough-road cost must weigh the same outputs as the smooth one")
            self._K_rough, P_r = terminal(w_r)
            q2 = np.divide(w_r, wts, out=np.ones(4), where=wts > 0)
            rough = {"q2": q2, "P": P_r, "K": self._K_rough}
            self.estimate = RoughnessEstimate(travel_lo=sc.travel_lo, travel_hi=sc.travel_hi, dt=self.dt,
                                              tau=sc.tau, attack=sc.attack)
            self.schedule_index = plant.state_names.index(SCHEDULE_SIGNAL)
            self.schedule_m0 = float(op.x[self.schedule_index])
        # LQ preview beyond the horizon (the linear MPC's term, on the reduced model): 7 x L, the road in m/s
        E = np.asarray(ca.Function("E", [z, uu, vv], [ca.jacobian(zk, vv)])(0, 0, 0))
        L = int(round(s.preview_tail / s.ts)) if self.preview else 0
        self._tail = preview_tail(A, B, self._K, P, E, L)
        # the NLP, stage-wise ordered: x0, u0, s0, x1, u1, s1, ..., xN
        X = [ca.MX.sym(f"x{k}", 7) for k in range(N + 1)]
        U = [ca.MX.sym(f"u{k}") for k in range(N)]
        S = [ca.MX.sym(f"s{k}") for k in range(N)]
        x0p, vp = ca.MX.sym("x0", 7), ca.MX.sym("v", N + L)
        budget = 1e3 * self.travel_budget               # slack and budget in mm, as LinearMPC's scaled units
        J, g, lbg, ubg, w_all, lbw, ubw = 0, [], [], [], [], [], []
        for k in range(N):      # per stage: the gap to the next stage, then its path constraints
            w_all += [X[k], U[k], S[k]]
            lbw += [-np.inf] * 7 + [-1.0, 0.0]
            ubw += [np.inf] * 7 + [1.0, np.inf]
            J += stage(X[k], U[k], vp[k]) + s.penalty * S[k] + S[k] ** 2
            g += [X[k + 1] - F(X[k], U[k], vp[k])]
            lbg += [0.0] * 7
            ubg += [0.0] * 7
            if k > 0:               # x0 is fixed by its bounds at each solve
                tr = travel(X[k])
                g += [tr - S[k], tr + S[k]]
                lbg += [-np.inf, -budget]
                ubg += [budget, np.inf]
        w_all += [X[N]]
        lbw += [-np.inf] * 7
        ubw += [np.inf] * 7
        J += ca.bilin(ca.DM(P), X[N], X[N])
        if L:
            J += 2 * ca.dot(ca.mtimes(ca.DM(self._tail), vp[N:]), X[N])
        nlp = {"x": ca.vertcat(*w_all), "f": J, "g": ca.vertcat(*g), "p": ca.vertcat(x0p, vp)}
        if s.solver == "fatrop":
            opts = {"structure_detection": "auto", "print_time": False, "expand": True,
                    "equality": [bool(lo == hi) for lo, hi in zip(lbg, ubg)],
                    "fatrop": {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol, "mu_init": 1e-1}}
        else:
            opts = {"print_time": False, "expand": True,
                    "ipopt": {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol, "sb": "yes",
                              }}
        if s.solver == "rti":
            r = ca.vertcat(np.sqrt(w) * y, uu / self.command_limit)          # stage cost = |r|^2
            row = np.zeros(7)
            row[0] = 1e3 * self._sx[0]                                       # travel [mm] of the scaled state
            self._rti = RTISolver(F=F, resid=ca.Function("resid", [z, uu, vv], [r]), P=P, travel=row,
                                  budget=budget, penalty=s.penalty, horizon=N, tail=self._tail, rough=rough)
        else:
            with quiet_stdout():
                self._solver = ca.nlpsol("nmpc", s.solver, nlp, opts)
        self._bounds = {"lbx": np.array(lbw), "ubx": np.array(ubw), "lbg": np.array(lbg), "ubg": np.array(ubg)}
        self._nw = len(lbw)
        self.info = {"limits": dict(self.limits), "command_limit": self.command_limit, "settings": s,
                     "fallbacks": 0, "solves": 0, "solve_times": [], "iterations": [], "lqr_gain_scaled": self._K,
                     "model": "reduced: 7 states, orifice law kept, supply frozen"
                              + ("" if s.supply_pressure is None else f" at {s.supply_pressure / 1e6:.2f} MPa")
                              + ", lines quasi-static"}
        self.reset()

    def linear_equivalent(self):
        """The small-signal NMPC, for linear analysis (Bode plots): its LQR on the reduced model
        (``tests/test_nmpc.py`` holds the first move to it), a static state feedback held for ``ts``
        like the NMPC's move."""
        from .controllers import LinearController

        op = self.plant.reference
        D = np.zeros((1, len(self.plant.state_names)))
        D[0, self._idx] = -self._K[0] / self._sx
        return LinearController.static_gain(D, dt=self.settings.ts, measurements=self.plant.state_names,
                                            commands=("valve_command",), m0=op.x, u0=op.u[[0]], lower=-1.0,
                                            upper=1.0, name=f"{self.name} (small signal: its LQR)")

    def reset(self) -> None:
        self._k = 0
        self._u = self.u0.copy()
        self._w0 = None
        self._plan = None
        self._blend = 0.0
        self._blend_sum = 0.0
        if self.estimate is not None:
            self.estimate.reset()
        self.info.update(fallbacks=0, solves=0, solve_times=[], iterations=[], blend_mean=None)

    wants_road = property(lambda self: self.preview)

    def set_road(self, road) -> None:
        """The road a preview sensor sees (``preview=True``); the engine calls it before the run."""
        self._road = checked_preview_road(road, self.dt, "NMPC")

    @property
    def preview_moves(self) -> int:
        """Previewed road values a move takes: the horizon's and its tail's (one per move interval)."""
        return self.settings.horizon + self._tail.shape[1]

    def _preview(self, t: float) -> np.ndarray:
        road = getattr(self, "_road", None) if self.preview else None
        return previewed_road(road, t, self.dt, self.preview_moves, self.every)

    def _z0(self, m):
        return (np.asarray(m, float)[self._idx] - self._xref) / self._sx

    def solve(self, z0: np.ndarray, v: np.ndarray | None = None) -> tuple[float, dict]:
        """First move and solver data from the scaled reduced state ``z0`` and the previewed road
        velocities ``v`` [m/s] over the horizon and its tail (default none)."""
        N = self.settings.horizon
        v = np.zeros(self.preview_moves) if v is None else np.asarray(v, float)
        if self.settings.solver == "rti":
            return self._solve_rti(np.asarray(z0, float), v)
        args = dict(self._bounds, p=np.r_[z0, v])
        args["lbx"], args["ubx"] = args["lbx"].copy(), args["ubx"].copy()
        args["lbx"][:7] = args["ubx"][:7] = z0
        # initial guess: the previous plan's moves shifted by one interval (zero without one), with the
        # states they give from z0 by the model (consistent shooting nodes), slacks zero
        useq = np.zeros(N) if self._w0 is None else np.r_[self._w0[7::9][1:N], self._w0[7::9][N - 1]]
        zs = self._rollout(z0, useq, v)
        args["x0"] = np.concatenate([np.r_[zs[k], useq[k], 0.0] for k in range(N)] + [zs[N]])
        t0 = time.perf_counter()
        with quiet_stdout():
            sol = self._solver(**args)
        dt = time.perf_counter() - t0
        st = self._solver.stats()
        w = np.asarray(sol["x"]).ravel()
        ok = bool(st.get("success", False)) and np.all(np.isfinite(w))
        return float(w[7]), {"time": dt, "success": ok, "w": w, "iter": int(st.get("iter_count", -1)),
                             "status": st.get("return_status")}

    def _rollout(self, z0: np.ndarray, useq: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The model's states ``(N + 1) x 7`` from ``z0`` under the moves ``useq`` and the road ``v``."""
        zs = [np.asarray(z0, float)]
        for k in range(len(useq)):
            zs.append(np.asarray(self._F(zs[-1], useq[k], v[k])).ravel())
        return np.array(zs)

    def _solve_rti(self, z0: np.ndarray, v: np.ndarray) -> tuple[float, dict]:
        """One real-time iteration (:mod:`hasctl.synthesis.rti`) at the shifted previous plan, or at
        zero moves simulated from ``z0`` without one."""
        N = self.settings.horizon
        plan = self._plan
        if plan is None:
            ug = np.zeros(N)
            zg = self._rollout(z0, ug, v)
        else:
            ug = np.r_[plan["u"][1:], plan["u"][-1]]
            zg = np.vstack([plan["z"][1:], np.asarray(self._F(plan["z"][-1], ug[-1], v[N - 1])).ravel()])
        out = self._rti.solve(z0, zg, ug, v, blend=self._blend)
        self._plan = out if out["success"] else None
        return float(out["u"][0]), {"time": out["time"], "success": out["success"], "w": None, "iter": 1,
                                    "status": f"RTI step, KKT {out['kkt']:.1e}"}

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        est = self.estimate
        if est is not None:                 # the schedule's blend now (the estimate is updated after the move)
            self._blend = est.blend
        if self._k % self.every == 0:
            z0 = self._z0(m)
            u, st = self.solve(z0, self._preview(t))
            self.info["solves"] += 1
            self.info["solve_times"].append(st["time"])
            self.info["iterations"].append(st["iter"])
            tb = self.settings.time_budget
            if st["success"] and (tb is None or st["time"] <= tb):
                self._w0 = st["w"]
            else:
                a = self._blend
                K = self._K if est is None else (1.0 - a) * self._K + a * self._K_rough
                u = float(-(K @ z0)[0])
                self.info["fallbacks"] += 1
                self._w0 = None
            self._u = np.array([np.clip(u, -1.0, 1.0)])
        if est is not None:
            est.update(float(m[self.schedule_index] - self.schedule_m0))
            self._blend_sum += self._blend
            self.info["blend_mean"] = self._blend_sum / (self._k + 1)
        self._k += 1
        return self._u.copy()
