"""The design registry: each design builds its plant and controller from parameters, by name.

The CLI, the ``designs/`` scripts, the report and the tests call :func:`build` with the same names.

Examples
--------
>>> from hasctl.parameters import thesis
>>> plant, controller = build("passive", thesis())
>>> plant.name, controller is None
('passive', True)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .controllers import ConstantController
from .parameters import Parameters
from .plant import HydraulicSuspension, PassiveSuspension

__all__ = ["Design", "register", "names", "get", "build", "DESIGNS"]


@dataclass(frozen=True)
class Design:
    """A named design: its plant kind and a factory ``controller(plant, *, dt)``."""

    name: str
    summary: str
    plant: str
    factory: Callable


DESIGNS: dict[str, Design] = {}
_PLANTS = {"hydraulic": HydraulicSuspension, "passive": PassiveSuspension}


def register(name: str, *, summary: str, plant: str = "hydraulic"):
    """Decorator registering ``factory(plant, *, dt) -> Controller | None`` under ``name``."""
    def deco(factory):
        DESIGNS[name] = Design(name=name, summary=summary, plant=plant, factory=factory)
        return factory
    return deco


def names() -> tuple[str, ...]:
    """Registered design names, in registration order."""
    return tuple(DESIGNS)


def get(name: str) -> Design:
    """The design called ``name``."""
    try:
        return DESIGNS[name]
    except KeyError:
        raise ValueError(f"unknown design {name!r}; designs: {', '.join(DESIGNS)}") from None


def build(name: str, params: Parameters, *, dt: float = 1e-3, tyre_contact: str = "unilateral"):
    """``(plant, controller)`` for the design ``name`` on ``params``."""
    design = get(name)
    plant = _PLANTS[design.plant](params, tyre_contact=tyre_contact)
    return plant, design.factory(plant, dt=dt)


@register("passive", summary="the seed's spring and damper, no actuator (seed 5.2)", plant="passive")
def _passive(plant, *, dt):
    return None


@register("valve-closed", summary="hydraulic plant with the valve held centred: a hydraulic lock, open loop")
def _valve_closed(plant, *, dt):
    return ConstantController(u0=np.zeros(1), dt=dt, commands=("valve_command",), name="valve-closed")
