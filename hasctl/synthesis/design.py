"""A design as a value: the controller, the car it was designed for, and what the report should show.

Every synthesis function (:mod:`hasctl.synthesis.designs`) returns a :class:`Design`; the catalogue
(:mod:`hasctl.registry`) is a set of named factories over them; :meth:`Design.custom` wraps any object
with the :class:`~hasctl.synthesis.controllers.Controller` protocol.  Downstream (evaluation, report,
sweeps, export) reads a design's fields, never its name.

A design's *linear equivalent* is its small-signal law as a discrete ``control.StateSpace`` from the
measured signals (deviations from the operating point, SI) to the commands: for a
:class:`~hasctl.synthesis.controllers.LinearController` the controller itself (the command fed back
through ``E`` folded in), for an MPC its unconstrained law at its own sample time.  Closed around the
plant's linear model by :func:`hasctl.synthesis.closed_loop`, it gives the report's Bode plots.

Typed design data (:class:`ParetoSweep`, :class:`LoopShapes`, :class:`ConstraintUse`,
:class:`RobustnessCheck`) tell the report which extra figures a design has.

Examples
--------
>>> import numpy as np, hasctl
>>> from hasctl.synthesis.controllers import ConstantController
>>> d = Design.custom("centred", ConstantController(u0=np.zeros(1), dt=1e-3, commands=("valve_command",)),
...                   params=hasctl.parameters.thesis())
>>> d.name, d.plant, d.linear_equivalent is None, d.is_lti
('centred', 'hydraulic', True, False)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import control
import numpy as np

from ..model import FullVehicle, HydraulicSuspension, IdealForceSuspension, PassiveSuspension, PassiveVehicle
from ..model.parameters import Parameters, VehicleParameters
from .controllers import ConstantController, LinearController

__all__ = ["Design", "DesignData", "ParetoSweep", "LoopShapes", "ConstraintUse", "RobustnessCheck", "PLANTS", "VEHICLE_PLANTS",
           "as_state_space", "check_controller", "picklable"]

#: plant kinds a design runs on
PLANTS = {"hydraulic": HydraulicSuspension, "passive": PassiveSuspension, "ideal-force": IdealForceSuspension,
          "full-vehicle": FullVehicle, "passive-vehicle": PassiveVehicle}
#: the plant kinds of the full vehicle (their params are VehicleParameters) and each one's passive reference
VEHICLE_PLANTS = ("full-vehicle", "passive-vehicle")


class DesignData:
    """Base of the typed data a design carries for its report page."""


@dataclass(frozen=True)
class ParetoSweep(DesignData):
    """The weight selection of a design: every candidate's linear ratios to passive and the choice."""

    points: tuple
    chosen: Mapping
    title: str = ""


@dataclass(frozen=True)
class LoopShapes(DesignData):
    """A loop-shaping design's loops (plant, shaped plant, achieved loop) and robustness margin."""

    loop: Mapping
    eps: float
    gamma_min: float
    order: int
    order_full: int


@dataclass(frozen=True)
class ConstraintUse(DesignData):
    """A constrained design: the report runs it and ``reference`` (an unconstrained design) on
    ``scenario`` and plots travel against ``travel_budget`` [m]."""

    travel_budget: float
    reference: "Design"
    scenario: str = "bump15-30"


@dataclass(frozen=True)
class RobustnessCheck(DesignData):
    """The report runs the design's controller on the perturbed cars of
    :data:`hasctl.studies.robustness.ROBUSTNESS_CASES`."""

    scenario: str = "iso-c-60"


def check_controller(controller, what: str) -> None:
    """A one-line ValueError unless ``controller`` has the Controller protocol (or is None)."""
    if controller is None:
        return
    missing = [a for a in ("name", "dt", "measurements", "commands", "reset", "step") if not hasattr(controller, a)]
    if missing:
        raise ValueError(f"{what}: {type(controller).__name__} lacks {', '.join(missing)} of the Controller "
                         f"protocol (name, dt, measurements, commands, reset(), step(t, m))")
    if not (isinstance(controller.dt, (int, float)) and math.isfinite(controller.dt) and controller.dt > 0):
        raise ValueError(f"{what}: controller dt {controller.dt!r} must be a positive number of seconds")


