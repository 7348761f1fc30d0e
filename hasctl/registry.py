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

import functools
import json
from pathlib import Path

from .controllers import ConstantController
from .parameters import Parameters
from .plant import HydraulicSuspension, IdealForceSuspension, PassiveSuspension

__all__ = ["Design", "register", "names", "get", "build", "plant", "DESIGNS"]


@dataclass(frozen=True)
class Design:
    """A named design: its plant kind and a factory ``controller(plant, *, dt)``."""

    name: str
    summary: str
    plant: str
    factory: Callable


DESIGNS: dict[str, Design] = {}
_PLANTS = {"hydraulic": HydraulicSuspension, "passive": PassiveSuspension, "ideal-force": IdealForceSuspension}
DATA = Path(__file__).with_name("data") / "designs.json"


@functools.lru_cache(maxsize=1)
def choices() -> dict:
    """The weights chosen by ``designs/lqr_pareto.py`` (``hasctl/data/designs.json``)."""
    return json.loads(DATA.read_text())


def _choice(params: Parameters, design: str) -> tuple[dict, str]:
    sets = choices()["sets"]
    name = params.name if params.name in sets else "thesis"
    return sets[name][design], name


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


def plant(name: str, params: Parameters, *, tyre_contact: str = "unilateral"):
    """The plant the design ``name`` runs on, built for ``params`` (e.g. a perturbed car for a
    controller designed on the nominal one)."""
    return _PLANTS[get(name).plant](params, tyre_contact=tyre_contact)


def build(name: str, params: Parameters, *, dt: float = 1e-3, tyre_contact: str = "unilateral"):
    """``(plant, controller)`` for the design ``name`` on ``params``."""
    design = get(name)
    plant_ = plant(name, params, tyre_contact=tyre_contact)
    ctrl = design.factory(plant_, dt=dt)
    if ctrl is not None and "valve_command" in ctrl.commands and not isinstance(ctrl, ConstantController):
        from .faults import add_supply_monitor      # every shipped valve design falls back safely (issue 9)

        ctrl = add_supply_monitor(ctrl, plant_)
    return plant_, ctrl


@register("passive", summary="the seed's spring and damper, no actuator (seed 5.2)", plant="passive")
def _passive(plant, *, dt):
    return None


@register("valve-closed", summary="hydraulic plant with the valve held centred: a hydraulic lock, open loop")
def _valve_closed(plant, *, dt):
    return ConstantController(u0=np.zeros(1), dt=dt, commands=("valve_command",), name="valve-closed")


@register("skyhook", summary="skyhook damping to the sky through the valve: force loop and flow feed-forward "
                             "(Karnopp 1974), gains from a Pareto sweep")
def _skyhook(plant, *, dt):
    from .synthesis.skyhook import skyhook

    c, used = _choice(plant.params, "skyhook")
    ctrl = skyhook(plant, dt=dt, c_sky=c["c_sky"], force_gain=c["force_gain"], name="skyhook")
    ctrl.info["weights_from"] = used
    return ctrl


def _with_lqr_weights(build, plant, dt, name, **kw):
    """A design built from the LQR's chosen weights (for the plant's parameter set)."""
    c, used = _choice(plant.params, "lqr")
    ctrl = build(plant, dt=dt, limits=c["limits"], command_limit=c["command_limit"], name=name, **kw)
    ctrl.info["weights_from"] = used
    return ctrl


@register("lqr", summary="full-state discrete LQR on the residualised hydraulic model, Bryson weights chosen "
                         "by a Pareto sweep checked on the nonlinear plant")
def _lqr(plant, *, dt):
    from .synthesis import bryson_lqr

    return _with_lqr_weights(bryson_lqr, plant, dt, "lqr")


@register("lqg", summary="the LQR with a Kalman filter on accelerometer, travel, two pressures and spool position")
def _lqg(plant, *, dt):
    from .synthesis.lqg import lqg

    return _with_lqr_weights(lqg, plant, dt, "lqg")


@register("ideal-lqr", summary="ideal-force LQ bound: full-state LQR on the seed 5.3 car with an ideal actuator",
          plant="ideal-force")
def _ideal_lqr(plant, *, dt):
    from .synthesis import bryson_lqr

    b = choices()["ideal"]["bound"]
    return bryson_lqr(plant, dt=dt, limits=b["limits"], command_limit=b["command_limit"], name="ideal-lqr")


@register("hinf-ls", summary="Glover-McFarlane H-infinity loop shaping of body acceleration and travel (w-plane, 1 kHz) "
                             "around an inner road-holding LQR; eps >= 0.25")
def _hinf_ls(plant, *, dt):
    from .synthesis.hinfls import HinfLSSettings, hinf_ls

    c = json.loads(DATA.with_name("hinf_ls.json").read_text())["choice"]["settings"]   # designs/hinf_ls.py
    ctrl = hinf_ls(plant, dt=dt, settings=HinfLSSettings(**c), name="hinf-ls")
    ctrl.info["weights_from"] = "designs/hinf_ls.py (upgraded set)"
    return ctrl


@register("nmpc", summary="nonlinear MPC (5 ms, horizon 20) on a reduced model that keeps the orifice law; the LQR's "
                          "cost and a DARE terminal cost; one real-time iteration (Gauss-Newton SQP step) per move")
def _nmpc(plant, *, dt):
    from .synthesis.nmpc import NonlinearMPC

    return _with_lqr_weights(lambda p, **kw: NonlinearMPC(plant=p, **kw), plant, dt, "nmpc")


#: the linear MPCs' move interval [s]: at 5 ms the hold let the wheel-hop band through (mpc on ISO C 0.968 x
#: passive, mpc-preview 0.705 on the 10 s road), at 2 ms 0.807 and 0.570 (README, "Measured figures")
MPC_TS = 2e-3


@register("mpc", summary="linear MPC (2 ms, horizon 20, qpOASES) with the LQR's cost, a DARE terminal cost, the "
                         "valve stroke hard and travel, tyre contact and pressures soft; no road preview")
def _mpc(plant, *, dt):
    from .synthesis.mpc import LinearMPC, MPCSettings

    return _with_lqr_weights(lambda p, **kw: LinearMPC(plant=p, settings=MPCSettings(ts=MPC_TS), **kw),
                             plant, dt, "mpc")


@register("mpc-preview", summary="the MPC with 0.5 s of road preview (a preview sensor at the vehicle's speed), moving "
                                 "every 2 ms: 20 moves (0.04 s) in the constrained prediction, 0.46 s more in the "
                                 "terminal cost (LQ preview)")
def _mpc_preview(plant, *, dt):
    from .synthesis.mpc import LinearMPC, MPCSettings

    settings = MPCSettings(ts=MPC_TS, preview_tail=0.5 - 20 * MPC_TS)
    return _with_lqr_weights(lambda p, **kw: LinearMPC(plant=p, settings=settings, **kw),
                             plant, dt, "mpc-preview", preview=True)
