"""Synthesis procedures that return :class:`~hasctl.synthesis.design.Design` values.

Each function builds the plant for ``params``, synthesises the controller on its exact linear model,
adds the supply monitor to every valve design (:mod:`hasctl.synthesis.monitor`; ``monitor=False``
leaves it out) and returns a Design with its linear equivalent, sensor noise and report data.  The
catalogue (:mod:`hasctl.registry`) calls these with the weights it has chosen; a design script calls
them with its own.

Examples
--------
>>> import hasctl
>>> d = lqr(hasctl.parameters.thesis(), limits={"body_acc": 1.0, "susp_travel": 0.04, "tyre_force_dyn": 1e3},
...         name="my-lqr")
>>> d.name, d.is_lti, d.linear_equivalent.dt
('my-lqr', True, 0.001)
"""

from __future__ import annotations

import dataclasses
import functools

import control
import numpy as np

from ..model.parameters import Parameters
from .controllers import ConstantController, LinearController
from .design import ConstraintUse, Design, LoopShapes, RobustnessCheck, as_state_space
from .failsafe import add_supervisor

__all__ = ["lqr", "lqg", "hinf_ls", "mpc", "nmpc", "skyhook", "passive", "valve_closed", "ideal_lqr", "MPC_TS"]

#: the linear MPCs' move interval [s]: at 5 ms the hold let the wheel-hop band through (docs/designs.md)
MPC_TS = 2e-3


def _rebuildable(fn):
    """A procedure whose Designs rebuild themselves in another process by calling it again with the same
    arguments (cheaper and more robust than pickling compiled solvers)."""
    @functools.wraps(fn)
    def wrapper(params, **kw):
        d = fn(params, **kw)
        return dataclasses.replace(d, rebuild=(_call, (fn.__name__, params, kw)))
    return wrapper


def _call(name: str, params, kw) -> Design:
    return globals()[name](params, **kw)


def _check_limits(limits, what: str) -> dict:
    if not isinstance(limits, dict) or not limits:
        raise ValueError(f"{what}: limits must be a non-empty dict of output name -> largest acceptable value (SI), "
                         f"e.g. {{'body_acc': 1.0, 'susp_travel': 0.03, 'tyre_force_dyn': 3000.0}}")
    for k, v in limits.items():
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{what}: limit for {k!r} must be a positive number, got {v!r}")
    return dict(limits)


def _hydraulic(params: Parameters):
    from .design import PLANTS

    if not isinstance(params, Parameters):
        raise ValueError(f"params must be hasctl.Parameters, not {type(params).__name__}")
    return PLANTS["hydraulic"](params)


def _finish(name, ctrl, params, *, plant="hydraulic", summary="", monitor=True, linear=None, data=(),
            details=None, noise=None) -> Design:
    """Supervisor, linear equivalent and the Design value."""
    plant_ = None
    if monitor and ctrl is not None and "valve_command" in ctrl.commands and not isinstance(ctrl, ConstantController):
        plant_ = _hydraulic(params)
        ctrl = add_supervisor(ctrl, plant_)
    if linear is None and isinstance(ctrl, LinearController):
        linear = as_state_space(ctrl)
    elif isinstance(linear, LinearController):
        linear = as_state_space(linear)
    info = getattr(ctrl, "info", None) or {}
    noise = dict(info.get("sensor_noise", {})) if noise is None else dict(noise)
    return Design(name=name, controller=ctrl, params=params, plant=plant, summary=summary, linear_equivalent=linear,
                  sensor_noise=noise, data=tuple(data), details=dict(details or {}))


@_rebuildable
def lqr(params: Parameters, *, limits: dict, command_limit: float = 1.0, name: str = "lqr", dt: float = 1e-3,
        monitor: bool = True, summary: str = "", data=()) -> Design:
    """Full-state discrete LQR with Bryson ``limits`` (:func:`hasctl.synthesis.bryson_lqr`)."""
    from .lq import bryson_lqr

    limits = _check_limits(limits, name)
    ctrl = bryson_lqr(_hydraulic(params), dt=dt, limits=limits, command_limit=command_limit, name=name)
    return _finish(name, ctrl, params, monitor=monitor, data=data,
                   summary=summary or "full-state discrete LQR, Bryson weights",
                   details={"limits": limits, "command_limit": command_limit})


