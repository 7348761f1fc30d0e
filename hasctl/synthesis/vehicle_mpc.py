"""The full vehicle's constrained linear MPC, with wheelbase preview and, optionally, a look-ahead sensor.

Model: :func:`~hasctl.synthesis.vehicle.centralised_lqr`'s design model (warp-free, fast hydraulics
residualised, scaled states) at the MPC sample time ``ts`` (default 2 ms), inputs the four valve commands and
the four road velocities.  Cost over the horizon ``N``: the LQR's Bryson stage cost (outputs, commands, the
road's direct terms), the DARE's terminal cost ``x_N' P x_N`` and, for the road known beyond the horizon, the
LQ preview term ``2 x_N' s_N`` (:func:`~hasctl.synthesis.mpc_qp.preview_tail`, with the road's direct terms
in the stage cost).  Without active constraints the first move is therefore the LQ-optimal move for the road
the controller knows: with nothing previewed, :func:`~hasctl.synthesis.vehicle.centralised_lqr`'s at ``ts``;
given the rear wheels' road for the wheelbase delay, :func:`~hasctl.synthesis.vehicle.preview_lqr`'s
(``tests/test_vehicle_mpc.py`` holds both to 1e-7 of the move).  In the loop it knows a little more than the
preview LQR's registers: the front wheels' current road velocity, for its first interval and as the rear
wheels' road one delay ahead.

What the controller knows of the road (``VehicleMPCSettings.preview``):

* ``"none"``: nothing (the road is an unknown disturbance);
* ``"wheelbase"``: the rear wheels meet what the front wheels met ``L / V`` earlier, so the front wheels'
  measured road velocities (``road_vel_fl``, ``road_vel_fr``, kept in a history) are the rear wheels' road
  for the next ``L / V`` seconds: preview without a preview sensor.  The delay is taken from the car's speed
  when the run starts (``set_road`` reads ``road.speed`` and nothing else of the road), so one design holds
  at every speed above ``min_speed``;
* ``"sensor"``: a look-ahead sensor also sees ``sensor_range`` seconds of the road ahead of the front wheels
  (the road's front tracks, read ahead of the wheels), and the rear wheels' road follows from it.

Road beyond what is known enters as zero.  The preview is averaged over each MPC interval.

Constraints: ``|u_c| <= 1`` (hard, the spool strokes); each corner's suspension travel within
``+-travel_budget`` (default 80 % of the half stroke) and, with ``lift_off``, its dynamic tyre load above
``-(1 - tyre_margin)`` of its static load (no lift-off), both soft, on ``x_1 .. x_N``, in units of their bounds, with one slack per
corner and kind (the horizon's largest violation, relative to the bound) priced by an exact (L1) penalty plus a small quadratic term, so the QP is always
feasible.  Every solution is checked by its KKT residual; a solver failure or a residual above ``kkt_tol``
falls back to the unconstrained move (the LQ preview move), counted in ``info["fallbacks"]``.

Examples
--------
>>> import hasctl
>>> v = hasctl.parameters.saloon()
>>> w = {"heave_acc": 1.0, **{f"susp_travel_{c}": 0.04 for c in ("fl", "fr", "rl", "rr")}}
>>> mpc = VehicleMPC(v, limits=w, settings=VehicleMPCSettings(preview="wheelbase"))
>>> mpc.problem.nz, mpc.commands[3]
(88, 'valve_command_rr')
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.parameters import CORNERS, VehicleParameters
from .lq import check_weights
from .mpc_qp import kkt_residual, preview_tail, quiet_stdout, samples_per_move, travel_budget

__all__ = ["VehicleMPCSettings", "VehicleMPCProblem", "VehicleMPC", "vehicle_mpc", "PREVIEW_KINDS"]

#: what a full-vehicle MPC may know of the road
PREVIEW_KINDS = ("none", "wheelbase", "sensor")


@dataclass(frozen=True)
class VehicleMPCSettings:
    """Settings of :class:`VehicleMPC` (SI)."""

    #: the move's period [s]: 2 ms, because a 5 ms hold costs the whole car's LQR-equivalent move ride
    #: comfort (its weights are chosen at the loop's 1 ms)
    ts: float = 2e-3
    horizon: int = 20
    #: ``"none"``, ``"wheelbase"`` or ``"sensor"`` (module docstring)
    preview: str = "wheelbase"
    #: how far ahead of the front wheels the look-ahead sensor sees [s] (``preview="sensor"`` only)
    sensor_range: float = 0.5
    #: the lowest speed whose whole wheelbase delay the preview tail holds [m/s]; slower, the rear wheels'
    #: road beyond the tail is not used
    min_speed: float = 20 / 3.6
    #: suspension travel kept within +-travel_budget [m] (soft); None: 80 % of the half stroke
    travel_budget: float | None = None
    #: keep each tyre's dynamic load above ``-(1 - tyre_margin)`` of its static load (soft).  Off by default:
    #: with the road ahead unknown the prediction cannot prevent a lift-off the road causes, and on class D
    #: roads the corrections it asked for drew the shared supply down to cavitation
    lift_off: bool = False
    tyre_margin: float = 0.1
    penalty: float = 1e3
    slack_quadratic: float = 1.0
    kkt_tol: float = 1e-6
    #: the QP solver (a CasADi conic plugin): DAQP (Arnstrom et al. 2022) bounds the worst move best here
    solver: str = "daqp"

    def __post_init__(self):
        for name in ("ts", "sensor_range", "min_speed", "travel_budget", "penalty", "kkt_tol"):
            v = getattr(self, name)
            if v is None and name == "travel_budget":
                continue
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"VehicleMPCSettings.{name}: {v!r} must be positive")
        if not (isinstance(self.horizon, int) and self.horizon >= 1):
            raise ValueError(f"VehicleMPCSettings.horizon: {self.horizon!r} must be a positive integer")
        if self.preview not in PREVIEW_KINDS:
            raise ValueError(f"VehicleMPCSettings.preview: {self.preview!r}; allowed: {', '.join(PREVIEW_KINDS)}")
        if not 0 <= self.tyre_margin < 1:
            raise ValueError(f"VehicleMPCSettings.tyre_margin: {self.tyre_margin!r} must be in [0, 1)")


class VehicleMPCProblem:
    """The condensed QP of :class:`VehicleMPC`, built once (no solver, no state).

    Decision ``z = [u_0 .. u_(N-1) (4 each), s_travel (4), s_tyre (4)]``; the QP is ``min z'Hz/2 + g'z``,
    ``A z <= uba``, ``lbx <= z <= ubx`` with ``g`` and ``uba`` affine in the design state ``x0`` and the
    known road ``w`` (``moves x 4`` road velocities [m/s], columns fl, fr, rl, rr: the horizon, then the
    tail)."""

    def __init__(self, params: VehicleParameters, *, limits: dict, command_limit: float = 1.0,
                 settings: VehicleMPCSettings | None = None):
        from .vehicle import _check, _design_model, bryson_cost

        s = VehicleMPCSettings() if settings is None else settings
        plant = _check(params)
        check_weights(plant, limits, command_limit)
        self.settings = s = dataclasses.replace(s, travel_budget=travel_budget(s.travel_budget, params.corner_params("fl")))
        self.plant, self.params, self.limits, self.command_limit = plant, params, dict(limits), float(command_limit)
        G, Tp, Gs, Gd = _design_model(plant, s.ts)
        A, B, C, D = (np.asarray(M, float) for M in (Gd.A, Gd.B, Gd.C, Gd.D))
        n, nu, nw, N = A.shape[0], 4, 4, s.horizon
        Bu, E = B[:, :nu], B[:, nu:]
        # the design state from the plant's: x = M (x_plant - x_ref), through T^+ (warp_free)
        labels = list(G.state_labels)
        sel = [labels.index(x) for x in Gs.state_labels]
        self._M = Tp[sel] / np.asarray(plant.state_scale, float)[None, :]
        self._xref = plant.reference.x
        # Bryson stage cost on y_z = Cz x + Dz u + Dw w, the LQR's (bryson_cost)
        lq = bryson_cost(Gd, limits, command_limit)
        Cz, Dz, Dw, W, K, P = (lq[k] for k in ("Cz", "Dz", "Dw", "W", "K", "P"))
        out = list(Gs.output_labels)
        self.lqr_gain = K                         # u = -K x: the LQR at ts on the design state
        # road known beyond the horizon: the LQ preview term, with the road's direct terms in the cost
        # (s_k = Ac'(P E w_k + s_(k+1)) + (Cz'W Dw - K' Dz'W Dw) w_k)
        delay = params.wheelbase / s.min_speed
        ahead = s.sensor_range if s.preview == "sensor" else 0.0
        known = {"none": 0.0, "wheelbase": delay, "sensor": delay + ahead}[s.preview]
        self.moves = max(N, int(math.ceil(known / s.ts)) + 1) if s.preview != "none" else N
        L = self.moves - N
        direct = Cz.T @ W @ Dw - K.T @ Dz.T @ W @ Dw
        self._tail = preview_tail(A, Bu, K, P, E, L, direct=direct)            # n x 4L
        # condensed prediction over x_0 .. x_N
        pw = [np.eye(n)]
        for _ in range(N):
            pw.append(A @ pw[-1])
        Sx = np.vstack(pw)                                                      # (N+1) n x n
        Su, Sw = np.zeros(((N + 1) * n, nu * N)), np.zeros(((N + 1) * n, nw * N))
        for k in range(1, N + 1):
            for i in range(k):
                Su[k * n:(k + 1) * n, i * nu:(i + 1) * nu] = pw[k - 1 - i] @ Bu
                Sw[k * n:(k + 1) * n, i * nw:(i + 1) * nw] = pw[k - 1 - i] @ E
        stage = slice(0, N * n)
        last = slice(N * n, (N + 1) * n)
        blk = lambda M: np.kron(np.eye(N), M)          # noqa: E731
        Yx, Yu, Yw = blk(Cz) @ Sx[stage], blk(Cz) @ Su[stage] + blk(Dz), blk(Cz) @ Sw[stage] + blk(Dw)
        Wb = blk(W)
        Hu = Yu.T @ Wb @ Yu + np.kron(np.eye(N), np.eye(nu) / command_limit ** 2) + Su[last].T @ P @ Su[last]
        self._Gx = Yu.T @ Wb @ Yx + Su[last].T @ P @ Sx[last]          # d(cost)/du / 2 = Hu u + Gx x0 + Gw w + Gt wt
        self._Gw = Yu.T @ Wb @ Yw + Su[last].T @ P @ Sw[last]
        self._Gt = Su[last].T @ self._tail
        Hu = 0.5 * (Hu + Hu.T)
        self._Hu_inv = np.linalg.solve(Hu, np.eye(nu * N))             # the unconstrained moves' map
        # constrained outputs on x_1 .. x_N: each corner's travel and dynamic tyre load
        ctr = [out.index(f"susp_travel_{c}") for c in CORNERS]
        cty = [out.index(f"tyre_force_dyn_{c}") for c in CORNERS]
        future = slice(n, (N + 1) * n)
        Ct, Cf = blk(C[ctr]), blk(C[cty])
        if np.any(D[ctr]) or np.any(D[cty]):
            raise ValueError("the travel or the tyre load depends directly on an input: not supported")
        op = plant.reference
        static = np.array([-params.corner_params(c).tyre_stiffness * op.state(f"tyre_ext_{c}") for c in CORNERS])
        # rows in units of their bound (travel per budget, tyre load per static load): slacks are relative
        rs = {"travel": np.full(4 * N, 1.0 / s.travel_budget), "tyre": np.tile(1.0 / static, N)}
        self._rows = {k: tuple(rs[k][:, None] * (Cm @ S[future]) for S in (Sx, Su, Sw))
                      for k, Cm in (("travel", Ct), ("tyre", Cf))}
        self._travel = np.ones(4 * N)
        self._tyre_low = -(1 - s.tyre_margin) * np.ones(4 * N) if s.lift_off else np.full(4 * N, -1e6)
        ns = 8
        nz = nu * N + ns
        H = np.zeros((nz, nz))
        H[:nu * N, :nu * N] = 2.0 * Hu
        H[nu * N:, nu * N:] = 2.0 * s.slack_quadratic * np.eye(ns)
        self._gs = s.penalty * np.ones(ns)
        Tt, Tf = self._rows["travel"][1], self._rows["tyre"][1]
        St = np.kron(np.ones((N, 1)), np.hstack([np.eye(4), np.zeros((4, 4))]))   # the corner's travel slack
        Sf = np.kron(np.ones((N, 1)), np.hstack([np.zeros((4, 4)), np.eye(4)]))
        self._H = H
        self._A = np.block([[Tt, -St], [-Tt, -St], [-Tf, -Sf]])
        self._lbx = np.concatenate([-np.ones(nu * N), np.zeros(ns)])
        self._ubx = np.concatenate([np.ones(nu * N), np.inf * np.ones(ns)])
        self.nz, self.nu, self.horizon = nz, nu, N
        self.measurements = (*plant.state_names, "road_vel_fl", "road_vel_fr")
        self.commands = plant.commands

    def x0(self, x_plant) -> np.ndarray:
        """The design state from the plant's state (SI)."""
        return self._M @ (np.asarray(x_plant, float) - self._xref)

    def qp(self, x0, w=None) -> dict:
        """The QP of one move for the design state ``x0`` and the known road ``w`` (``moves x 4`` [m/s], zeros
        where unknown; default none): ``h, g, a, lba, uba, lbx, ubx`` (CasADi's conic form)."""
        N = self.horizon
        w = np.zeros((self.moves, 4)) if w is None else np.asarray(w, float)
        if w.shape != (self.moves, 4):
            raise ValueError(f"the known road must be {self.moves} x 4 road velocities, got {w.shape}")
        wh, wt = w[:N].ravel(), w[N:].ravel()
        gu = 2.0 * (self._Gx @ x0 + self._Gw @ wh + (self._Gt @ wt if wt.size else 0.0))
        (tx, _, tw), (fx, _, fw) = self._rows["travel"], self._rows["tyre"]
        tr, fy = tx @ x0 + tw @ wh, fx @ x0 + fw @ wh
        uba = np.concatenate([self._travel - tr, self._travel + tr, -self._tyre_low + fy])
        return {"h": self._H, "g": np.concatenate([gu, self._gs]), "a": self._A, "lba": -np.inf * np.ones_like(uba),
                "uba": uba, "lbx": self._lbx, "ubx": self._ubx}

    def unconstrained(self, qp: dict) -> np.ndarray:
        """The QP's decision without constraints (no bounds either, slacks zero): the LQ-optimal moves for the
        known road.  Where it satisfies every constraint it is the QP's solution."""
        nU = self.nu * self.horizon
        return np.concatenate([-self._Hu_inv @ (0.5 * qp["g"][:nU]), np.zeros(self.nz - nU)])

    def unconstrained_move(self, x0, w=None) -> np.ndarray:
        """The first move without constraints: :meth:`unconstrained`'s first four entries."""
        return self.unconstrained(self.qp(x0, w))[:self.nu]

    def feasible(self, qp: dict, z) -> bool:
        """Whether ``z`` satisfies the QP's constraints and bounds."""
        return bool(np.all(qp["a"] @ z <= qp["uba"]) and np.all(z >= qp["lbx"]) and np.all(z <= qp["ubx"]))

    def kkt_tolerance(self, qp: dict) -> float:
        """The KKT residual a solution of ``qp`` may have (relative to the size of the moves' linear term, which
        holds the state's and the known road's)."""
        return self.settings.kkt_tol * max(1.0, float(np.abs(qp["g"][:self.nu * self.horizon]).max()))


