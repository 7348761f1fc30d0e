"""Units of the plants' signals, and linear models in engineering units.

Every state, input and output has an SI unit and an engineering unit (mm, MPa, kN, L/s) with the scale
between them (:data:`SIGNALS`).  A hydraulic model in SI mixes pressures of 1e7 Pa with travels of
1e-2 m: its A matrix spans 26 orders of magnitude (cond(A) about 7e20), and python-control's own tools
lose their digits on it (frequency responses through SLICOT's TB05AD, which is called without
balancing, are off by percents to tens of percent near the body resonance, depending on the machine's BLAS kernels;
``lqr`` and ``balred`` fail).  The same
model with its *states* in engineering units is well conditioned (cond(A) about 3e6) and those tools give
the right answers on it (``tests/test_units.py`` compares each with an independent computation); the
units of the inputs and outputs do not matter to them.

``Plant.linearize(op)`` therefore hands out SI inputs and outputs (the units the contract names) with the
states in engineering units; ``linearize(op, units="engineering")`` everything in engineering units;
``linearize(op, states="si")`` the raw SI Jacobians.  :func:`to_engineering` (also called
:func:`from_si`) and :func:`to_si` convert between them.  Each model carries its units as ``sys.units``
(``{"states": {...}, "inputs": {...}, "outputs": {...}}``); an indexed or combined model loses that
attribute (python-control copies no metadata): the conversions then take it as SI throughout, and the
units a name has in either system follow from the signal names: :func:`units_of`.

Examples
--------
>>> import hasctl
>>> G = hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize(states="si")
>>> Ge = to_engineering(G)
>>> Ge.units["outputs"]["susp_travel"], Ge.units["states"]["p_a"]
('mm', 'MPa')
>>> bool(abs(to_si(Ge).A - G.A).max() <= 1e-9 * abs(G.A).max())
True
"""

from __future__ import annotations

import control
import numpy as np

__all__ = ["SIGNALS", "si_unit", "engineering_unit", "scale_of", "units_of", "to_engineering", "from_si", "to_si",
           "UNITS", "si_factor"]

#: signal name -> (SI unit, engineering unit, SI value of one engineering unit)
SIGNALS: dict[str, tuple[str, str, float]] = {
    "spring_ext": ("m", "mm", 1e-3), "tyre_ext": ("m", "mm", 1e-3), "susp_travel": ("m", "mm", 1e-3),
    "v_body": ("m/s", "m/s", 1.0), "v_wheel": ("m/s", "m/s", 1.0), "susp_vel": ("m/s", "m/s", 1.0),
    "body_vel": ("m/s", "m/s", 1.0), "road_velocity": ("m/s", "m/s", 1.0),
    "spool": ("-", "-", 1.0), "spool_pos": ("-", "-", 1.0), "valve_command": ("-", "-", 1.0),
    "p_supply": ("Pa", "MPa", 1e6), "p_port_a": ("Pa", "MPa", 1e6), "p_port_b": ("Pa", "MPa", 1e6),
    "p_a": ("Pa", "MPa", 1e6), "p_b": ("Pa", "MPa", 1e6),
    "q_line_a": ("m^3/s", "L/s", 1e-3), "q_line_b": ("m^3/s", "L/s", 1e-3),
    "pump_speed": ("rad/s", "rad/s", 1.0),
    "body_acc": ("m/s^2", "m/s^2", 1.0), "tyre_force_dyn": ("N", "kN", 1e3), "actuator_force": ("N", "kN", 1e3),
}


#: SI unit -> the units a recorded signal of that kind may be written in, with the SI value of one of each
UNITS: dict[str, dict[str, float]] = {
    "Pa": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "bar": 1e5, "psi": 6894.757293168},
    "m": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6},
    "m/s": {"m/s": 1.0, "mm/s": 1e-3},
    "m/s^2": {"m/s^2": 1.0, "mm/s^2": 1e-3, "g": 9.80665},
    "N": {"N": 1.0, "kN": 1e3},
    "-": {"-": 1.0, "1": 1.0, "%": 1e-2},
    "s": {"s": 1.0, "ms": 1e-3},
    "rad/s": {"rad/s": 1.0, "rpm": 2.0 * np.pi / 60.0},
    "m^3/s": {"m^3/s": 1.0, "L/s": 1e-3, "L/min": 1e-3 / 60.0},
}


def si_factor(name: str, unit: str) -> float:
    """The SI value of one ``unit`` of the signal ``name`` (a recorded column ``name [unit]``).

    Examples
    --------
    >>> si_factor("p_a", "bar"), si_factor("susp_travel", "mm")
    (100000.0, 0.001)
    >>> try:
    ...     si_factor("p_a", "mm")
    ... except ValueError as e:
    ...     print(e)
    unit 'mm' of p_a is not a unit of Pa: allowed Pa, kPa, MPa, bar, psi
    """
    si = "s" if name == "time" else si_unit(name)
    allowed = UNITS.get(si, {si: 1.0})
    if unit not in allowed:
        raise ValueError(f"unit {unit!r} of {name} is not a unit of {si}: allowed {', '.join(allowed)}")
    return allowed[unit]


