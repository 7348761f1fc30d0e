"""Families of operating points and linear models over parameter and input ranges.

A control engineer checks a design over the loads and settings it will meet: :func:`linear_family`
returns the equilibrium and the exact linear model for every combination of the given ranges (sprung
mass, relief pressure, any other :class:`~hasctl.Parameters` field, and held spool commands).

Examples
--------
>>> from hasctl.parameters import thesis
>>> fam = linear_family(thesis(), sprung_mass=[203.0, 290.0, 377.0], valve_command=[0.0, 0.02])
>>> len(fam), all(m.op.residual < 1e-10 for m in fam)
(6, True)
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import Sequence

import control

from ..model.operating import OperatingPoint
from ..model.parameters import Parameters
from ..model import HydraulicSuspension, IdealForceSuspension, PassiveSuspension

__all__ = ["FamilyMember", "linear_family", "PLANTS"]

PLANTS = {"hydraulic": HydraulicSuspension, "passive": PassiveSuspension, "ideal-force": IdealForceSuspension}


@dataclass(frozen=True)
class FamilyMember:
    """One member: the parameter ``changes`` and ``inputs`` that define it, its plant, ``op`` and ``model``."""

    label: str
    changes: dict
    inputs: dict
    plant: object
    op: OperatingPoint
    model: control.StateSpace


def linear_family(params: Parameters, *, plant: str = "hydraulic", valve_command: Sequence[float] = (0.0,),
                  **ranges: Sequence[float]) -> list[FamilyMember]:
    """Equilibria and linear models over the Cartesian product of the given ranges.

    ``ranges`` are :class:`~hasctl.Parameters` field names with lists of values (e.g.
    ``sprung_mass=[203, 290, 377]``, ``relief_cracking_pressure=[8e6, 10.3e6]``); ``valve_command``
    lists held spool commands (hydraulic plant only).
    """
    if plant not in PLANTS:
        raise ValueError(f"plant: {plant!r} is not one of {', '.join(PLANTS)}")
    fields = {f.name for f in dataclasses.fields(Parameters) if f.type in ("float", float)}
    for name in ranges:
        if name not in fields:
            raise ValueError(f"unknown parameter {name!r} in the family ranges (numeric fields of hasctl.Parameters)")
    cls = PLANTS[plant]
    if plant != "hydraulic" and tuple(valve_command) != (0.0,):
        raise ValueError(f"valve_command ranges need the hydraulic plant, not {plant!r}")
    names = list(ranges)
    members = []
    for values in itertools.product(*(list(ranges[n]) for n in names)):
        changes = dict(zip(names, map(float, values)))
        pl = cls(dataclasses.replace(params, **changes))
        for cmd in valve_command:
            inputs = {"valve_command": float(cmd)} if plant == "hydraulic" else {}
            op = pl.equilibrium(**inputs)
            label = ", ".join([f"{k}={v:g}" for k, v in {**changes, **inputs}.items()]) or "nominal"
            members.append(FamilyMember(label=label, changes=changes, inputs=inputs, plant=pl, op=op,
                                        model=pl.linearize(op, states="si")))
    return members
