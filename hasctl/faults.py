"""Fault scenarios: what breaks, when, and how the shipped controllers fall back to a safe valve.

A :class:`Fault` happens at ``time`` and stays.  Spellings (CLI ``--fault``, :func:`parse_fault`)::

    pump-loss@T[:S]        the pump delivers (1 - S) of its flow (default S = 1: none)
    supply-leak@T[:S]      a burst line from the supply node to tank, an orifice that passes S times
                           the pump flow at the relief setting (default 2: more than the pump gives)
    valve-stuck@T          the spool stays where it is at T, whatever the command
    sensor-dropout@T[:NAME] the measurement NAME (default: the first the controller uses) freezes at
                           its value at T

Plant faults (the first three) are built into the hydraulic model (``HydraulicSuspension(params,
fault=...)``), which keeps the healthy car's reference equilibrium and output offsets, so a run
switches from the healthy to the faulted plant at ``T`` with the state carried over.

Safe state.  In the seed's parallel configuration (chapter 3) the cylinder works beside the spring and
the damper; when it pushes with zero force the car rides on them alone.  With a closed-centre valve
at null the cylinder is locked (the ``valve-closed`` design, stiffer than the passive car).  Once the
supply has no pressure, a fully open spool joins both chambers to the (now unpressurised) supply and
to tank: the cylinder floats and the car is the passive car, plus the valve's orifice damping.
:class:`SupplyMonitor` wraps every shipped controller: it measures the supply pressure and, when it
stays below ``threshold`` of the relief setting for ``confirm`` seconds, latches and commands the spool
fully open (``safe_command``); it reports the time it tripped in ``info["tripped_at"]``.

Examples
--------
>>> f = parse_fault("pump-loss@2")
>>> (f.kind, f.time, f.severity)
('pump-loss', 2.0, 1.0)
>>> parse_fault("sensor-dropout@1.5:v_body").target
'v_body'
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .controllers import SupplyLatch

__all__ = ["Fault", "FAULT_KINDS", "PLANT_FAULTS", "parse_fault", "SupplyMonitor", "add_supply_monitor",
           "MONITOR_THRESHOLD", "MONITOR_CONFIRM", "fault_study", "STUDY_FAULTS"]

#: the faults of ``designs/fault_study.py`` and the report's fault page
STUDY_FAULTS = ("pump-loss@2", "supply-leak@2", "valve-stuck@2", "sensor-dropout@2")

#: the supply monitor trips below this fraction of the relief setting (gauge) ...
MONITOR_THRESHOLD = 0.28
#: ... held for this long [s]
MONITOR_CONFIRM = 0.02

#: kind -> (default severity, what it means)
FAULT_KINDS = {
    "pump-loss": (1.0, "fraction of the pump flow lost, in (0, 1]"),
    "supply-leak": (2.0, "leak flow at the relief setting, in units of the pump flow, > 0"),
    "valve-stuck": (None, "the spool freezes at its position"),
    "sensor-dropout": (None, "a measurement freezes at its value"),
}
PLANT_FAULTS = ("pump-loss", "supply-leak", "valve-stuck")


@dataclass(frozen=True)
class Fault:
    """A fault of ``kind`` from ``time`` [s] on; ``severity`` or ``target`` as the kind needs."""

    kind: str
    time: float
    severity: float | None = None
    target: str | None = None

    def __post_init__(self):
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"fault kind {self.kind!r} is not one of {', '.join(FAULT_KINDS)}")
        if not (isinstance(self.time, (int, float)) and math.isfinite(self.time) and self.time >= 0):
            raise ValueError(f"fault time {self.time!r} s must be a non-negative number")
        default = FAULT_KINDS[self.kind][0]
        if self.severity is None and default is not None:
            object.__setattr__(self, "severity", default)
        if self.kind == "pump-loss" and not (0 < self.severity <= 1):
            raise ValueError(f"pump-loss severity {self.severity!r} must be in (0, 1] (the fraction of flow lost)")
        if self.kind == "supply-leak" and not (math.isfinite(self.severity) and self.severity > 0):
            raise ValueError(f"supply-leak severity {self.severity!r} must be positive (leak flow / pump flow)")
        if self.kind in ("valve-stuck", "sensor-dropout") and self.severity is not None:
            raise ValueError(f"{self.kind} takes no severity")
        if self.target is not None and self.kind != "sensor-dropout":
            raise ValueError(f"{self.kind} takes no target (only sensor-dropout names a measurement)")

    @property
    def is_plant_fault(self) -> bool:
        return self.kind in PLANT_FAULTS

    def __str__(self) -> str:
        tail = f":{self.severity:g}" if self.severity is not None else (f":{self.target}" if self.target else "")
        return f"{self.kind}@{self.time:g}{tail}"


def parse_fault(spec: str) -> Fault:
    """``KIND@T[:ARG]`` -> :class:`Fault` (see the module docstring); ValueError naming what is wrong."""
    if not isinstance(spec, str) or "@" not in spec:
        raise ValueError(f"fault {spec!r}: expected KIND@T[:ARG], e.g. pump-loss@2; kinds: {', '.join(FAULT_KINDS)}")
    kind, _, rest = spec.partition("@")
    kind = kind.strip()
    if kind not in FAULT_KINDS:
        raise ValueError(f"fault {spec!r}: kind {kind!r} is not one of {', '.join(FAULT_KINDS)}")
    t_txt, _, arg = rest.partition(":")
    try:
        t = float(t_txt)
    except ValueError:
        raise ValueError(f"fault {spec!r}: time {t_txt!r} is not a number of seconds") from None
    if kind == "sensor-dropout":
        return Fault(kind, t, target=arg or None)
    if arg:
        if FAULT_KINDS[kind][0] is None:
            raise ValueError(f"fault {spec!r}: {kind} takes no argument")
        try:
            s = float(arg)
        except ValueError:
            raise ValueError(f"fault {spec!r}: severity {arg!r} is not a number ({FAULT_KINDS[kind][1]})") from None
        return Fault(kind, t, severity=s)
    return Fault(kind, t)


@dataclass
class SupplyMonitor:
    """Wraps a controller: on lost supply pressure it latches the valve's safe state (see the module).

    It measures everything the wrapped controller does plus ``p_supply``; while healthy it returns
    the wrapped controller's command unchanged.  ``threshold`` is a fraction of the relief setting
    (gauge pressure), ``confirm`` the time the pressure must stay below it [s].
    """

    inner: object
    relief_pressure: float
    return_pressure: float
    threshold: float = MONITOR_THRESHOLD
    confirm: float = MONITOR_CONFIRM
    safe_command: float = 0.0

    def __post_init__(self):
        if not 0 < self.threshold < 1:
            raise ValueError(f"SupplyMonitor.threshold {self.threshold!r} must be in (0, 1)")
        if not (math.isfinite(self.confirm) and self.confirm >= 0):
            raise ValueError(f"SupplyMonitor.confirm {self.confirm!r} s must be non-negative")
        inner_meas = tuple(self.inner.measurements)
        self._extra = "p_supply" not in inner_meas
        self.measurements = inner_meas + (("p_supply",) if self._extra else ())
        self._ip = self.measurements.index("p_supply")
        self.commands = tuple(self.inner.commands)
        self.dt = self.inner.dt
        self.name = self.inner.name
        if not hasattr(self.inner, "info"):
            self.inner.info = {}
        self.inner.info.update(supply_monitor={"threshold": self.threshold, "confirm_s": self.confirm,
                                               "safe_command": self.safe_command})
        self.u0 = getattr(self.inner, "u0", np.zeros(len(self.commands)))
        self._latch = SupplyLatch(self.return_pressure + self.threshold * self.relief_pressure,
                                  max(1, int(round(self.confirm / self.dt))))
        self.reset()

    @property
    def info(self) -> dict:
        """The wrapped controller's ``info`` (it keeps counting its solves and fallbacks), plus the
        monitor's settings and ``tripped_at``."""
        return self.inner.info

    def __getattr__(self, key):
        # everything else (settings, linear_equivalent, ...) is the wrapped controller's
        if key == "inner":
            raise AttributeError(key)
        return getattr(self.inner, key)

    def set_road(self, road) -> None:
        self.inner.set_road(road)

    def reset(self) -> None:
        self.inner.reset()
        self._latch.reset()
        self.info["tripped_at"] = None

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        m = np.asarray(m, float)
        tripped = self._latch.update(t, m[self._ip])
        self.info["tripped_at"] = self._latch.tripped_at
        inner_m = m[:-1] if self._extra else m
        u = np.asarray(self.inner.step(t, inner_m), float)   # keeps the inner state consistent
        return np.full_like(u, self.safe_command) if tripped else u


