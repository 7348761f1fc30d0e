"""The physical limit of the hardware: the least body acceleration any valve command history achieves.

:func:`bound` answers, for one car and one road known in advance (full preview), how far any controller
could go: the valve command history, one value per sample held over it as the simulation holds a
controller's command, that minimises the RMS body acceleration of the **full nonlinear plant** within

* RMS suspension travel and RMS dynamic tyre load at most ``acceptance`` times the passive car's on the
  same road (default :data:`ACCEPTANCE`: 1.0 and 1.2, the ISO limits of the acceptance criteria);
* the valve command within its stroke, [-1, 1], changing by at most ``BoundSettings.slew`` (0.2 of the
  stroke) from one sample to the next: every shipped design's commands stay within it, and a command
  that jumps further rings the lines' lightly damped 600 Hz modes, which the transcription does not
  resolve (the replay then disagrees);
* no travel stop: the travel within the distance from the equilibrium to the nearer stroke end, less
  ``stop_margin``;
* both chamber pressures above the oil's vapour pressure (the model has no cavitation).

Two transcriptions, both on the simulator's scaled states and stage-wise ordered so the KKT system is
banded, the travel and tyre-load budgets carried as running sums from stage to stage, and the metrics
counted over the samples 0..N as a simulation counts them (an NLP that left the last sample out would
park the excess travel there):

* ``"shooting"`` (default, :func:`shooting_nlp`): multiple shooting on the simulator's own step (ROS2,
  ``substeps`` per sample, as the fused engine integrates); a stage is the state, the command and the
  sums, so the linear algebra is cheap and the cost is the step's exact Hessian.  Measured with
  ``tools/bound_experiment.py`` (upgraded set, class C at 60 km/h, seed 1): 0.5 s of road in 25 ipopt
  iterations and 48 s on one thread (25 s on two), 1 s in 60 and 240 s (one thread), the replay within
  0.6 % and 0.4 %; on 50 ms the step
  underrates the lines' ringing and the replay differs by 3 % (the bound warns).
* ``"collocation"`` (:func:`collocation_nlp`): Radau IIA on the plant's own equations, ``degree``
  points per interval and ``subintervals`` per sample (one interval per sample lets the optimiser ring
  the 600 Hz line modes, which it then does not resolve).  The replay agrees to 1e-4, but the factorisation
  of its larger stages is slow and ipopt fails beyond about half a second of road.

ipopt solves with exact Hessians from CasADi and a monotone barrier, warm-started from a causal design's
closed-loop run on the same road.  A bound is a trajectory the plant really follows: :func:`bound` replays
the optimal command history open loop through the ordinary simulation at the reference accuracy
(CVODES, rtol 1e-10) and reports both (``Bound.ratios`` from the NLP, ``Bound.replay_ratios`` from the
replay), with a warning when they differ by more than :data:`REPLAY_TOLERANCE` or ipopt did not
converge.  One NLP over a long road is slow: on 2 s (4 substeps) ipopt had not converged after 72
iterations of about 15 s each.  ``BoundSettings.window`` solves a long road in overlapping windows
instead: each window knows its stretch of road, starts from the state the previous one committed to, and
holds the travel and tyre-load budgets on the RMS *so far* at its end (the last window ends with the
road, so the stitched history meets the whole road's limits).  Being held at every window's end as well,
it is an achievable upper estimate of the one-NLP bound (a test holds it no better than the whole road's
bound).  ``tools/bound_study.py`` writes the study of 1 s roads the report reads; on so short a road the
ratios carry the start from rest, so compare designs with the bound on the same roads only.

:func:`lq_bound` is the theory the NLP machinery must reproduce: on a linear car with a quadratic cost,
the exact finite-horizon non-causal LQ optimum by the backward Riccati and feed-forward recursion of
dynamic programming (no optimiser); :func:`lq_check` solves the linear ideal-force car (seed 5.3) both
ways.  ``tests/test_bound.py`` holds the NLP to the LQ optimum and the replay to the NLP.

Examples
--------
>>> import hasctl
>>> from hasctl.roads import iso8608
>>> r = lq_check(hasctl.parameters.upgraded(), iso8608("C", speed=60 / 3.6, duration=0.2, seed=1))
>>> r["status"], abs(r["cost_nlp"] / r["cost_lq"] - 1) < 1e-6
('Solve_Succeeded', True)
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from ..model.parameters import Parameters
from ..model.roads import Road

__all__ = ["ACCEPTANCE", "RATIO_KEYS", "Bound", "BoundSettings", "PlaybackController", "bound", "collocation_nlp",
           "shooting_nlp", "lq_bound", "lq_check", "stored_bounds", "BOUND_DATA", "bound_efficiency",
           "stored_design_bounds", "tradeoff_efficiency", "check_at_design"]

#: the physical-limit study the report reads (``tools/bound_study.py`` writes it)
BOUND_DATA = Path(__file__).resolve().parents[1] / "data" / "bounds.json"

#: the default limits: RMS travel and tyre load against the passive car on the same road
ACCEPTANCE = {"susp_travel_rms": 1.0, "tyre_load_rms_rel": 1.2}
#: ipopt's statuses of a solved NLP
SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: how far the replay's ratios may be from the NLP's before the bound warns (the physical-limit study's 1 %)
REPLAY_TOLERANCE = 0.01
#: the ratios a bound reports (against the passive car on the same road)
RATIO_KEYS = ("body_acc_rms", "body_acc_wk_rms", "susp_travel_rms", "tyre_load_rms_rel")


@dataclass(frozen=True)
class BoundSettings:
    """How the full-preview NLP is transcribed and solved (module docstring).

    ``degree``: Radau collocation points per interval, ``subintervals`` intervals per sample (the
    hydraulic lines ring at about 600 Hz, above the 500 Hz Nyquist frequency of a 1 kHz command: one
    interval per sample lets the optimiser excite them unseen); ``tol``: ipopt's tolerance; ``max_iter``: its
    iteration limit; ``warm_start``: the catalogue design whose closed-loop run starts the solver (None:
    the passive-like zero command); ``stop_margin``: what the travel keeps from the stops [m]; ``slew``: the largest change of the command
    from one sample to the next (None: any); ``hessian``: ``"exact"`` (default) or
    ``"limited-memory"`` (ipopt's L-BFGS); ``mu_strategy``: ipopt's barrier update (``"monotone"``, the
    default, or ``"adaptive"``, faster where it converges);
    ``linear_solver``: ipopt's (``mumps`` ships with CasADi); ``print_level``: ipopt's output (0 silent);
    ``transcription``: ``"shooting"`` or ``"collocation"`` (module docstring); ``substeps``: the shooting
    step's ROS2 steps per sample; ``threads``: threads of the shooting step's map (2: 1.9x on two cores);
    ``ipopt``: further ipopt options.
    """

    transcription: str = "shooting"
    degree: int = 3
    subintervals: int = 2
    substeps: int = 8
    threads: int = 2
    tol: float = 1e-7
    max_iter: int = 400
    warm_start: str | None = "lqr"
    stop_margin: float = 0.005
    slew: float | None = 0.2
    hessian: str = "exact"
    mu_strategy: str = "monotone"
    linear_solver: str = "mumps"
    print_level: int = 0
    #: further ipopt options as ``(name, value)`` pairs (e.g. ``(("mumps_pivtol", 1e-8),)``)
    ipopt: tuple = ()
    #: solve the road in overlapping windows of this many seconds (None: the whole road at once), each
    #: committing ``commit`` seconds (default half the window) before the next starts from where it left
    window: float | None = None
    commit: float | None = None

    def __post_init__(self):
        if not (isinstance(self.degree, int) and 1 <= self.degree <= 5):
            raise ValueError(f"BoundSettings.degree {self.degree!r} must be an integer in 1..5")
        if self.transcription not in ("collocation", "shooting"):
            raise ValueError(f"BoundSettings.transcription {self.transcription!r} is not one of collocation, shooting")
        if not (isinstance(self.threads, int) and 1 <= self.threads <= 64):
            raise ValueError(f"BoundSettings.threads {self.threads!r} must be an integer in 1..64")
        if not (isinstance(self.substeps, int) and 1 <= self.substeps <= 64):
            raise ValueError(f"BoundSettings.substeps {self.substeps!r} must be an integer in 1..64")
        if not (isinstance(self.subintervals, int) and 1 <= self.subintervals <= 16):
            raise ValueError(f"BoundSettings.subintervals {self.subintervals!r} must be an integer in 1..16")
        if not (math.isfinite(self.tol) and self.tol > 0):
            raise ValueError(f"BoundSettings.tol {self.tol!r} must be positive")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise ValueError(f"BoundSettings.max_iter {self.max_iter!r} must be a positive integer")
        if self.hessian not in ("exact", "limited-memory"):
            raise ValueError(f"BoundSettings.hessian {self.hessian!r} is not one of exact, limited-memory")
        if self.mu_strategy not in ("monotone", "adaptive"):
            raise ValueError(f"BoundSettings.mu_strategy {self.mu_strategy!r} is not one of monotone, adaptive")
        if self.slew is not None and not (math.isfinite(self.slew) and 0 < self.slew <= 2):
            raise ValueError(f"BoundSettings.slew {self.slew!r} must be in (0, 2] (command change per sample) or None")
        if self.window is not None and not (isinstance(self.window, (int, float)) and math.isfinite(self.window)
                                            and self.window > 0):
            raise ValueError(f"BoundSettings.window {self.window!r} s must be positive or None")
        if self.commit is not None and not (isinstance(self.commit, (int, float)) and math.isfinite(self.commit)
                                            and 0 < self.commit <= (self.window or math.inf)):
            raise ValueError(f"BoundSettings.commit {self.commit!r} s must be positive and at most the window")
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


def _layout(plant, N: int, nz: int, sums: int, power: bool = False) -> dict:
    """The decision vector both transcriptions share, stage-wise: for each sample the state, the command,
    ``nz`` transcription variables and ``sums`` running sums; then the final state and sums.  With the
    sampled outputs (body_acc, susp_travel, tyre_force_dyn) at the samples 0..N (``"Y_all"``; the last
    with the last command held, as a simulation's metrics count it: an NLP that left it out would park
    the excess travel there) and at 0..N-1 (``"Y"``), functions of ``w`` and the road velocities ``v``
    (N + 1 values); with ``power`` a fourth row, the pump's shaft power (:mod:`hasctl.model.power`)."""
    n, nu = len(plant.state_names), len(plant.input_names) - 1
    x, u, vr = ca.SX.sym("x", n), ca.SX.sym("u", nu), ca.SX.sym("v")
    xs, us = ca.DM(plant.state_scale) * x, ca.vertcat(u, vr)
    yx = plant.output(xs, us)
    rows = [yx[plant.output_names.index(k)] for k in ("body_acc", "susp_travel", "tyre_force_dyn")]
    if power:
        rows.append(plant.signals(xs, us)[plant.signal_names.index("pump_power")])
    outputs = ca.Function("outputs", [x, u, vr], [ca.vertcat(*rows)])
    stage = n + nu + nz + sums
    W = ca.MX.sym("w", stage * N + n + sums)
    V = ca.MX.sym("v", 1, N + 1)
    S = ca.reshape(W[:stage * N], stage, N)
    X, U = S[:n, :], S[n:n + nu, :]
    XN = W[stage * N:stage * N + n]
    Y = outputs.map(N)(X, U, V[:, :N])
    return {"w": W, "v": V, "Y": Y, "Y_all": ca.horzcat(Y, outputs(XN, U[:, -1], V[:, N])), "stage": stage,
            "n": n, "nu": nu, "X": X, "U": U, "XN": XN, "Z": S[n + nu:n + nu + nz, :], "S": S[n + nu + nz:, :],
            "SN": W[stage * N + n:], "nz": nz}


def collocation_nlp(plant, N: int, dt: float, degree: int, sub: int, *, sums: int = 0, power: bool = False) -> dict:
    """The collocation NLP's pieces for ``N`` samples of ``sub`` Radau intervals each: the decision vector
    ``w`` (stage-wise: for each sample the state, the command, the collocation states and ``sums``
    running sums; then the final state and sums), the residuals (equalities), and the sampled outputs
    (body_acc, susp_travel, tyre_force_dyn) at the samples 0..N as functions of ``w`` and the road
    velocities ``v`` (a parameter, N + 1 values).  Radau's last point is its interval's end, so the next
    interval starts there and needs no node of its own.  A running sum ``S`` (rows of ``"S"``, the final
    values ``"SN"``) is a sum over the samples carried stage to stage, so that a constraint on a sum of
    squares over the whole road stays banded in the KKT system (a dense row would fill the factorisation
    in)."""
    n, nu = len(plant.state_names), len(plant.input_names) - 1
    scale = ca.DM(plant.state_scale)
    tr = _layout(plant, N, n * degree * sub, sums, power)
    X, U, V, XN = tr["X"], tr["U"], tr["v"], tr["XN"]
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
    # each sample's collocation states are vec(n x degree sub) in its stage: reshaped, sample k's block is
    # the columns k*degree*sub .. , the layout the mapped interval function reads
    resid, ends = interval.map(N)(X, ca.reshape(tr["Z"], n, degree * sub * N), U, V[:, :N])
    tr["g_eq"] = ca.vertcat(ca.vec(resid), ca.vec(ends - ca.horzcat(X[:, 1:], XN)))
    return tr


def shooting_nlp(plant, N: int, dt: float, substeps: int, *, sums: int = 0, threads: int = 1,
                 power: bool = False) -> dict:
    """:func:`collocation_nlp`'s pieces for multiple shooting on the simulator's own step: each sample's
    state is a decision variable and the next one must equal the plant step from it
    (:func:`hasctl.simulation.integrators.rosenbrock_step`, ``substeps`` ROS2 steps per sample, one
    Jacobian per sample, as the fused engine integrates), so a stage holds only the state, the command
    and the sums: the KKT system is banded with the width of one stage.  The steps and their derivatives,
    where the time goes, are mapped over the samples on ``threads`` threads."""
    from ..simulation.integrators import rosenbrock_step

    phi = rosenbrock_step(plant, dt=dt, substeps=substeps, jacobian_every=substeps)
    tr = _layout(plant, N, 0, sums, power)
    X, U, V = tr["X"], tr["U"], tr["v"]
    ends = (phi.map(N, "thread", threads) if threads > 1 else phi.map(N))(X, ca.vertcat(U, V[:, :N]))
    tr["g_eq"] = ca.vec(ends - ca.horzcat(X[:, 1:], tr["XN"]))
    return tr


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
    warnings: list = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.status in SOLVED

    def to_json(self) -> dict:
        """The contract's JSON: ``ratios``, ``replay_ratios`` and ``metrics`` beside the solver's account."""
        num = (int, float, np.floating, np.integer)
        return {"ratios": {k: float(v) for k, v in self.ratios.items()},
                "replay_ratios": {k: float(v) for k, v in self.replay_ratios.items()},
                "metrics": {k: float(v) for k, v in self.metrics.items() if isinstance(v, num)},
                "replay_metrics": {k: float(v) for k, v in self.replay.metrics.items() if isinstance(v, num)},
                "limits": dict(self.limits), "status": self.status, "iterations": self.iterations,
                "solve_s": self.solve_s, "road": self.road.name, "speed": self.road.speed,
                "duration": self.road.duration, "samples": len(self.u), "warnings": list(self.warnings), **self.info}


def bound(params: Parameters, road: Road, *, acceptance: dict | None = None, preview: str = "full",
          settings: BoundSettings | None = None, replay: bool = True, power_budget: float | None = None,
          at_design: str | None = None) -> Bound:
    """The least RMS body acceleration any valve command history achieves on ``road`` with the whole road
    known (module docstring); ``acceptance`` overrides :data:`ACCEPTANCE` (ratios against the passive car,
    keys ``susp_travel_rms``, ``tyre_load_rms_rel``); ``power_budget`` [W] bounds the pump's mean shaft power
    over the road (:mod:`hasctl.model.power`: what a variable supply draws follows the commands; a fixed
    pump's hardly does), on the whole road at once (not with windows).

    ``at_design`` (a catalogue design's name, in place of ``acceptance``) asks for the bound at that design's
    own trade-off: its closed-loop run on the road (:func:`hasctl.studies.evaluate.evaluate`, with its sensor
    noise) sets the limits, its own RMS travel and tyre load against passive, and starts the solver.  With
    windows, each window's budgets are the design's own running sums of squares at its end (not the passive
    car's scaled by the limits), so that the design's own history meets them all; but once a window departs
    from the design the later windows start elsewhere, and the stitched result, like any windowed one, is an
    upper estimate of the bound at those limits, not sure to ride better than the design
    (:func:`tradeoff_efficiency` counts the roads where it does).  ``info["design_ratios"]`` holds the
    design's ratios."""
    from ..errors import ArgumentError
    from ..model.hydraulic import HydraulicSuspension
    from ..simulation.closedloop import simulate
    from ..simulation.metrics import time_metrics
    from .evaluate import passive_run, ratios

    if not isinstance(params, Parameters):
        raise ArgumentError(f"params must be hasctl.Parameters, not {type(params).__name__}")
    if not isinstance(road, Road):
        raise ArgumentError(f"road must be a hasctl.roads.Road, not {type(road).__name__}")
    if preview != "full":
        raise ValueError(f"preview {preview!r}: only 'full' (the whole road known in advance) is a bound")
    settings = BoundSettings() if settings is None else settings
    if not isinstance(settings, BoundSettings):
        raise ArgumentError(f"settings must be a BoundSettings, not {type(settings).__name__}")
    if power_budget is not None:
        if not (isinstance(power_budget, (int, float)) and math.isfinite(power_budget) and power_budget > 0):
            raise ValueError(f"power_budget {power_budget!r} W must be a positive number (the pump's mean shaft power)")
        if settings.window is not None:
            raise ValueError("power_budget holds over the whole road: solve it without windows")
    if at_design is not None:
        check_at_design(at_design, params)
        if acceptance is not None:
            raise ValueError("at_design sets the limits (the design's own travel and tyre load): give acceptance "
                             "or at_design, not both")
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
    own = None
    if at_design is not None:
        from .. import registry
        from .evaluate import evaluate

        own = evaluate(registry.design(at_design, params, dt=road.dt), road, passive=pas)
        limits = {k: float(own.ratios[k]) for k in ACCEPTANCE}
        if not all(math.isfinite(v) and v > 0 for v in limits.values()):
            raise ValueError(f"at_design {at_design!r}: its travel and tyre-load ratios on {road.name} are "
                             f"{limits}: a road that moves neither car gives no trade-off to bound")
        settings = dataclasses.replace(settings, warm_start=at_design)
    static = plant.static_tyre_load
    # the budgets: sums of squares up to each sample whose totals hold the RMS over 0..N to the limits; the
    # passive car's scaled by the limits, or at a design's own trade-off the design's own
    ref, gain = (pas, limits) if own is None else (own.result, dict.fromkeys(ACCEPTANCE, 1.0))
    cum_t = np.cumsum(ref.output("susp_travel")[:N + 1] ** 2) * gain["susp_travel_rms"] ** 2
    cum_f = np.cumsum(ref.output("tyre_force_dyn")[:N + 1] ** 2) * gain["tyre_load_rms_rel"] ** 2
    a0 = pas.metrics["body_acc_rms"]
    Nw = N if settings.window is None else min(N, max(2, int(round(settings.window / dt))))
    starts = _window_starts(N, Nw, settings, dt)
    empty = [s0 for s0 in starts if min(cum_t[s0 + Nw], cum_f[s0 + Nw]) <= 0]
    if empty:
        raise ValueError(f"the road has not moved the car by {(empty[0] + Nw) * dt:g} s (the travel or tyre-load "
                         f"budget is zero there)" + ("; give a window that reaches further into the road"
                                                     if len(starts) > 1 else ""))
    nlp = _window_nlp(plant, params, Nw, dt, settings, power_budget=power_budget)
    n, nu, stage = nlp["n"], nlp["nu"], nlp["stage"]
    scale = np.asarray(plant.state_scale, float)
    guess = _warm_start(plant, road, settings, N, n, nu, scale, pts=nlp["pts"], run=None if own is None else own.result)
    U, Xs, Ys, Ps = np.zeros((N, nu)), np.zeros((N + 1, n)), np.zeros((3, N + 1)), np.zeros(N + 1)
    z = plant.reference.x / scale
    used, prev, t0, statuses, iters = np.zeros(2), None, time.perf_counter(), [], 0
    for j, s0 in enumerate(starts):
        e = s0 + Nw
        keep = (starts[j + 1] if j + 1 < len(starts) else N) - s0   # the samples this window commits
        budget = np.array([cum_t[e], cum_f[e]])
        w0 = _window_guess(guess, prev, s0, Nw, n, nu, stage, z, used / budget, budget, nlp["pts"])
        u_last = U[s0 - 1, 0] if s0 > 0 else 0.0
        pw = np.r_[road.velocity[s0:e + 1], budget, a0, u_last]
        sol, stats = _solve_window(nlp, w0, z, used / budget, pw, first=s0 == 0)
        statuses.append(str(stats.get("return_status")))
        iters += int(stats.get("iter_count", 0))
        w = np.asarray(sol["x"]).ravel()
        S = w[:stage * Nw].reshape(Nw, stage)
        Xw = np.vstack([S[:, :n], w[stage * Nw:stage * Nw + n][None, :]])
        yw = np.asarray(nlp["outputs"](w, pw))
        U[s0:s0 + keep] = S[:keep, n:n + nu]
        Xs[s0:s0 + keep + 1] = Xw[:keep + 1]
        Ys[:, s0:s0 + keep + 1] = yw[:3, :keep + 1]
        if power_budget is not None:
            Ps[s0:s0 + keep + 1] = yw[3, :keep + 1]
        used = used + np.array([np.sum(yw[1, :keep] ** 2), np.sum(yw[2, :keep] ** 2)])
        z, prev = Xw[keep], (s0, w, yw)
    solve_s = time.perf_counter() - t0
    u = np.clip(U.ravel(), -1.0, 1.0)
    X = Xs * scale
    status = next((st for st in statuses if st not in SOLVED), statuses[0])
    # the NLP's own metrics, from its states at the samples 0..N (as a simulation's metrics count them)
    every = time_metrics(t=road.t, signals=dict(zip(("body_acc", "susp_travel", "tyre_force_dyn"), Ys)),
                         static_tyre_load=static, travel_limit=plant.travel_to_stop)
    metrics = {k: every[k] for k in RATIO_KEYS}
    nlp_ratios = {k: metrics[k] / pas.metrics[k] for k in RATIO_KEYS}
    if power_budget is not None:
        metrics["pump_power_mean"] = float(np.mean(Ps))
    rep, rep_ratios, warns = None, {}, []
    if replay:
        rep = simulate(plant, PlaybackController(u, dt=dt), road, engine="reference", name="bound")
        rep_ratios = {k: v for k, v in ratios(rep.metrics, pas.metrics).items() if k in RATIO_KEYS}
        gap = {k: abs(rep_ratios[k] / nlp_ratios[k] - 1) for k in RATIO_KEYS}
        if power_budget is not None:
            gap["pump_power_mean"] = abs(rep.metrics["pump_power_mean"] / metrics["pump_power_mean"] - 1)
        worst = max(gap, key=gap.get)
        if gap[worst] > REPLAY_TOLERANCE:
            warns.append(f"the replay through the reference simulation differs from the NLP by {gap[worst]:.1%} on "
                         f"{worst}: the transcription does not resolve this road (shorter than about 0.5 s with "
                         f"shooting; try --transcription collocation)")
    if status not in SOLVED:
        warns.append(f"ipopt did not converge ({status}"
                     + (f" in {sum(st not in SOLVED for st in statuses)} of {len(statuses)} windows" if len(starts) > 1
                        else "") + "): the replayed command history is achievable, not proven optimal")
    info = {"params": params.name, "transcription": settings.transcription, "degree": settings.degree,
            **({"power_budget": float(power_budget)} if power_budget is not None else {}),
            "subintervals": settings.subintervals, "substeps": settings.substeps, "slew": settings.slew,
            "warm_start": settings.warm_start}
    if own is not None:
        info.update(at_design=at_design,
                    design_ratios={k: float(own.ratios[k]) for k in ("body_acc_rms", *ACCEPTANCE)})
    if len(starts) > 1:
        info.update(windows=len(starts), window=Nw * dt, commit=_commit(Nw, settings, dt) * dt,
                    window_statuses=statuses)
    return Bound(u=u, x=X, metrics=metrics, ratios=nlp_ratios, replay=rep, replay_ratios=rep_ratios, passive=pas,
                 status=status, iterations=iters, solve_s=solve_s, limits=limits, road=road, warnings=warns, info=info)


def check_at_design(name: str, params: Parameters, *, option: str = "at_design") -> None:
    """Refuse a name that is not a catalogue design of the hydraulic car with weights for ``params`` (the
    message names the ``option`` it came from)."""
    from .. import registry

    entry = registry.CATALOGUE.get(name)
    if entry is None or entry.plant != "hydraulic" or not registry.has_weights(name, params):
        raise ValueError(f"{option} {name!r} is not a catalogue design of the hydraulic car with weights for "
                         f"{params.name!r}; those are "
                         + ", ".join(k for k, e in registry.CATALOGUE.items()
                                     if e.plant == "hydraulic" and registry.has_weights(k, params)))


def _commit(Nw: int, settings, dt: float) -> int:
    """The samples a window commits before the next one starts."""
    c = settings.commit if settings.commit is not None else 0.5 * Nw * dt
    return max(1, min(Nw, int(round(c / dt))))


def _window_starts(N: int, Nw: int, settings, dt: float) -> list[int]:
    """Where the windows start: every ``commit`` samples, the last one ending at the road's end."""
    if Nw >= N:
        return [0]
    c = _commit(Nw, settings, dt)
    starts = list(range(0, N - Nw, c))
    return starts + [N - Nw]


def _window_nlp(plant, params, N: int, dt: float, settings, *, power_budget: float | None = None) -> dict:
    """The NLP of ``N`` samples from a given state with running sums already in use: parameters the road
    velocities (N + 1), the travel and tyre-load budgets (sums of squares up to the window's end) and the
    passive car's RMS body acceleration (the cost's scale); the initial state and sums are fixed through
    the variables' bounds."""
    power = power_budget is not None
    if settings.transcription == "collocation":
        tr = collocation_nlp(plant, N, dt, settings.degree, settings.subintervals, sums=2, power=power)
    else:
        tr = shooting_nlp(plant, N, dt, settings.substeps, sums=2, threads=settings.threads, power=power)
    n, nu, stage = tr["n"], tr["nu"], tr["stage"]
    scale = np.asarray(plant.state_scale, float)
    P = ca.MX.sym("p", N + 5)             # road velocities, the two budgets, the cost scale, the last command
    Y = ca.substitute([tr["Y_all"]], [tr["v"]], [P[:N + 1].T])[0]
    eq = ca.substitute([tr["g_eq"]], [tr["v"]], [P[:N + 1].T])[0]
    t_lim, f_lim, a0 = P[N + 1], P[N + 2], P[N + 3]
    acc, travel, tyre = Y[0, :], Y[1, :], Y[2, :]
    J = ca.sumsqr(acc) / ((N + 1) * a0 ** 2)
    # the travel and tyre-load budgets as running sums of their squares over the samples, each sample's
    # share added stage to stage: S[:, k+1] = S[:, k] + q_k, SN + q_N <= 1 (S[:, 0]: what earlier windows used)
    q = ca.vertcat(travel ** 2 / t_lim, tyre ** 2 / f_lim)
    Ssum = ca.horzcat(tr["S"], tr["SN"])
    g_sum = ca.vec(Ssum[:, 1:] - Ssum[:, :-1] - q[:, :N])
    g = ca.vertcat(eq, g_sum, tr["SN"] + q[:, N])
    neq = eq.numel() + g_sum.numel()
    lbg = np.r_[np.zeros(neq), -np.inf, -np.inf]
    ubg = np.r_[np.zeros(neq), 1.0, 1.0]
    if power:                               # the pump's mean shaft power over the samples 0..N
        g = ca.vertcat(g, ca.sum2(Y[3, :]) / ((N + 1) * power_budget))
        lbg, ubg = np.r_[lbg, -np.inf], np.r_[ubg, 1.0]
    if settings.slew is not None:          # the command's change per sample
        du = ca.vec(tr["U"][:, 1:] - tr["U"][:, :-1])
        g = ca.vertcat(g, du)
        lbg = np.r_[lbg, -settings.slew * np.ones(du.numel())]
        ubg = np.r_[ubg, settings.slew * np.ones(du.numel())]
        # and from the command the previous window committed to its first (freed in the first window)
        g = ca.vertcat(g, tr["U"][0, 0] - P[N + 4])
        lbg, ubg = np.r_[lbg, -settings.slew], np.r_[ubg, settings.slew]
    # simple bounds: the command; travel away from the stops and chamber pressures above vapour, at every
    # state variable (nodes and collocation points)
    x_ref = plant.reference.x
    reach = plant.travel_to_stop - settings.stop_margin
    lo_x, hi_x = np.full(n, -np.inf), np.full(n, np.inf)
    i_s = plant.state_index("spring_ext")
    lo_x[i_s], hi_x[i_s] = (x_ref[i_s] - reach) / scale[i_s], (x_ref[i_s] + reach) / scale[i_s]
    for name in ("p_a", "p_b"):
        lo_x[plant.state_index(name)] = params.vapour_pressure / scale[plant.state_index(name)]
    pts = tr["nz"] // n
    # the sums are defined by their equalities: bounding them at zero would put a barrier on the road's
    # first samples, where they are zero
    lo_stage = np.r_[lo_x, -np.ones(nu), np.tile(lo_x, pts), -np.inf, -np.inf]
    hi_stage = np.r_[hi_x, np.ones(nu), np.tile(hi_x, pts), np.inf, np.inf]
    lbw, ubw = np.r_[np.tile(lo_stage, N), lo_x, -np.inf, -np.inf], np.r_[np.tile(hi_stage, N), hi_x, np.inf, np.inf]
    opts = {"ipopt": {**dict(settings.ipopt), "tol": settings.tol, "max_iter": settings.max_iter,
                      "print_level": settings.print_level, "linear_solver": settings.linear_solver,
                      "mu_strategy": settings.mu_strategy, "sb": "yes",
                      "print_timing_statistics": "yes" if settings.print_level >= 5 else "no"},
            "print_time": False}
    if settings.hessian == "limited-memory":
        opts["ipopt"]["hessian_approximation"] = "limited-memory"
    solver = ca.nlpsol("bound", "ipopt", {"x": tr["w"], "p": P, "f": J, "g": g}, opts)
    return {"solver": solver, "lbw": lbw, "ubw": ubw, "lbg": lbg, "ubg": ubg, "n": n, "nu": nu, "stage": stage,
            "pts": pts, "outputs": ca.Function("y", [tr["w"], P], [Y]), "joint": settings.slew is not None}


def _solve_window(nlp, w0, z0, sums0, p, *, first: bool):
    """Solve one window from the scaled state ``z0`` with the running sums starting at ``sums0`` (and, but
    for the first window, the slew from the last committed command, ``p``'s last value)."""
    n, stage = nlp["n"], nlp["stage"]
    lbw, ubw = nlp["lbw"].copy(), nlp["ubw"].copy()
    lbw[:n], ubw[:n] = z0, z0
    lbw[stage - 2:stage], ubw[stage - 2:stage] = sums0, sums0
    lbg, ubg = nlp["lbg"].copy(), nlp["ubg"].copy()
    if nlp["joint"] and first:
        lbg[-1], ubg[-1] = -np.inf, np.inf
    sol = nlp["solver"](x0=w0, p=p, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
    return sol, nlp["solver"].stats()


def _window_guess(guess, prev, s0: int, Nw: int, n: int, nu: int, stage: int, z0, sums0, budget, pts) -> np.ndarray:
    """A window's starting point: the previous window's solution where they overlap (its states, commands
    and squared travel and tyre load), the causal design's run after it; its first state the committed one,
    its running sums the sums of the guess's squares."""
    Z, Uc, Zc, q = (a[s0:s0 + Nw + 1] for a in (guess["Z"], guess["U"], guess["Zc"], guess["q"]))
    Z, Uc, Zc, q = Z.copy(), Uc[:Nw].copy(), Zc[:Nw].copy(), q.copy()
    if prev is not None:
        p0, w, yw = prev
        Sp = w[:stage * Nw].reshape(Nw, stage)
        off = s0 - p0
        m = Nw - off                         # samples of the previous window after s0
        Z[:m], Uc[:m], Zc[:m] = Sp[off:, :n], Sp[off:, n:n + nu], Sp[off:, n + nu:n + nu + n * pts]
        Z[m] = w[stage * Nw:stage * Nw + n]
        q[:m + 1] = yw[1:3, off:].T ** 2
    Z[0] = z0
    q = q / budget[None, :]
    run = sums0[None, :] + np.vstack([np.zeros((1, 2)), np.cumsum(q[:Nw], axis=0)])
    S = np.hstack([Z[:-1], Uc, Zc, run[:Nw]])
    return np.r_[S.ravel(), Z[-1], run[Nw]]


def _warm_start(plant, road, settings, N, n, nu, scale, *, pts, run=None) -> dict:
    """A causal design's closed-loop run on the whole road (``run`` if already made; scaled states at the
    samples, its commands, the collocation states interpolated between the samples, its squared travel and
    tyre load per sample), or the equilibrium with zero command (also for a car the catalogue holds no
    weights for); the windows slice it."""
    from .. import registry
    from ..simulation.closedloop import simulate

    if settings.warm_start is not None and not registry.has_weights(settings.warm_start, plant.params):
        settings = dataclasses.replace(settings, warm_start=None)
    if settings.warm_start is None:
        X = np.tile(plant.reference.x, (N + 1, 1))
        U = np.zeros((N + 1, nu))
        q = np.zeros((N + 1, 2))
    else:
        r = run if run is not None else simulate(plant, registry.design(settings.warm_start, plant.params,
                                                                        dt=road.dt).controller, road)
        X, U = r.x, np.vstack([r.u[:N, :nu], r.u[N - 1:N, :nu]])
        q = np.c_[r.output("susp_travel") ** 2, r.output("tyre_force_dyn") ** 2]
    Zs = X / scale
    _, tau = _radau(settings.degree)
    frac = np.concatenate([(m + tau[1:]) / settings.subintervals for m in range(settings.subintervals)]) if pts else []
    nxt = np.vstack([Zs[1:], Zs[-1:]])
    Zc = np.concatenate([Zs] + [Zs + f * (nxt - Zs) for f in frac], axis=1)[:, n:]
    return {"Z": Zs, "U": U, "Zc": Zc, "q": q}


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
    sol = solver(x0=w0, p=road.velocity[:N + 1][None, :], lbx=lbw, ubx=ubw, lbg=np.zeros(neq), ubg=np.zeros(neq))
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


def stored_bounds(params: Parameters) -> dict | None:
    """The stored physical-limit study of a named parameter set (:data:`BOUND_DATA`, written by
    ``tools/bound_study.py``), its roads rebuilt: ``{"bounds": [{"road": Road, "ratios", "replay_ratios",
    "status", ...}], "settings": {...}}``; None when the file holds none for exactly this car."""
    import json

    from ..model.parameters import SETS

    if params.name not in SETS or SETS[params.name]() != params or not BOUND_DATA.is_file():
        return None
    study = json.loads(BOUND_DATA.read_text()).get("sets", {}).get(params.name)
    if not study:
        return None
    return dict(study, bounds=[dict(b, road=_study_road(b["road"]), road_spec=b["road"]) for b in study["bounds"]])


def stored_design_bounds(params: Parameters, name: str) -> dict | None:
    """The stored bounds at the catalogue design ``name``'s own trade-off on a named parameter set
    (``python tools/bound_study.py --at-design NAME``): on each road the limits are the design's own RMS
    travel and tyre load there (``design_ratios``), roads rebuilt as in :func:`stored_bounds`; None when the
    file holds none for exactly this car and design."""
    study = stored_bounds(params)
    if study is None or name not in study.get("at_design", {}):
        return None
    rows = study["at_design"][name]
    return dict(rows, bounds=[dict(b, road=_study_road(b["road"]), road_spec=b["road"]) for b in rows["bounds"]])


def _study_road(r: dict):
    """The road of a stored study's row."""
    from ..model.roads import iso8608

    return iso8608(r["road_class"], speed=r["speed_kmh"] / 3.6, duration=r["duration"], seed=r["seed"])


#: how far a design's ratios may have moved from those a stored trade-off bound was solved at before the
#: bound is taken as another design's (:func:`tradeoff_efficiency`)
TRADEOFF_TOLERANCE = 0.005


def tradeoff_efficiency(design, *, runs: list | None = None) -> dict | None:
    """A catalogue design against the physical limit at its own trade-off (:func:`stored_design_bounds`):
    on each stored road the bound solved with the design's own RMS travel and tyre load as the limits.
    ``acc`` the design's mean body-acceleration ratio, ``bound`` the replays' mean, ``efficiency`` the bound's
    over the design's, ``limits`` the mean travel and tyre-load ratios it was solved at; ``runs`` the design's
    ratios on those roads if already computed.  None without a stored study for this car and design name;
    ``stale: True`` (and no efficiency) when the design no longer rides those roads at the ratios the bound
    was solved at, within :data:`TRADEOFF_TOLERANCE` (its weights or model changed: solve it again).
    ``below``: on how many roads the replayed bound rides better than the design; ``converged``: on how many
    every NLP met ipopt's tolerance (a window stopped short of it leaves a command history the replay still
    checks, only a less tight estimate).  A study solved in windows
    is an upper estimate of the bound (module docstring), and at a design's own trade-off, where both limits
    bind from the first window on, one that each window sees a second of road can ride worse than the
    design itself: on those roads it bounds nothing, and ``efficiency`` overstates how near the design is."""
    from .evaluate import evaluate

    study = stored_design_bounds(design.params, design.name)
    if study is None or design.controller is None:
        return None
    runs = [evaluate(design, b["road"]).ratios for b in study["bounds"]] if runs is None else runs
    keys = ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")
    moved = max(abs(r[k] / b["design_ratios"][k] - 1) for r, b in zip(runs, study["bounds"]) for k in keys)
    out = {"roads": len(runs), "moved": float(moved), "stale": bool(moved > TRADEOFF_TOLERANCE),
           "limits": {k: float(np.mean([b["limits"][k] for b in study["bounds"]])) for k in ACCEPTANCE}}
    if out["stale"]:
        return out
    acc = float(np.mean([r["body_acc_rms"] for r in runs]))
    lim = float(np.mean([b["replay_ratios"]["body_acc_rms"] for b in study["bounds"]]))
    below = sum(b["replay_ratios"]["body_acc_rms"] < r["body_acc_rms"] for r, b in zip(runs, study["bounds"]))
    converged = sum(bool(b["success"]) for b in study["bounds"])
    return {**out, "acc": acc, "bound": lim, "efficiency": lim / acc, "below": int(below), "converged": converged}


def bound_efficiency(design, *, runs: list | None = None) -> dict | None:
    """A design on the roads of the stored physical-limit study of its car (:func:`stored_bounds`): its mean
    body-acceleration ratio there (``acc``), the bound's (``bound``, from the replays) and the efficiency,
    the bound's over the design's (1: the design reaches the limit); ``runs`` the design's ratios on those
    roads if already computed; None without a study for the car or for a design without a valve controller."""
    from .evaluate import evaluate

    study = stored_bounds(design.params)
    if study is None or design.controller is None or design.plant != "hydraulic":
        return None
    runs = [evaluate(design, b["road"]).ratios for b in study["bounds"]] if runs is None else runs
    acc = [r["body_acc_rms"] for r in runs]
    lim = [b["replay_ratios"]["body_acc_rms"] for b in study["bounds"]]
    return {"acc": float(np.mean(acc)), "bound": float(np.mean(lim)), "efficiency": float(np.mean(lim) / np.mean(acc)),
            "roads": len(acc)}
