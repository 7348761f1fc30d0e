"""Operating points: static equilibria (CasADi Newton) and exact linearisation.

An :class:`OperatingPoint` is a state and input at which ``rhs(x, u) = 0``.  :func:`equilibrium`
solves for it with CasADi's Newton rootfinder in scaled coordinates (each state divided by the
plant's ``state_scale``), and reports the residual as the Newton step it would still take,
``max |J^-1 f| / scale``: the state error the residual implies, in units of each state's scale.
:func:`linearize` returns a ``control.StateSpace`` from exact CasADi Jacobians.

A :class:`QuasiLinearPoint` is the same equilibrium with the Jacobians *averaged* over states and inputs
the plant actually visits (:func:`quasilinear_point`, from closed-loop runs).  For Gaussian states centred
on the point that average is the equivalent gain of statistical linearisation (Booton 1954; Roberts &
Spanos, *Random Vibration and Statistical Linearization*, 1990); the visited states are neither, so here it
is a sample average of the Jacobians, not a least-squares fit of the dynamics.  It matters on
the hydraulic plant: at the centred valve the orifices' flow does not depend on the pressures
(``dQ/dp = Cd w |x| / (2 sqrt(2 rho dp))`` vanishes with the opening ``x``), so the equilibrium's exact
linearisation has no valve damping at all, while on a rough road the valve is open most of the time.
:func:`linearize` uses the averaged Jacobians of such a point.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import casadi as ca
import control
import numpy as np


__all__ = ["OperatingPoint", "QuasiLinearPoint", "EquilibriumError", "equilibrium", "linearize", "quasilinear_point"]


class EquilibriumError(RuntimeError):
    """The Newton solve for a static equilibrium did not converge."""


@dataclass(frozen=True)
class OperatingPoint:
    """A static equilibrium: state ``x``, input ``u`` and output ``y`` (numpy arrays).

    ``residual`` is the implied state error ``max |J^-1 f(x, u)| / state_scale`` (round-off is
    ~1e-12 or below).  The names say what each entry is.
    """

    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    residual: float = 0.0
    plant: str = ""
    info: dict = field(default_factory=dict, compare=False)

    def state(self, name: str) -> float:
        """One state by name."""
        return float(self.x[_index(self.state_names, name, "state")])

    def output(self, name: str) -> float:
        """One output by name."""
        return float(self.y[_index(self.output_names, name, "output")])

    def as_dict(self) -> dict:
        """Plain JSON-ready form."""
        return {"plant": self.plant, "residual": self.residual,
                "x": dict(zip(self.state_names, map(float, self.x))),
                "u": dict(zip(self.input_names, map(float, self.u))),
                "y": dict(zip(self.output_names, map(float, self.y)))}


@dataclass(frozen=True)
class QuasiLinearPoint(OperatingPoint):
    """An equilibrium whose linear model is the Jacobians averaged over visited states (module docstring).

    ``x``, ``u``, ``y`` are the equilibrium's (the linear model's origin); ``jacobians`` the averaged
    ``(A, B, C, D)`` in SI (the raw Jacobians' coordinates); ``samples`` how many (state, input) pairs were
    averaged; ``source`` says where they came from.
    """

    jacobians: tuple = field(default=(), compare=False)
    samples: int = 0
    source: str = ""

    @classmethod
    def about(cls, origin: OperatingPoint, jacobians, *, samples: int, source: str = "") -> "QuasiLinearPoint":
        """The point about the equilibrium ``origin`` with the averaged ``jacobians`` ``(A, B, C, D)`` (SI)."""
        return cls(x=origin.x, u=origin.u, y=origin.y, state_names=origin.state_names,
                   input_names=origin.input_names, output_names=origin.output_names, residual=origin.residual,
                   plant=origin.plant, jacobians=tuple(np.asarray(M, float) for M in jacobians), samples=samples,
                   source=source)

    def as_dict(self) -> dict:
        """The equilibrium's plain form with the samples averaged and their source (the model itself is
        what :func:`linearize` makes of the point)."""
        return {**super().as_dict(), "quasilinear": True, "samples": self.samples, "source": self.source}


def quasilinear_point(plant, x, u, *, origin: OperatingPoint | None = None, every: int = 1,
                      source: str = "") -> QuasiLinearPoint:
    """The :class:`QuasiLinearPoint` of ``plant`` over the visited states ``x`` (K, n) and inputs ``u`` (K, m),
    SI, every ``every``-th row: the mean of the exact Jacobians there, about ``origin`` (default the plant's
    reference equilibrium).

    Examples
    --------
    >>> import numpy as np, hasctl
    >>> plant = hasctl.HydraulicSuspension(hasctl.parameters.upgraded())
    >>> ref = plant.reference
    >>> q = quasilinear_point(plant, np.tile(ref.x, (3, 1)), np.tile(ref.u, (3, 1)))
    >>> bool(np.allclose(q.jacobians[0], np.asarray(plant.jacobians(ref.x, ref.u)[0])))  # at rest: the exact model
    True
    """
    origin = plant.reference if origin is None else origin
    x, u = np.atleast_2d(np.asarray(x, float)), np.atleast_2d(np.asarray(u, float))
    n, m = len(plant.state_names), len(plant.input_names)
    if x.shape[1:] != (n,) or u.shape != (x.shape[0], m):
        raise ValueError(f"quasilinear_point: x must be (K, {n}) and u (K, {m}), not {x.shape} and {u.shape}")
    if not (isinstance(every, numbers.Integral) and every >= 1):
        raise ValueError(f"quasilinear_point: every {every!r} must be a positive integer")
    every = int(every)
    x, u = x[::every], u[::every]
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        raise ValueError("quasilinear_point: the visited states and inputs must be finite")
    K = len(x)
    # one mapped call for all samples: each Jacobian comes back as K blocks side by side
    blocks = plant.jacobians(x.T, u.T)
    mats = [np.asarray(M).reshape(M.size1(), K, M.size2() // K).mean(axis=1) for M in blocks]
    return QuasiLinearPoint.about(origin, mats, samples=K, source=source)


def _index(names, name, what):
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"unknown {what} {name!r}; known: {', '.join(names)}") from None


def equilibrium(plant, u: np.ndarray, x_guess: np.ndarray, *, output: bool = True,
                tol: float = 1e-12, max_iter: int = 200) -> OperatingPoint:
    """Solve ``plant.rhs(x, u) = 0`` for ``x`` near ``x_guess`` (CasADi Newton, scaled).

    Raises :class:`EquilibriumError` when Newton does not converge to ``tol`` in scaled units.
    """
    n = len(plant.state_names)
    scale = np.asarray(plant.state_scale, float)
    rate = np.asarray(plant.rate_scale, float)
    z = ca.SX.sym("z", n)
    # a plant whose states hold a coordinate the inputs alone set (the full vehicle's road warp) gives its own
    # residual, with that coordinate's constraint in place of the redundant row
    custom = getattr(plant, "equilibrium_residual", None)
    g = custom(ca.diag(scale) @ z, ca.DM(u)) if custom is not None else plant.rhs(ca.diag(scale) @ z, ca.DM(u)) / ca.DM(rate)
    G = ca.Function("g", [z], [g])
    solver = ca.rootfinder("equilibrium", "newton", G,
                           {"abstol": tol * 1e-3, "abstolStep": tol, "max_iter": max_iter,
                            "error_on_fail": False, "show_eval_warnings": False})
    z0 = np.asarray(x_guess, float) / scale
    zs = np.asarray(solver(z0)).ravel()
    x = zs * scale
    if custom is not None:
        f = np.asarray(custom(x, u)).ravel()
        J = np.asarray(plant.equilibrium_jacobian(x, u))
    else:
        f = np.asarray(plant.rhs(x, u)).ravel()
        J = np.asarray(plant.jac_x(x, u))
    try:
        step = np.linalg.solve(J, f) / scale
    except np.linalg.LinAlgError:  # singular: the equilibrium is not isolated
        raise EquilibriumError(f"{plant.name}: Jacobian is singular at the equilibrium") from None
    residual = float(np.max(np.abs(step)))
    if not (np.all(np.isfinite(x)) and residual <= 1e-8):      # a NaN residual is no equilibrium
        raise EquilibriumError(f"{plant.name}: Newton did not converge (implied state error "
                               f"{residual:.3g} of the state scales, u = {list(np.round(u, 6))})")
    volumes = getattr(plant, "volumes", None)
    if volumes is not None and "spring_ext" in plant.state_names and min(float(v) for v in volumes(x[plant.state_names.index("spring_ext")])) <= 0:
        raise EquilibriumError(f"{plant.name}: the only equilibrium found has the piston through its end stop "
                               f"(a chamber volume <= 0): the load is beyond what the cylinder can carry")
    y = np.asarray(plant.output(x, u)).ravel() if output else np.zeros(0)
    return OperatingPoint(x=x, u=np.asarray(u, float), y=y, state_names=plant.state_names,
                          input_names=plant.input_names, output_names=plant.output_names if output else (),
                          residual=residual, plant=plant.name)


def linearize(plant, op: OperatingPoint) -> control.StateSpace:
    """Exact linear model ``(A, B, C, D)`` of ``plant`` at ``op`` as a named ``control.StateSpace``.

    States, inputs and outputs are deviations from ``op`` and carry the plant's names.  At a
    :class:`QuasiLinearPoint` the model is its averaged Jacobians.
    """
    mats = op.jacobians if isinstance(op, QuasiLinearPoint) else plant.jacobians(op.x, op.u)
    A, B, C, D = (np.asarray(M) for M in mats)
    return control.ss(A, B, C, D, states=list(plant.state_names), inputs=list(plant.input_names),
                      outputs=list(plant.output_names), name=plant.name)