@_rebuildable
def scheduled_lqr(params: Parameters, *, smooth: dict, rough: dict, travel_lo: float, travel_hi: float,
                  tau: float = 1.0, attack: float | None = None, name: str = "lqr-scheduled", dt: float = 1e-3, monitor: bool = True,
                  summary: str = "") -> Design:
    """Two full-state LQRs blended on the RMS suspension travel (:class:`hasctl.synthesis.scheduled.ScheduledGain`):
    ``smooth`` and ``rough`` are each ``{"limits": {...}, "command_limit": u}`` (Bryson weights); the blend goes
    from the smooth-road gain at ``travel_lo`` to the rough-road gain at ``travel_hi`` [m RMS]."""
    from .lq import bryson_lqr
    from .scheduled import ScheduledGain

    plant = _hydraulic(params)
    Ks, Kr = (bryson_lqr(plant, dt=dt, limits=_check_limits(w["limits"], name), command_limit=w["command_limit"])
              for w in (smooth, rough))
    ctrl = ScheduledGain(D_smooth=Ks.D, D_rough=Kr.D, dt=dt, measurements=Ks.measurements, m0=Ks.m0, u0=Ks.u0,
                         travel_lo=travel_lo, travel_hi=travel_hi, tau=tau, attack=attack, name=name)
    return _finish(name, ctrl, params, monitor=monitor, linear=Ks,
                   summary=summary or "two LQRs blended on the RMS suspension travel (a road-roughness schedule)",
                   details={"smooth": smooth, "rough": rough, "travel_lo": travel_lo, "travel_hi": travel_hi,
                            "tau": tau, "attack": attack})


@_rebuildable
def lqg(params: Parameters, *, limits: dict, command_limit: float = 1.0, name: str = "lqg", dt: float = 1e-3,
        sensors: dict | None = None, monitor: bool = True, summary: str = "") -> Design:
    """The LQR with a Kalman filter on the named sensors (:func:`hasctl.synthesis.kalman.lqg_controller`);
    the design's sensor noise is the sensors' actual noise."""
    from .kalman import lqg_controller

    limits = _check_limits(limits, name)
    ctrl = lqg_controller(_hydraulic(params), dt=dt, limits=limits, command_limit=command_limit, sensors=sensors,
                          name=name)
    return _finish(name, ctrl, params, monitor=monitor,
                   summary=summary or "LQR with a Kalman filter on accelerometer, travel, pressures and spool",
                   details={"limits": limits, "command_limit": command_limit,
                            "sensor_noise": dict(ctrl.info.get("sensor_noise", {}))})


@_rebuildable
def hinf_ls(params: Parameters, *, settings=None, name: str = "hinf-ls", dt: float = 1e-3, monitor: bool = True,
            summary: str = "", robustness: bool = True) -> Design:
    """Glover-McFarlane loop shaping around an inner LQR (:func:`hasctl.synthesis.hinfls.hinf_ls_controller`);
    the page shows its loop shapes and (``robustness=True``) the perturbed-car study."""
    from .hinfls import hinf_ls_controller

    ctrl = hinf_ls_controller(_hydraulic(params), dt=dt, settings=settings, name=name)
    i = ctrl.info
    data = [LoopShapes(loop=i["loop"], eps=i["eps"], gamma_min=i["gamma_min"], order=i["order"],
                       order_full=i["order_full"])]
    if robustness:
        data.append(RobustnessCheck())
    return _finish(name, ctrl, params, monitor=monitor, data=data,
                   summary=summary or "H-infinity loop shaping of the body acceleration around an inner LQR",
                   details={"eps": i["eps"], "gamma_min": i["gamma_min"], "order": i["order"],
                            "crossover_hz": i["crossover_hz"], "shaped_crossover_hz": i["shaped_crossover_hz"]})