def add_supply_monitor(controller, plant, *, threshold: float = MONITOR_THRESHOLD, confirm: float = MONITOR_CONFIRM,
                       safe_command: float = 0.0):
    """``controller`` with the supply monitor (module docstring); a LinearController stays one (the
    fused engine runs it), any other controller is wrapped in :class:`SupplyMonitor`.

    Examples
    --------
    >>> import hasctl
    >>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
    >>> K = add_supply_monitor(hasctl.synthesis.bryson_lqr(plant, dt=1e-3, limits={"body_acc": 1.0}), plant)
    >>> K.measurements[K.monitor[0]], K.monitor[2]          # watches the supply, 20 samples to confirm
    ('p_supply', 20)
    """
    from .controllers import LinearController

    p = plant.params
    if "valve_command" not in tuple(controller.commands):
        raise ValueError(f"controller {controller.name!r} does not command the valve: nothing to monitor")
    if not isinstance(controller, LinearController):
        return SupplyMonitor(controller, relief_pressure=p.relief_cracking_pressure,
                             return_pressure=p.return_pressure, threshold=threshold, confirm=confirm,
                             safe_command=safe_command)
    if not 0 < threshold < 1:
        raise ValueError(f"threshold {threshold!r} must be in (0, 1) (a fraction of the relief setting)")
    meas = tuple(controller.measurements)
    B, D, m0 = controller.B, controller.D, controller.m0
    if "p_supply" not in meas:
        meas = meas + ("p_supply",)
        B = np.hstack([B, np.zeros((B.shape[0], 1))])
        D = np.hstack([D, np.zeros((D.shape[0], 1))])
        m0 = np.r_[m0, plant.reference.output("p_supply")]
    samples = max(1, int(round(confirm / controller.dt)))
    mon = (meas.index("p_supply"), p.return_pressure + threshold * p.relief_cracking_pressure, samples,
           float(safe_command))
    info = dict(controller.info)
    info["supply_monitor"] = {"threshold": threshold, "confirm_s": confirm, "safe_command": safe_command}
    return LinearController(A=controller.A, B=B, C=controller.C, D=D, dt=controller.dt, measurements=meas,
                            commands=controller.commands, m0=m0, u0=controller.u0, name=controller.name,
                            lower=controller.lower, upper=controller.upper, E=controller.E, info=info,
                            monitor=mon)