def _lookup(name: str) -> tuple[str, str, float]:
    return SIGNALS.get(name, ("SI", "SI", 1.0))


def si_unit(name: str) -> str:
    """The SI unit of a signal ("SI" for a name the table does not know)."""
    return _lookup(name)[0]


def engineering_unit(name: str) -> str:
    """The engineering unit of a signal (mm, MPa, kN, L/s, or its SI unit)."""
    return _lookup(name)[1]


def scale_of(name: str) -> float:
    """SI value of one engineering unit of the signal (1e-3 for mm, 1e6 for MPa, ...)."""
    return _lookup(name)[2]


def units_of(sys: control.StateSpace, *, system: str = "si") -> dict[str, dict[str, str]]:
    """``{"states", "inputs", "outputs"}`` -> name -> unit, in ``system`` ("si" or "engineering")."""
    if system not in ("si", "engineering"):
        raise ValueError(f"units system {system!r} is not one of 'si', 'engineering'")
    unit = si_unit if system == "si" else engineering_unit
    return {"states": {n: unit(n) for n in sys.state_labels}, "inputs": {n: unit(n) for n in sys.input_labels},
            "outputs": {n: unit(n) for n in sys.output_labels}}


def _rescale(sys: control.StateSpace, sx, su, sy, name: str) -> control.StateSpace:
    """``x_new = x / sx`` etc.: ``A' = Sx^-1 A Sx``, ``B' = Sx^-1 B Su``, ``C' = Sy^-1 C Sx``, ``D' = Sy^-1 D Su``."""
    A = sys.A * sx[None, :] / sx[:, None]
    B = sys.B * su[None, :] / sx[:, None]
    C = sys.C * sx[None, :] / sy[:, None]
    D = sys.D * su[None, :] / sy[:, None]
    return control.ss(A, B, C, D, sys.dt, states=list(sys.state_labels), inputs=list(sys.input_labels),
                      outputs=list(sys.output_labels), name=name)


def _current(sys, kind: str, names) -> np.ndarray:
    """SI value of one current unit of each signal, read from ``sys.units`` (SI when it has none)."""
    units = getattr(sys, "units", None) or {}
    now = units.get(kind, {})
    return np.array([scale_of(n) if now.get(n, si_unit(n)) == engineering_unit(n) else 1.0 for n in names])


def _convert(sys: control.StateSpace, *, states: str, ports: str, name: str) -> control.StateSpace:
    """``sys`` with its states in ``states`` units and inputs/outputs in ``ports`` units."""
    def target(names, system):
        return np.array([scale_of(n) if system == "engineering" else 1.0 for n in names])
    xs, us, ys = sys.state_labels, sys.input_labels, sys.output_labels
    # new = old * (SI per old unit) / (SI per new unit)
    sx = target(xs, states) / _current(sys, "states", xs)
    su = target(us, ports) / _current(sys, "inputs", us)
    sy = target(ys, ports) / _current(sys, "outputs", ys)
    out = _rescale(sys, sx, su, sy, name=name)
    st, pt = units_of(sys, system=states), units_of(sys, system=ports)
    out.units_system = ports
    out.units = {"states": st["states"], "inputs": pt["inputs"], "outputs": pt["outputs"]}
    return out


def to_engineering(sys: control.StateSpace) -> control.StateSpace:
    """The model with states, inputs and outputs in engineering units (same names; ``units`` set).

    The current units are read from ``sys.units`` (set by :meth:`Plant.linearize` and by these
    conversions); a model without that attribute (an indexed or combined one) is taken as SI throughout.
    """
    if getattr(sys, "units_system", "si") == "engineering":
        raise ValueError(f"model {sys.name!r} is already in engineering units")
    return _convert(sys, states="engineering", ports="engineering", name=f"{sys.name.removesuffix('_si')}_eng")


def to_si(sys: control.StateSpace, *, states: str = "si") -> control.StateSpace:
    """The model with inputs and outputs in SI; states in SI (default) or ``states="engineering"``.

    ``states="engineering"`` gives the realisation :meth:`Plant.linearize` hands out by default (SI at
    the ports, well-conditioned states); ``states="si"`` the raw SI Jacobians.  The model must carry its
    units (``sys.units``, set by :meth:`Plant.linearize` and :func:`to_engineering`).
    """
    if states not in ("si", "engineering"):
        raise ValueError(f"states {states!r} is not one of 'si', 'engineering'")
    if getattr(sys, "units", None) is None:
        raise ValueError(f"model {sys.name!r} carries no units (made by to_engineering or Plant.linearize)")
    return _convert(sys, states=states, ports="si", name=sys.name.removesuffix("_eng"))


#: :func:`to_engineering` under the name that says where it starts from
from_si = to_engineering
