"""Fault scenarios: what breaks and when (the specification the plant and the simulation need).

A :class:`Fault` happens at ``time`` and stays.  Spellings (CLI ``--fault``, :func:`parse_fault`)::

    pump-loss@T[:S]        the pump delivers (1 - S) of its flow (default S = 1: none)
    supply-leak@T[:S]      a burst line from the supply node to tank, an orifice that passes S times
                           the pump flow at the relief setting (default 2: more than the pump gives)
    valve-stuck@T          the spool stays where it is at T, whatever the command
    seal-leak@T[:S]        the piston seal leaks: S times the healthy internal leakage (default 10)
    slow-spool@T[:S]       the spool lags S times slower than healthy (default 5: a sticky or starved pilot)
    gas-loss@T[:S]         the accumulator has lost the fraction S of its gas volume (default 0.9)
    sensor-dropout@T[:NAME] the measurement NAME (default: the first the controller uses) freezes at
                           its value at T
    noisy-sensor@T[:NAME]  the measurement NAME (default p_supply if measured, else the first) gains white
                           noise of 5 % of its healthy operating value (a failing transducer)

Plant faults (all but the two sensor faults) are built into the hydraulic model (``HydraulicSuspension(params,
fault=...)``), which keeps the healthy car's reference equilibrium and output offsets, so a run
switches from the healthy to the faulted plant at ``T`` with the state carried over.

How the shipped designs detect a fault and go fail-safe: :mod:`hasctl.synthesis.supervisor`; the fault study over
designs: :mod:`hasctl.studies.faults`.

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



__all__ = ["Fault", "FAULT_KINDS", "PLANT_FAULTS", "SENSOR_FAULTS", "NOISY_SENSOR_FRACTION", "parse_fault"]

#: kind -> (default severity, what it means)
FAULT_KINDS = {
    "pump-loss": (1.0, "fraction of the pump flow lost, in (0, 1]"),
    "supply-leak": (2.0, "leak flow at the relief setting, in units of the pump flow, > 0"),
    "valve-stuck": (None, "the spool freezes at its position"),
    "seal-leak": (10.0, "internal leakage in units of the healthy leakage, > 1"),
    "slow-spool": (5.0, "spool time constant in units of the healthy one, > 1"),
    "gas-loss": (0.9, "fraction of the accumulator's gas volume lost, in (0, 1)"),
    "sensor-dropout": (None, "a measurement freezes at its value"),
    "noisy-sensor": (None, "a measurement gains white noise of 5 % of its operating value"),
}
PLANT_FAULTS = ("pump-loss", "supply-leak", "valve-stuck", "seal-leak", "slow-spool", "gas-loss")
SENSOR_FAULTS = ("sensor-dropout", "noisy-sensor")
#: the noisy sensor's standard deviation, as a fraction of the signal's healthy operating value
NOISY_SENSOR_FRACTION = 0.05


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
        if self.kind in ("seal-leak", "slow-spool") and not (math.isfinite(self.severity) and self.severity > 1):
            raise ValueError(f"{self.kind} severity {self.severity!r} must exceed 1 ({FAULT_KINDS[self.kind][1]})")
        if self.kind == "gas-loss" and not (0 < self.severity < 1):
            raise ValueError(f"gas-loss severity {self.severity!r} must be in (0, 1) (the fraction of gas lost)")
        if FAULT_KINDS[self.kind][0] is None and self.severity is not None:
            raise ValueError(f"{self.kind} takes no severity")
        if self.target is not None and self.kind not in SENSOR_FAULTS:
            raise ValueError(f"{self.kind} takes no target (only the sensor faults name a measurement)")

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
    if kind in SENSOR_FAULTS:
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
