"""Units of the plants' signals, and linear models in engineering units.

Every state, input and output has an SI unit and an engineering unit (mm, MPa, kN, L/s) with the scale
between them (:data:`SIGNALS`).  A hydraulic model in SI mixes pressures of 1e7 Pa with travels of
1e-2 m: its A matrix spans 26 orders of magnitude (cond(A) about 7e20), and python-control's own tools
lose their digits on it (frequency responses through SLICOT's TB05AD, which is called without
balancing, are tens of percent off near the body resonance; ``lqr`` and ``balred`` fail).  The same
model in engineering units is well conditioned and those tools give the right answers on it
(``tests/test_units.py`` compares each with an independent computation).

:func:`to_engineering` (also called :func:`from_si`) and :func:`to_si` convert a named ``control.StateSpace`` between the two;
``Plant.linearize(op, units="engineering")`` hands out the engineering form directly.  The converted
model carries its units as ``sys.units`` (``{"states": {...}, "inputs": {...}, "outputs": {...}}``); an
indexed or combined model loses that attribute (python-control copies no metadata), but the units
follow from the signal names: :func:`units_of`.

Examples
--------
>>> import hasctl
>>> G = hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize()
>>> Ge = to_engineering(G)
>>> Ge.units["outputs"]["susp_travel"], Ge.units["states"]["p_a"]
('mm', 'MPa')
>>> bool(abs(to_si(Ge).A - G.A).max() <= 1e-9 * abs(G.A).max())
True
"""

from __future__ import annotations

import control
import numpy as np

__all__ = ["SIGNALS", "si_unit", "engineering_unit", "scale_of", "units_of", "to_engineering", "from_si", "to_si"]

#: signal name -> (SI unit, engineering unit, SI value of one engineering unit)
SIGNALS: dict[str, tuple[str, str, float]] = {
    "spring_ext": ("m", "mm", 1e-3), "tyre_ext": ("m", "mm", 1e-3), "susp_travel": ("m", "mm", 1e-3),
    "v_body": ("m/s", "m/s", 1.0), "v_wheel": ("m/s", "m/s", 1.0), "susp_vel": ("m/s", "m/s", 1.0),
    "body_vel": ("m/s", "m/s", 1.0), "road_velocity": ("m/s", "m/s", 1.0),
    "spool": ("-", "-", 1.0), "spool_pos": ("-", "-", 1.0), "valve_command": ("-", "-", 1.0),
    "p_supply": ("Pa", "MPa", 1e6), "p_port_a": ("Pa", "MPa", 1e6), "p_port_b": ("Pa", "MPa", 1e6),
    "p_a": ("Pa", "MPa", 1e6), "p_b": ("Pa", "MPa", 1e6),
    "q_line_a": ("m^3/s", "L/s", 1e-3), "q_line_b": ("m^3/s", "L/s", 1e-3),
    "body_acc": ("m/s^2", "m/s^2", 1.0), "tyre_force_dyn": ("N", "kN", 1e3), "actuator_force": ("N", "kN", 1e3),
}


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


def _scales(sys):
    return (np.array([scale_of(n) for n in sys.state_labels]), np.array([scale_of(n) for n in sys.input_labels]),
            np.array([scale_of(n) for n in sys.output_labels]))


def to_engineering(sys: control.StateSpace) -> control.StateSpace:
    """An SI model in engineering units (same names; ``units`` attribute set)."""
    if getattr(sys, "units_system", "si") != "si":
        raise ValueError(f"model {sys.name!r} is already in {sys.units_system} units")
    out = _rescale(sys, *_scales(sys), name=f"{sys.name}_eng")
    out.units_system, out.units = "engineering", units_of(sys, system="engineering")
    return out


def to_si(sys: control.StateSpace) -> control.StateSpace:
    """A model in engineering units back in SI (same names; ``units`` attribute set)."""
    if getattr(sys, "units_system", None) != "engineering":
        raise ValueError(f"model {sys.name!r} is not marked as being in engineering units "
                         f"(made by to_engineering or linearize(units='engineering'))")
    sx, su, sy = _scales(sys)
    out = _rescale(sys, 1.0 / sx, 1.0 / su, 1.0 / sy, name=sys.name.removesuffix("_eng"))
    out.units_system, out.units = "si", units_of(sys, system="si")
    return out


#: :func:`to_engineering` under the name that says where it starts from
from_si = to_engineering
