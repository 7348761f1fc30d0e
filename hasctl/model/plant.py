"""Common machinery of the plants: CasADi Functions, reference equilibrium, outputs, power audit.

A concrete plant defines its names, scales, an initial guess for the equilibrium and ``_model``,
which returns symbolic derivatives, signals and the power terms of every source, dissipator and
store.  Everything else (``rhs``, ``output``, ``power``, ``equilibrium``, ``linearize``) is here.

Outputs are deviations from the plant's *reference* equilibrium (zero command, zero road), except
the ones listed as absolute (pressures, spool position).
"""

from __future__ import annotations

from typing import ClassVar

import casadi as ca
import control
import numpy as np

from .operating import OperatingPoint, equilibrium, linearize
from .parameters import Parameters
from .quarter_car import TyreContact
from .units import to_engineering, to_si, units_of

__all__ = ["Plant"]


class Plant:
    """Base class of the nonlinear plants (not instantiated directly)."""

    name: ClassVar[str] = "plant"
    #: what the plant has, declared (downstream asks these, not the signal names): a hydraulic supply
    #: (pump, accumulator, relief: ``p_supply``), chambers (``p_a``, ``p_b``) and a spool valve
    has_supply: ClassVar[bool] = False
    has_chambers: ClassVar[bool] = False
    has_valve: ClassVar[bool] = False
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    #: (output name, signal name, is a deviation from the reference equilibrium)
    _outputs: ClassVar[tuple[tuple[str, str, bool], ...]]

    #: the fail-safe solenoid valve: 0.0 energised (the healthy circuit), 1.0 switched (:meth:`fail_safe`)
    safe_valve: float = 0.0

    def __init__(self, params: Parameters, *, tyre_contact: TyreContact = "unilateral", fault=None,
                 healthy: "Plant | None" = None, safe_valve: bool = False) -> None:
        if not isinstance(params, Parameters):
            raise TypeError(f"params must be hasctl.Parameters, not {type(params).__name__}")
        self.params = params
        self.tyre_contact = tyre_contact
        self.fault = fault
        self.safe_valve = 1.0 if safe_valve else 0.0
        if (fault is not None or safe_valve) and healthy is None:
            raise ValueError("a faulted or fail-safe plant is built by Plant.faulted(fault) or Plant.fail_safe() "
                             "from its healthy plant")
        x, u, model = self._functions()
        xdot = model["xdot"]
        # reference equilibrium and deviation outputs (a faulted plant keeps its healthy plant's)
        ref = healthy.reference if healthy is not None else equilibrium(
            self, self._input_vector({}), self._initial_guess(self._input_vector({})), output=False)
        s_ref = (healthy._s_ref if healthy is not None else np.asarray(self.signals(ref.x, ref.u)).ravel())
        self._s_ref = s_ref
        sig = model["signals"]
        ys = []
        for out, key, deviation in self._outputs:
            ys.append(sig[key] - s_ref[self.signal_names.index(key)] if deviation else sig[key])
        y = ca.vertcat(*ys)
        self.output_names = tuple(o for o, _, _ in self._outputs)
        self.output = ca.Function("output", [x, u], [y], ["x", "u"], ["y"])
        self._jacobians = ca.Function("jacobians", [x, u],
                                      [ca.jacobian(xdot, x), ca.jacobian(xdot, u),
                                       ca.jacobian(y, x), ca.jacobian(y, u)])
        self.reference = OperatingPoint(
            x=ref.x, u=ref.u, y=np.asarray(self.output(ref.x, ref.u)).ravel(),
            state_names=self.state_names, input_names=self.input_names,
            output_names=self.output_names, residual=ref.residual, plant=self.name)

    def _functions(self):
        """Build the model's CasADi Functions (``rhs``, ``jac_x``, ``signals``, ``power``) and name its signals and
        power terms; returns the symbols ``x``, ``u`` and the model's dict."""
        x, u = ca.SX.sym("x", len(self.state_names)), ca.SX.sym("u", len(self.input_names))
        model = self._model(x, u)
        xdot = model["xdot"]
        self.rhs = ca.Function("rhs", [x, u], [xdot], ["x", "u"], ["xdot"])
        self.jac_x = ca.Function("jac_x", [x, u], [ca.jacobian(xdot, x)])
        self.signal_names = tuple(model["signals"])
        self.signals = ca.Function("signals", [x, u], [ca.vertcat(*model["signals"].values())], ["x", "u"], ["s"])
        # power audit, W and J
        self.source_names, self.dissipator_names, self.store_names = (
            tuple(model[k]) for k in ("sources", "dissipators", "stores"))
        self.power = ca.Function("power", [x, u], [ca.vertcat(*model[k].values()) for k in
                                                   ("sources", "dissipators", "stores")],
                                 ["x", "u"], ["sources", "dissipators", "stores"])
        return x, u, model

    # --- to be provided by a plant -------------------------------------------------------------------
    state_scale: tuple[float, ...]
    rate_scale: tuple[float, ...]

    def _model(self, x, u) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def _initial_guess(self, u: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # --- public API ---------------------------------------------------------------------------------
    @property
    def road_inputs(self) -> tuple[str, ...]:
        """The inputs the road drives (``road_velocity``; one per wheel on the full vehicle), after the commands."""
        return tuple(n for n in self.input_names if n.startswith("road_velocity"))

    @property
    def commands(self) -> tuple[str, ...]:
        """The inputs a controller drives (the valve commands, or the ideal force), in input order."""
        return tuple(n for n in self.input_names if not n.startswith("road_velocity"))

    @property
    def body_mass(self) -> float:
        """The mass the spring carries [kg]: the sprung mass plus the piston and rod
        (``Parameters.body_mass``), the same body on every plant."""
        return self.params.body_mass

    @property
    def static_tyre_load(self) -> float:
        """The tyre's load at the reference equilibrium [N] (what ``tyre_load_rms_rel`` is relative to)."""
        return float(self.reference.x[self.state_index("tyre_ext")]) * -self.params.tyre_stiffness

    @property
    def travel_to_stop(self) -> float:
        """Distance from the reference equilibrium to the nearer travel stop [m]."""
        p = self.params
        offset = self.reference.x[self.state_index("spring_ext")] - p.cylinder_reference_extension
        return float(0.5 * p.stroke - abs(offset))

    def faulted(self, fault) -> "Plant":
        """The same plant with a plant fault (:class:`hasctl.faults.Fault`) active, for all time; it
        keeps this plant's reference and output offsets (see :mod:`hasctl.faults`)."""
        from .faults import Fault

        if not isinstance(fault, Fault) or not fault.is_plant_fault:
            raise ValueError(f"{fault!r} is not a plant fault (pump-loss, supply-leak, valve-stuck)")
        if self.fault is not None:
            raise ValueError(f"the {self.name} plant already has the fault {self.fault}")
        if not self.has_supply:
            raise ValueError(f"the {self.name} plant has no hydraulics to fail: {fault.kind} needs the hydraulic plant")
        return type(self)(self.params, tyre_contact=self.tyre_contact, fault=fault, healthy=self,
                          safe_valve=bool(self.safe_valve))

    def fail_safe(self) -> "Plant":
        """The same plant (with its fault, if any) once the fail-safe solenoid valve has switched: the relief
        valve vented (the pump unloads) and the chamber bypass open, so the cylinder floats and the car rides
        on its spring and damper.  It keeps this plant's reference and output offsets; the supervisor of
        every shipped valve design switches to it (:mod:`hasctl.synthesis.supervisor`)."""
        if not self.has_valve:
            raise ValueError(f"the {self.name} plant has no fail-safe valve (it needs the hydraulic plant)")
        if self.safe_valve:
            return self
        return type(self)(self.params, tyre_contact=self.tyre_contact, fault=self.fault, healthy=self,
                          safe_valve=True)

    def _input_vector(self, values: dict) -> np.ndarray:
        unknown = set(values) - set(self.input_names)
        if unknown:
            raise ValueError(f"{self.name}: unknown input {sorted(unknown)[0]!r}; "
                             f"inputs are {', '.join(self.input_names)}")
        u = np.array([float(values.get(k, 0.0)) for k in self.input_names])
        if not np.all(np.isfinite(u)):
            raise ValueError(f"{self.name}: inputs must be finite, got {values}")
        return u

    def equilibrium(self, **inputs: float) -> OperatingPoint:
        """Static equilibrium under gravity with the given constant inputs (default zero).

        The road must be still (``road_velocity = 0``): a moving road has no equilibrium.
        """
        if inputs.get("road_velocity", 0.0) != 0.0:
            raise ValueError(f"{self.name}: road_velocity must be 0 at an equilibrium, "
                             f"got {inputs['road_velocity']!r}")
        u = self._input_vector(inputs)
        guess = self.reference.x if not inputs else self._initial_guess(u)
        return equilibrium(self, u, guess)

    def linearize(self, op: OperatingPoint | None = None, *, units: str = "si",
                  states: str = "engineering") -> control.StateSpace:
        """Exact linear model at ``op`` (default: the reference equilibrium), from CasADi Jacobians.

        ``units`` sets the inputs and outputs: ``"si"`` (default; m, m/s, m/s^2, Pa, N, as the contract
        names them) or ``"engineering"`` (mm, MPa, kN, L/s).  ``states`` sets the state coordinates:
        ``"engineering"`` (default) holds travels in mm, pressures in MPa and flows in L/s, which makes the
        realisation well conditioned, so python-control's ``bode_plot``, ``frequency_response``, ``lqr``,
        ``balred``, ``step_response`` and ``nyquist_response`` give the right answers on it
        (``tests/test_units.py``; for Hankel singular values use
        :func:`hasctl.linear.reduction.hankel_singular_values`, which guards ``control.hsvd``).
        ``states="si"`` gives the raw SI Jacobians, whose A matrix spans about 26 orders of magnitude on the hydraulic plant (cond(A) about 7e20): python-control's frequency
        responses are off by percents to tens of percent near the body resonance on it (how far depends on the
        machine's BLAS kernels), and ``lqr`` and ``balred`` fail.
        Use it only where the states must be the simulator's SI states.  The model carries its units as
        ``G.units`` (``{"states", "inputs", "outputs"}`` -> name -> unit); a state-feedback gain designed
        on the default model acts on states in engineering units (:func:`hasctl.model.units.to_si`
        converts the model).
        """
        if units not in ("si", "engineering"):
            raise ValueError(f"units {units!r} is not one of 'si', 'engineering'")
        if states not in ("si", "engineering"):
            raise ValueError(f"states {states!r} is not one of 'si', 'engineering'")
        if units == "engineering" and states == "si":
            raise ValueError("units='engineering' takes states='engineering'; SI states go with units='si'")
        if op is not None and not isinstance(op, OperatingPoint):
            raise ValueError(f"op must be an OperatingPoint (plant.equilibrium(...)), not {type(op).__name__}")
        G = linearize(self, self.reference if op is None else op)
        G.units_system, G.units = "si", units_of(G, system="si")
        if units == "engineering":
            return to_engineering(G)
        return to_si(G, states="engineering") if states == "engineering" else G

    def jacobians(self, x, u):
        """Exact ``(A, B, C, D)`` at ``(x, u)`` as CasADi DMs."""
        return self._jacobians(x, u)

    def state_index(self, name: str) -> int:
        """Index of a state by name."""
        return _find(self.state_names, name, "state", self.name)

    def output_index(self, name: str) -> int:
        """Index of an output by name."""
        return _find(self.output_names, name, "output", self.name)

    def input_index(self, name: str) -> int:
        """Index of an input by name."""
        return _find(self.input_names, name, "input", self.name)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(params={self.params.name!r}, states={len(self.state_names)}, "
                f"inputs={self.input_names})")


def _find(names, name, what, plant):
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"{plant}: unknown {what} {name!r}; known: {', '.join(names)}") from None
