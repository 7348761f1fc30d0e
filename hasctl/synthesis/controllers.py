"""Controllers for the sampled-data loop, and the one protocol everything in the loop follows.

Everything that runs in the loop (controllers, estimators, the plant stepper) has ``reset()`` and
``step(...)``.  A controller declares the plant signals it ``measurements`` (plant output or state
names) and the plant inputs it ``commands``; ``step(t, m)`` takes the measured vector (after noise
and delay) and returns the commands, held over the next interval ``dt``.

:class:`LinearController` is a discrete LTI controller acting on deviations from an operating point;
the simulation engine can fuse it with the plant into one compiled CasADi loop.  Other controllers
(MPC, nonlinear logic) run in the Python loop through the same protocol.

Examples
--------
>>> import numpy as np
>>> K = LinearController.static_gain(-np.array([[2.0, 0.5]]), dt=1e-3, measurements=("a", "b"),
...                                   commands=("valve_command",), m0=np.zeros(2), u0=np.zeros(1))
>>> K.reset()
>>> K.step(0.0, np.array([0.1, 0.2])).tolist()     # u = D m = -(2 * 0.1 + 0.5 * 0.2)
[-0.30000000000000004]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .supervisor import Supervisor, record_trip

__all__ = ["Controller", "LinearController", "ConstantController"]


@runtime_checkable
class Controller(Protocol):
    """What the simulation needs of a controller."""

    name: str
    dt: float
    measurements: tuple[str, ...]
    commands: tuple[str, ...]

    def reset(self) -> None:
        """Return to the initial (operating-point) state."""

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        """Commands for the interval starting at ``t`` from the measurements ``m``."""


@dataclass
class LinearController:
    """``u = clip(u0 + C xi + D (m - m0), lower, upper)``, ``xi+ = A xi + B (m - m0) + E (u - u0)``.

    ``A (nk, nk)``, ``B (nk, nm)``, ``C (nu, nk)``, ``D (nu, nm)``, ``E (nk, nu)`` (default zero);
    ``m0`` the measurements and ``u0`` the commands at the operating point.  ``E`` feeds the command
    actually applied (after clipping) back into the controller state: an observer-based controller
    puts its model's input matrix there, so its estimate stays right while the valve saturates.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    measurements: tuple[str, ...]
    commands: tuple[str, ...]
    m0: np.ndarray
    u0: np.ndarray
    name: str = "linear"
    lower: float = -1.0
    upper: float = 1.0
    E: np.ndarray | None = None
    info: dict = field(default_factory=dict, repr=False, compare=False)
    #: the supervisor (:mod:`hasctl.synthesis.supervisor`; :func:`~hasctl.synthesis.failsafe.add_supervisor`):
    #: fault detection that latches the safe command and releases the fail-safe valve
    supervision: object | None = None
    _xi: np.ndarray = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.A, self.B, self.C, self.D = (np.atleast_2d(np.asarray(M, float)) for M in (self.A, self.B, self.C, self.D))
        nk, nm, nu = self.A.shape[0] if self.A.size else 0, len(self.measurements), len(self.commands)
        if self.A.size == 0:
            self.A, self.B, self.C = np.zeros((0, 0)), np.zeros((0, nm)), np.zeros((nu, 0))
        self.E = np.zeros((nk, nu)) if self.E is None else np.atleast_2d(np.asarray(self.E, float)).reshape(nk, nu)
        shapes = {"A": (nk, nk), "B": (nk, nm), "C": (nu, nk), "D": (nu, nm), "E": (nk, nu)}
        for key, shape in shapes.items():
            if getattr(self, key).shape != shape:
                raise ValueError(f"LinearController.{key}: shape {getattr(self, key).shape}, expected {shape}")
        self.m0 = np.asarray(self.m0, float).reshape(nm)
        self.u0 = np.asarray(self.u0, float).reshape(nu)
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise ValueError(f"LinearController.dt: {self.dt!r} s must be positive")
        for key in "ABCDE":
            if not np.all(np.isfinite(getattr(self, key))):
                raise ValueError(f"LinearController.{key} has non-finite entries")
        self.reset()

    @classmethod
    def static_gain(cls, D, **kw) -> "LinearController":
        """A static output (or state) feedback ``u = u0 + D (m - m0)``."""
        D = np.atleast_2d(np.asarray(D, float))
        return cls(A=np.zeros((0, 0)), B=np.zeros((0, D.shape[1])), C=np.zeros((D.shape[0], 0)), D=D, **kw)

    @property
    def nstates(self) -> int:
        return self.A.shape[0]

    def as_state_space(self):
        """The small-signal law as a discrete ``control.StateSpace`` from ``m - m0`` to ``u - u0``, named by
        the measurements and commands, with the applied-command feedback ``E`` folded in (no clipping,
        no monitor): ``control.feedback``, ``interconnect`` and the margin functions apply to it."""
        import control

        return control.ss(self.A + self.E @ self.C, self.B + self.E @ self.D, self.C, self.D, self.dt,
                          inputs=list(self.measurements), outputs=list(self.commands),
                          states=[f"xi{i}" for i in range(self.nstates)], name=self.name)

    def reset(self) -> None:
        self._xi = np.zeros(self.nstates)
        self._failed = False
        self._u_last = float(self.u0[0]) if len(self.u0) else 0.0
        for key in ("trip_cause", "trip_signal"):
            self.info.pop(key, None)
        if self.supervision is not None:
            if getattr(self, "_sup", None) is None or self._sup.s is not self.supervision:
                self._sup = Supervisor(self.supervision)
            self._sup.reset(self._u_last)
            self.info["tripped_at"] = None

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        m = np.asarray(m, float)
        if self.supervision is not None:
            if self._sup.update(t, m, self._u_last):
                if self.info.get("tripped_at") is None:
                    record_trip(self.info, self._sup)
                u = np.full(len(self.commands), self.safe_command)
                self._u_last = float(u[0]) if len(u) else 0.0
                return u
        elif self._failed or not np.isfinite(m).all():
            # without a supervisor a NaN or infinite measurement still latches the operating-point command,
            # the state kept as it was (never NaN); the C export does the same
            if not self._failed:
                self._failed = True
                self.info["tripped_at"] = float(t)
                self.info["trip_cause"] = "non-finite measurement"
            return np.full(len(self.commands), self.safe_command)
        dm = m - self.m0
        u = np.clip(self.u0 + self.C @ self._xi + self.D @ dm, self.lower, self.upper)
        self._xi = self.A @ self._xi + self.B @ dm + self.E @ (u - self.u0)
        self._u_last = float(u[0]) if len(u) else 0.0
        return u

    @property
    def safe_command(self) -> float:
        """The command of the safe state (the supervisor's, else the operating point's)."""
        if self.supervision is not None:
            return float(self.supervision.safe_command)
        return float(np.ravel(self.u0)[0]) if len(np.ravel(self.u0)) else 0.0


@dataclass
class ConstantController:
    """Holds the commands at ``u0`` (e.g. the valve centred: the ``valve-closed`` design)."""

    u0: np.ndarray
    dt: float
    commands: tuple[str, ...]
    name: str = "constant"
    measurements: tuple[str, ...] = ()

    def reset(self) -> None:
        pass

    def step(self, t: float, m: np.ndarray) -> np.ndarray:
        return np.asarray(self.u0, float).copy()

    def as_linear(self) -> LinearController:
        """The same controller as a (trivial) :class:`LinearController`, for the fused loop."""
        nu = len(self.commands)
        return LinearController(A=np.zeros((0, 0)), B=np.zeros((0, 0)), C=np.zeros((nu, 0)),
                                D=np.zeros((nu, 0)), dt=self.dt, measurements=(), commands=self.commands,
                                m0=np.zeros(0), u0=self.u0, name=self.name, lower=-np.inf, upper=np.inf)