def as_state_space(ctrl: LinearController) -> control.StateSpace:
    """:meth:`LinearController.as_state_space` (the small-signal law as a discrete StateSpace)."""
    return ctrl.as_state_space()


@dataclass(frozen=True, eq=False)
class Design:
    """A controller, the parameters it was designed for and everything downstream needs to know of it.

    Parameters
    ----------
    name : str
        Label in results and reports (any string; nothing downstream compares it).
    controller : Controller or None
        Built for ``params`` on the ``plant`` kind; None for a plant without commands (passive).
    params : Parameters or VehicleParameters
        The car the design was made for (sweeps and robustness run the same controller on others); the full
        vehicle's plants take VehicleParameters.
    plant : {"hydraulic", "passive", "ideal-force", "full-vehicle", "passive-vehicle"}
    summary : str
    linear_equivalent : control.StateSpace or None
        The small-signal law (module docstring); None when the design has none (nonlinear logic).
    sensor_noise : mapping
        Standard deviation per measured signal (SI) that simulations of this design add.
    data : tuple of DesignData
        What the report shows beyond the standard page.
    details : mapping
        Free-form design information for humans (weights, orders, margins); shown on the page.
    """

    name: str
    controller: Any
    params: Parameters
    plant: str = "hydraulic"
    summary: str = ""
    linear_equivalent: control.StateSpace | None = None
    sensor_noise: Mapping[str, float] = field(default_factory=dict)
    data: tuple = ()
    details: Mapping[str, Any] = field(default_factory=dict)
    #: how to rebuild the design in another process (a catalogue name or a script's function):
    #: ``(callable, args)``; None pickles the controller itself
    rebuild: tuple | None = field(default=None, repr=False)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"design name {self.name!r} must be a non-empty string")
        if self.plant not in PLANTS:
            raise ValueError(f"design {self.name!r}: plant {self.plant!r} is not one of {', '.join(PLANTS)}")
        kind = VehicleParameters if self.plant in VEHICLE_PLANTS else Parameters
        if not isinstance(self.params, kind):
            raise ValueError(f"design {self.name!r}: params must be hasctl.parameters.{kind.__name__} for the "
                             f"{self.plant} plant, not {type(self.params).__name__}")
        check_controller(self.controller, f"design {self.name!r}")
        if self.linear_equivalent is not None and not isinstance(self.linear_equivalent, control.StateSpace):
            raise ValueError(f"design {self.name!r}: linear_equivalent must be a control.StateSpace or None")
        for k, v in dict(self.sensor_noise).items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"design {self.name!r}: sensor noise for {k!r} must be a non-negative number, got {v!r}")
        object.__setattr__(self, "sensor_noise", dict(self.sensor_noise))
        object.__setattr__(self, "data", tuple(self.data))
        for d in self.data:
            if not isinstance(d, DesignData):
                raise ValueError(f"design {self.name!r}: data items must be DesignData, not {type(d).__name__}")

    @classmethod
    def custom(cls, name: str, controller, *, params: Parameters, plant: str = "hydraulic",
               linear_equivalent: control.StateSpace | None = None, summary: str = "",
               sensor_noise: Mapping[str, float] | None = None, monitor: bool = False) -> "Design":
        """Wrap any object with the Controller protocol (``name``, ``dt``, ``measurements``, ``commands``,
        ``reset()``, ``step(t, m)``) as a design on ``params``.  A LinearController gets its linear
        equivalent automatically; ``monitor=True`` adds the supervisor the catalogue's valve designs
        carry (fault detection and the fail-safe valve: :func:`hasctl.synthesis.failsafe.add_supervisor`)."""
        if controller is None and plant in ("hydraulic", "full-vehicle"):
            raise ValueError(f"design {name!r}: the hydraulic plant needs a controller (e.g. ConstantController)")
        check_controller(controller, f"design {name!r}")
        if linear_equivalent is None and isinstance(controller, LinearController):
            linear_equivalent = as_state_space(controller)
        if monitor:
            from .failsafe import add_supervisor

            if plant != "hydraulic":
                raise ValueError(f"design {name!r}: the supervisor needs the hydraulic plant, not {plant!r}")
            controller = add_supervisor(controller, PLANTS[plant](params))
        return cls(name=name, controller=controller, params=params, plant=plant, summary=summary,
                   linear_equivalent=linear_equivalent, sensor_noise=dict(sensor_noise or {}))

    # --- what downstream asks ---------------------------------------------------------------------
    def build_plant(self, params: Parameters | None = None, *, tyre_contact: str = "unilateral"):
        """The plant this design runs on, for ``params`` (default its own; a perturbed car for sweeps)."""
        return PLANTS[self.plant](self.params if params is None else params, tyre_contact=tyre_contact)

    @property
    def vehicle(self) -> bool:
        """True for a design on the full vehicle (its params are VehicleParameters, its roads VehicleRoads)."""
        return self.plant in VEHICLE_PLANTS

    @property
    def is_lti(self) -> bool:
        """True when the controller is a discrete LTI law (exports to plain C, runs in the fused loop)."""
        return isinstance(self.controller, LinearController)

    @property
    def commands_valve(self) -> bool:
        """True when the design moves the valve (so supply faults and the monitor concern it)."""
        c = self.controller
        return c is not None and "valve_command" in tuple(c.commands) and not isinstance(c, ConstantController)

    def find(self, kind: type) -> DesignData | None:
        """The first design data item of ``kind``, or None."""
        return next((d for d in self.data if isinstance(d, kind)), None)

    def with_(self, **changes) -> "Design":
        """A copy with fields replaced (``dataclasses.replace``); a renamed copy forgets how to rebuild."""
        if "name" in changes and changes["name"] != self.name:
            changes.setdefault("rebuild", None)
        return dataclasses.replace(self, **changes)

    def __reduce__(self):
        if self.rebuild is not None:
            fn, args = self.rebuild
            return (fn, tuple(args))
        items = [(f.name, getattr(self, f.name)) for f in dataclasses.fields(self)]
        items = [(k, _StateSpaceData.of(v) if k == "linear_equivalent" and v is not None else v) for k, v in items]
        return (_restore, (tuple(items),))

    def __repr__(self) -> str:
        kind = type(self.controller).__name__ if self.controller is not None else "none"
        return f"Design({self.name!r}, {kind} on {self.plant}, params={self.params.name!r})"


