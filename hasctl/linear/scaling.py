"""Scaled realisations for synthesis, and the transform back to physical units.

A hydraulic model in SI mixes pressures of 1e7 Pa with travels of 1e-2 m: its A matrix has entries
from 1e-13 to 1e13 and Riccati solvers lose digits on it.  Synthesis therefore works on

    x = Sx x~,   u = Su u~,   y = Sy y~        (diagonal S, physical = S * scaled)
    A~ = Sx^-1 A Sx,  B~ = Sx^-1 B Su,  C~ = Sy^-1 C Sx,  D~ = Sy^-1 D Su

and every controller is mapped back with :meth:`ScaledModel.state_feedback_to_physical` (or
:meth:`ScaledModel.controller_to_physical` for a dynamic controller), so controllers always act in
physical units.  Two choices of ``Sx``:

* ``"units"`` (default): engineering units by state name, pressures in MPa, travel in mm, forces in kN,
  flows in L/s (the scales are in :data:`UNITS`);
* ``"balance"``: the diagonal similarity of LAPACK's ``gebal`` (scipy's ``matrix_balance``) on top of
  the units, which minimises the norm of A~ by powers of two.

Examples
--------
>>> import hasctl
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
>>> sm = scale_model(plant.linearize())
>>> sm.cond_after < 1e-6 * sm.cond_before
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
import scipy.linalg

from ..model.units import SIGNALS, to_si

__all__ = ["UNITS", "ScaledModel", "scale_model", "unit_of"]

#: Scale [SI per scaled unit] and unit label, by signal name (states, inputs, outputs): the engineering
#: units of :data:`hasctl.model.units.SIGNALS`
UNITS: dict[str, tuple[float, str]] = {n: (scale, eng) for n, (_, eng, scale) in SIGNALS.items()}


def unit_of(name: str) -> tuple[float, str]:
    """Scale and unit label for a signal name (1, SI) when the name is not in :data:`UNITS`."""
    return UNITS.get(name, (1.0, "SI"))


@dataclass(frozen=True)
class ScaledModel:
    """A linear model in scaled coordinates, with the diagonal scales that map it back.

    ``sys`` is the scaled ``control.StateSpace`` (same names); ``sx``, ``su``, ``sy`` the diagonals
    (physical = s * scaled); ``cond_before`` and ``cond_after`` the 2-norm condition numbers of A.
    """

    sys: control.StateSpace
    physical: control.StateSpace
    sx: np.ndarray
    su: np.ndarray
    sy: np.ndarray
    method: str
    cond_before: float
    cond_after: float

    def state_feedback_to_physical(self, K_scaled: np.ndarray) -> np.ndarray:
        """``u~ = -K~ x~``  ->  ``u = -K x`` with ``K = Su K~ Sx^-1``."""
        K_scaled = np.atleast_2d(K_scaled)
        return (self.su[: K_scaled.shape[0], None] * K_scaled) / self.sx[None, :]

    def gain_to_physical(self, K_scaled: np.ndarray, *, states, command: str) -> np.ndarray:
        """A scaled state-feedback row on a subset of the states (``states``, e.g. a residualised design
        model's) as a physical row on every state of the model, zeros elsewhere:
        ``K[0, k] = K~[0, col] su / sx[k]``.  Every synthesis maps its scaled gains back through this.

        >>> import hasctl
        >>> sm = scale_model(hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize())
        >>> K = sm.gain_to_physical(np.array([[2.0]]), states=["p_a"], command="valve_command")
        >>> bool(K[0, list(sm.physical.state_labels).index("p_a")] == 2.0 * sm.su[0] / sm.sx[-2])
        True
        """
        names = list(self.physical.state_labels)
        su = self.su[list(self.physical.input_labels).index(command)]
        K_scaled = np.atleast_2d(K_scaled)
        K = np.zeros((1, len(names)))
        for col, st in enumerate(states):
            k = names.index(st)
            K[0, k] = K_scaled[0, col] * su / self.sx[k]
        return K

    def controller_to_physical(self, K: control.StateSpace, *, inputs: list[str], outputs: list[str]
                               ) -> control.StateSpace:
        """A controller from scaled measurements (``inputs``: output or state names) to scaled commands
        (``outputs``), rewritten to act on physical measurements and give physical commands."""
        y_scale = {**dict(zip(self.physical.state_labels, self.sx)), **dict(zip(self.physical.output_labels, self.sy))}
        u_scale = dict(zip(self.physical.input_labels, self.su))
        try:
            sy_in = np.array([y_scale[n] for n in inputs])
            su_out = np.array([u_scale[n] for n in outputs])
        except KeyError as exc:
            raise ValueError(f"controller signal {exc.args[0]!r} is not an output/input of the model") from None
        return control.ss(K.A, K.B / sy_in[None, :], su_out[:, None] * K.C,
                          su_out[:, None] * K.D / sy_in[None, :], K.dt,
                          inputs=inputs, outputs=outputs)

    def summary(self) -> dict:
        """Condition numbers and the scales, JSON-ready."""
        names = list(self.physical.state_labels)
        return {"method": self.method, "cond_A_before": self.cond_before, "cond_A_after": self.cond_after,
                "state_scales": dict(zip(names, map(float, self.sx)))}


def scale_model(G: control.StateSpace, *, method: Literal["units", "balance"] = "units") -> ScaledModel:
    """Scale a named ``control.StateSpace`` for synthesis (see the module docstring).

    ``G`` may be in any units that it carries as ``G.units`` (as :meth:`Plant.linearize` hands it out);
    ``physical`` is then the same model in SI, states included.  A model without ``units`` is taken as SI.
    """
    if method not in ("units", "balance"):
        raise ValueError(f"method: {method!r} is not one of 'units', 'balance'")
    if getattr(G, "units", None) is not None:
        G = to_si(G)
    states, inputs, outputs = list(G.state_labels), list(G.input_labels), list(G.output_labels)
    sx = np.array([unit_of(n)[0] for n in states])
    su = np.array([unit_of(n)[0] for n in inputs])
    sy = np.array([unit_of(n)[0] for n in outputs])
    if method == "balance":
        A1 = G.A * sx[None, :] / sx[:, None]
        _, (d, _) = scipy.linalg.matrix_balance(A1, permute=False, separate=True)
        sx = sx * d
    A = G.A * sx[None, :] / sx[:, None]
    B = G.B * su[None, :] / sx[:, None]
    C = G.C * sx[None, :] / sy[:, None]
    D = G.D * su[None, :] / sy[:, None]
    Gs = control.ss(A, B, C, D, G.dt, states=states, inputs=inputs, outputs=outputs, name=f"{G.name}_scaled")
    return ScaledModel(sys=Gs, physical=G, sx=sx, su=su, sy=sy, method=method,
                       cond_before=float(np.linalg.cond(G.A)), cond_after=float(np.linalg.cond(A)))