def fault_study(params, designs, *, faults=STUDY_FAULTS, duration: float = 8.0, seed: int = 3, tail: float = 3.0):
    """Each design on ISO 8608 class C at 60 km/h, healthy and with each fault.

    Returns ``{"rows": [...], "runs": {(design, fault or "healthy"): SimulationResult}, "passive": result}``;
    a row has the monitor's trip time, the whole-run body acceleration and travel against the healthy
    run (the degradation), and over the last ``tail`` seconds the same against the passive car on the
    same road (near 1 once a supply fault has floated the cylinder).
    """
    from . import registry
    from .closedloop import simulate
    from .roads import iso8608

    road = iso8608("C", speed=60 / 3.6, duration=duration, seed=seed)
    last = road.t >= duration - tail
    pas_plant, _ = registry.build("passive", params)
    pas = simulate(pas_plant, None, road, name="passive")
    rms = lambda x: float(np.sqrt(np.mean(x ** 2)))     # noqa: E731
    rows, runs = [], {}
    for d in designs:
        plant, ctrl = registry.build(d, params)
        noise = (getattr(ctrl, "info", None) or {}).get("sensor_noise")
        healthy = simulate(plant, ctrl, road, noise=noise, name=d)
        runs[(d, "healthy")] = healthy
        for f in faults:
            r = simulate(plant, ctrl, road, fault=f, noise=noise, name=d)
            runs[(d, f)] = r
            rows.append({
                "design": d, "fault": r.info["fault"], "tripped_at": r.info.get("supply_monitor_tripped_at"),
                "acc_vs_healthy": r.metrics["body_acc_rms"] / healthy.metrics["body_acc_rms"],
                "travel_vs_healthy": r.metrics["susp_travel_rms"] / healthy.metrics["susp_travel_rms"],
                "acc_vs_passive_tail": rms(r.output("body_acc")[last]) / rms(pas.output("body_acc")[last]),
                "travel_vs_passive_tail": rms(r.output("susp_travel")[last]) / rms(pas.output("susp_travel")[last]),
                "warnings": list(r.warnings[1:])})
    return {"rows": rows, "runs": runs, "passive": pas, "road": road, "tail": tail}