@dataclass(frozen=True)
class _StateSpaceData:
    """A StateSpace as plain arrays and labels (python-control's StateSpace does not pickle)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: Any
    inputs: tuple
    outputs: tuple
    states: tuple
    name: str

    @classmethod
    def of(cls, sys: control.StateSpace) -> "_StateSpaceData":
        return cls(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D), sys.dt,
                   tuple(sys.input_labels), tuple(sys.output_labels), tuple(sys.state_labels), sys.name)

    def system(self) -> control.StateSpace:
        return control.ss(self.A, self.B, self.C, self.D, self.dt, inputs=list(self.inputs),
                          outputs=list(self.outputs), states=list(self.states), name=self.name)


def _restore(items) -> Design:
    d = dict(items)
    if isinstance(d.get("linear_equivalent"), _StateSpaceData):
        d["linear_equivalent"] = d["linear_equivalent"].system()
    return Design(**d)


def picklable(designs) -> tuple[bool, str]:
    """``(True, "")`` when every design pickles (so it can go to worker processes), else ``(False, why)``:
    a controller class defined in an interactive session or inside a function does not."""
    import pickle

    for d in designs:
        try:
            pickle.dumps(d)
        except Exception as exc:       # pickle raises several kinds
            return False, f"design {d.name!r} does not pickle ({type(exc).__name__}: {str(exc)[:80]})"
    return True, ""