@_rebuildable
def mpc(params: Parameters, *, limits: dict, command_limit: float = 1.0, name: str = "mpc", dt: float = 1e-3,
        ts: float = MPC_TS, horizon: int = 20, preview: float = 0.0, travel_budget: float | None = None,
        settings=None, op=None, flow_linearised: bool = False, monitor: bool = True, summary: str = "") -> Design:
    """Linear MPC with the Bryson LQ cost of ``limits`` (:class:`hasctl.synthesis.linear_mpc.LinearMPC`).

    ``preview`` [s] of road ahead: the first ``horizon * ts`` enter the constrained prediction, the rest
    the terminal cost's exact LQ preview term (0: no preview).  ``travel_budget`` [m] (None: 80 % of the
    half stroke).  ``settings`` (an ``MPCSettings``) overrides ``ts``, ``horizon``, the preview tail and
    the budget.  ``op``: where the prediction model is linearised (None: the reference equilibrium; a
    :class:`~hasctl.model.operating.QuasiLinearPoint`, e.g. from
    :func:`hasctl.studies.quasilinear.quasilinear_mpc`, averages the Jacobians over the closed loop's states).
    ``flow_linearised``: the move is a flow command, turned into the spool command through the measured
    pressures (:mod:`hasctl.synthesis.flowlin`), so the valve passes the flow the model at rest predicts (with
    no ``op``).
    """
    from .linear_mpc import LinearMPC, MPCSettings

    limits = _check_limits(limits, name)
    if not (isinstance(preview, (int, float)) and np.isfinite(preview) and preview >= 0):
        raise ValueError(f"{name}: preview {preview!r} s must be a non-negative number")
    if settings is None:
        tail = max(0.0, float(preview) - horizon * ts) if preview else 0.0
        settings = MPCSettings(ts=ts, horizon=horizon, preview_tail=tail, travel_budget=travel_budget,
                               flow_linearised=bool(flow_linearised))
    elif flow_linearised and not settings.flow_linearised:
        settings = dataclasses.replace(settings, flow_linearised=True)
    from ..model.operating import OperatingPoint, QuasiLinearPoint

    if op is not None and not isinstance(op, OperatingPoint):
        raise ValueError(f"{name}: op must be an OperatingPoint or a QuasiLinearPoint, not {type(op).__name__}")
    plant = _hydraulic(params)
    if op is not None and not (np.array_equal(op.u, plant.reference.u) and np.allclose(op.x, plant.reference.x)):
        raise ValueError(f"{name}: op must be linearised about the car's reference equilibrium (valve centred, road at "
                         f"rest): the MPC's moves, bounds and fallback are deviations from it")
    ctrl = LinearMPC(plant=plant, dt=dt, limits=limits, command_limit=command_limit, settings=settings,
                     name=name, preview=bool(preview), op=op)
    reference = lqr(params, limits=limits, command_limit=command_limit, name="LQR of the same weights", dt=dt)
    return _finish(name, ctrl, params, monitor=monitor, linear=ctrl.linear_equivalent(),
                   data=[ConstraintUse(travel_budget=ctrl.problem.travel_budget, reference=reference)],
                   summary=summary or f"linear MPC ({settings.ts * 1e3:g} ms, horizon {settings.horizon})"
                   + (f" with {preview:g} s of road preview" if preview else "")
                   + (", its model quasi-linear" if isinstance(op, QuasiLinearPoint) else "")
                   + (", its valve flow-linearised" if settings.flow_linearised else ""),
                   details={"limits": limits, "command_limit": command_limit, "ts": settings.ts,
                            "horizon": settings.horizon, "preview_s": float(preview),
                            "model": (f"quasi-linear: the Jacobians averaged over {op.samples} closed-loop samples"
                                      + (f" ({op.source})" if op.source else "")
                                      if isinstance(op, QuasiLinearPoint) else "linearised at the equilibrium"
                                      + (", the valve flow-linearised through the measured supply and port pressures"
                                         if settings.flow_linearised else ""))})