class VehicleMPC:
    """The full vehicle's MPC in the loop's protocol: ``reset()``, ``set_road(road)``, ``step(t, m) -> u``;
    measures the plant's states, then ``road_vel_fl`` and ``road_vel_fr`` (module docstring)."""

    def __init__(self, params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                 settings: VehicleMPCSettings | None = None, name: str = "mpc-vehicle"):
        self.problem = q = VehicleMPCProblem(params, limits=limits, command_limit=command_limit, settings=settings)
        self.settings = q.settings
        self.params, self.dt, self.name = params, float(dt), name
        self.every = samples_per_move(q.settings.ts, dt, "MPC")
        self._nx = len(q.plant.state_names)
        self.measurements, self.commands = q.measurements, q.commands
        self.u0 = np.zeros(4)
        self.limits, self.command_limit = dict(limits), float(command_limit)
        self._sparsity = {"h": ca.DM(q._H).sparsity(), "a": ca.DM(q._A).sparsity()}
        self._Hdm, self._Adm = ca.DM(q._H), ca.DM(q._A)
        self._road = None
        self._delay = None
        self.info = {"limits": dict(limits), "command_limit": command_limit, "settings": q.settings}
        self.reset()

    wants_road = property(lambda self: self.settings.preview != "none")

    def set_road(self, road) -> None:
        """The run's road: its speed sets the wheelbase delay; with ``preview="sensor"`` the look-ahead sensor
        reads the front tracks ahead of the wheels (undelayed: a measurement delay of the loop is not applied to
        it).  The engine calls it before the run."""
        if not np.isclose(road.dt, self.dt):
            raise ValueError(f"road sample time {road.dt:g} s differs from the MPC's loop dt {self.dt:g} s")
        if not np.isclose(getattr(road, "wheelbase", self.params.wheelbase), self.params.wheelbase):
            raise ValueError(f"the road's wheelbase {road.wheelbase:g} m is not the car's {self.params.wheelbase:g} m")
        self._delay = int(round(self.params.wheelbase / (road.speed * self.dt)))
        self._road = road if self.settings.preview == "sensor" else None

    def reset(self) -> None:
        opts = {"printLevel": "none", "error_on_fail": False} if self.settings.solver == "qpoases" else \
            {"error_on_fail": False}
        with quiet_stdout():
            self._solver = ca.conic("vehicle_mpc_qp", self.settings.solver, self._sparsity, opts)
        self._k = 0
        self._u = np.zeros(4)
        self._z0 = None
        self._front = np.zeros((1024, 2))              # the front wheels' measured road velocities, by sample
        self.info.update(fallbacks=0, solves=0, unconstrained=0, solve_times=[], kkt_max=0.0, active=0)

    def known_road(self, k: int) -> np.ndarray:
        """What the controller knows at loop sample ``k`` of the road over the horizon and tail, averaged over
        each MPC interval (``moves x 4``, zeros where unknown)."""
        q, e = self.problem, self.every
        span = q.moves * e
        idx = k + np.arange(span)
        v = np.zeros((span, 4))
        if self.settings.preview == "none" or self._delay is None:
            return v.reshape(q.moves, e, 4).mean(axis=1)
        sensor = self._road is not None
        ahead = int(round(self.settings.sensor_range / self.dt))
        for cols, src in ((slice(0, 2), idx), (slice(2, 4), idx - self._delay)):   # the front sample met at idx
            measured = (src >= 0) & (src <= k)                 # the front wheels' measurements so far
            v[measured, cols] = self._front[src[measured]]
            if sensor:                                         # and the road the sensor sees ahead of them
                seen = (src > k) & (src <= k + ahead) & (src < len(self._road.velocity))
                v[seen, cols] = self._road.velocity[src[seen], 0:2]
        return v.reshape(q.moves, e, 4).mean(axis=1)

    def step(self, t: float, m) -> np.ndarray:
        m = np.asarray(m, float)
        k = self._k
        nx = self._nx
        if k >= len(self._front):
            self._front = np.vstack([self._front, np.zeros_like(self._front)])
        self._front[k] = m[nx:nx + 2]
        if k % self.every == 0:
            q = self.problem
            x0 = q.x0(m[:nx])
            w = self.known_road(k)
            d = q.qp(x0, w)
            N, nu = q.horizon, q.nu
            z = q.unconstrained(d)
            if q.feasible(d, z):          # the unconstrained moves meet every constraint: they are the optimum
                self.info["unconstrained"] += 1
                self._u = np.clip(z[:nu], -1.0, 1.0)
                self._z0 = None
                self._k += 1
                return self._u.copy()
            args = {"h": self._Hdm, "g": d["g"], "a": self._Adm, "lba": d["lba"], "uba": d["uba"], "lbx": d["lbx"],
                    "ubx": d["ubx"]}
            if self._z0 is not None:
                args["x0"] = self._z0
            t0 = time.perf_counter()
            sol = self._solver(**args)
            self.info["solve_times"].append(time.perf_counter() - t0)
            self.info["solves"] += 1
            z = np.asarray(sol["x"]).ravel()
            kkt = kkt_residual(d["h"], d["g"], d["a"], d["lba"], d["uba"], d["lbx"], d["ubx"], z,
                               np.asarray(sol["lam_a"]).ravel(), np.asarray(sol["lam_x"]).ravel())
            self.info["kkt_max"] = max(self.info["kkt_max"], kkt if np.isfinite(kkt) else np.inf)
            ok = bool(self._solver.stats()["success"]) and np.all(np.isfinite(z)) and kkt <= q.kkt_tolerance(d)
            if ok:
                u = z[:nu]
                self._z0 = np.concatenate([z[nu:nu * N], z[nu * (N - 1):nu * N], z[nu * N:]])
                self.info["active"] += int(np.max(z[nu * N:]) > 1e-9)
            else:
                u = q.unconstrained_move(x0, w)
                self.info["fallbacks"] += 1
                self._z0 = None
            self._u = np.clip(u, -1.0, 1.0)
        self._k += 1
        return self._u.copy()


def vehicle_mpc(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                settings: VehicleMPCSettings | None = None, name: str | None = None, summary: str = ""):
    """:class:`VehicleMPC` as a Design (``plant="full-vehicle"``)."""
    from .vehicle import _design

    s = VehicleMPCSettings() if settings is None else settings
    name = name or {"none": "mpc-vehicle", "wheelbase": "mpc-wheelbase-preview", "sensor": "mpc-lookahead"}[s.preview]
    ctrl = VehicleMPC(params, limits=limits, command_limit=command_limit, dt=dt, settings=s, name=name)
    what = {"none": "no preview", "wheelbase": "wheelbase preview (the rear wheels fed the road the front wheels met)",
            "sensor": f"wheelbase preview and a look-ahead sensor seeing {s.sensor_range:g} s ahead"}[s.preview]
    return _design(name, ctrl, params, summary=summary or (
        f"constrained linear MPC on the whole car ({s.horizon} moves of {s.ts * 1e3:g} ms) with {what}; travel "
        f"within {ctrl.settings.travel_budget * 1e3:.0f} mm{' and no tyre lift-off' if s.lift_off else ''}, soft"),
        details={"limits": dict(limits), "command_limit": command_limit, "settings": ctrl.settings})