@_rebuildable
def nmpc(params: Parameters, *, limits: dict, command_limit: float = 1.0, name: str = "nmpc", dt: float = 1e-3,
         settings=None, preview: bool | float = False, travel_budget: float | None = None, schedule=None,
         supply_pressure: float | None = None,
         monitor: bool = True, summary: str = "") -> Design:
    """Nonlinear MPC on the reduced orifice model (:class:`hasctl.synthesis.nonlinear_mpc.NonlinearMPC`).

    ``preview``: ``False`` (none), ``True`` (the road over the horizon) or the seconds of road ahead: the
    first ``horizon * ts`` enter the nonlinear prediction, the rest the terminal cost's LQ preview term
    (``NMPCSettings.preview_tail``, which ``settings`` gives otherwise); ``travel_budget`` [m] as
    :func:`mpc`'s (``settings`` gives it otherwise).  ``supply_pressure`` [Pa]: where the reduced model
    freezes the supply (None: the reference equilibrium's; ``NMPCSettings.supply_pressure``).  ``schedule``: a
    :class:`~hasctl.synthesis.nonlinear_mpc.CostSchedule` (a rough-road cost blended in on the measured
    travel's RMS), or None.
    """
    from .nonlinear_mpc import NMPCSettings, NonlinearMPC

    limits = _check_limits(limits, name)
    if not isinstance(preview, bool) and not (isinstance(preview, (int, float)) and np.isfinite(preview)
                                              and preview >= 0):
        raise ValueError(f"{name}: preview {preview!r} must be True, False or a non-negative number of seconds")
    if settings is None:
        d = NMPCSettings()
        tail = 0.0 if isinstance(preview, bool) else max(0.0, float(preview) - d.horizon * d.ts)
        settings = NMPCSettings(preview_tail=tail, travel_budget=travel_budget, supply_pressure=supply_pressure)
    elif supply_pressure is not None:
        settings = dataclasses.replace(settings, supply_pressure=supply_pressure)
    ctrl = NonlinearMPC(plant=_hydraulic(params), dt=dt, limits=limits, command_limit=command_limit,
                        settings=settings, name=name, preview=bool(preview), schedule=schedule)
    s = ctrl.settings
    seen = (s.horizon * s.ts + s.preview_tail) if ctrl.preview else 0.0
    return _finish(name, ctrl, params, monitor=monitor, linear=ctrl.linear_equivalent(),
                   summary=summary or "nonlinear MPC on a reduced model keeping the orifice law, one real-time "
                                      "iteration per move" + (f", {seen:g} s of road preview" if seen else "")
                                      + (", its cost scheduled on the road's roughness" if schedule else ""),
                   details={"limits": limits, "command_limit": command_limit, "ts": s.ts, "preview_s": seen,
                            **({"schedule": dataclasses.asdict(schedule)} if schedule else {})})


@_rebuildable
def skyhook(params: Parameters, *, c_sky: float, force_gain: float, name: str = "skyhook", dt: float = 1e-3,
            monitor: bool = True, summary: str = "") -> Design:
    """Karnopp's sky damper through the valve: force loop and flow feed-forward
    (:func:`hasctl.synthesis.sky.skyhook_controller`)."""
    from .sky import skyhook_controller

    for k, v in (("c_sky", c_sky), ("force_gain", force_gain)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
            raise ValueError(f"{name}: {k} {v!r} must be a non-negative number")
    ctrl = skyhook_controller(_hydraulic(params), dt=dt, c_sky=c_sky, force_gain=force_gain, name=name)
    return _finish(name, ctrl, params, monitor=monitor,
                   summary=summary or "skyhook damping through the valve (Karnopp 1974)",
                   details={"c_sky": c_sky, "force_gain": force_gain})


@_rebuildable
def passive(params: Parameters, *, name: str = "passive", summary: str = "") -> Design:
    """The seed's spring and damper, no actuator (seed 5.2): the reference every design is compared to."""
    return Design(name=name, controller=None, params=params, plant="passive",
                  summary=summary or "the seed's spring and damper, no actuator (seed 5.2)")


@_rebuildable
def valve_closed(params: Parameters, *, name: str = "valve-closed", dt: float = 1e-3, summary: str = "") -> Design:
    """The hydraulic car with the valve held centred (a hydraulic lock), open loop."""
    ctrl = ConstantController(u0=np.zeros(1), dt=dt, commands=("valve_command",), name=name)
    # its small-signal law is u = 0: written as a zero gain on one measurement, since python-control's
    # StateSpace cannot have zero inputs and one output
    law = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1)), dt,
                     inputs=["susp_travel"], outputs=["valve_command"], name=name)
    return Design(name=name, controller=ctrl, params=params, plant="hydraulic",
                  summary=summary or "hydraulic plant with the valve held centred: a hydraulic lock, open loop",
                  linear_equivalent=law)


@_rebuildable
def ideal_lqr(params: Parameters, *, limits: dict, command_limit: float, name: str = "ideal-lqr", dt: float = 1e-3,
              summary: str = "") -> Design:
    """Full-state LQR on the seed 5.3 car with an ideal force actuator: the ideal-force LQ bound."""
    from .design import PLANTS
    from .lq import bryson_lqr

    limits = _check_limits(limits, name)
    ctrl = bryson_lqr(PLANTS["ideal-force"](params), dt=dt, limits=limits, command_limit=command_limit, name=name)
    return _finish(name, ctrl, params, plant="ideal-force", monitor=False,
                   summary=summary or "ideal-force LQ bound: full-state LQR on the seed 5.3 car",
                   details={"limits": limits, "command_limit": command_limit})
