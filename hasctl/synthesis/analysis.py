"""Linear analysis of a design: the plant discretised at the control rate, closed with a controller.

:func:`discretize` gives the exact zero-order-hold model ``x+ = Phi x + Gamma u`` of the plant at an
operating point (computed on the scaled realisation, returned in SI with the plant's names).
:func:`closed_loop` closes any :class:`~hasctl.synthesis.controllers.LinearController` around it, ignoring the
command's clipping, and returns the discrete closed loop from ``road_velocity`` to the plant's outputs
and the commands.  With :func:`hasctl.metrics.spectral_rms` it evaluates a design on an ISO 8608 road in
milliseconds, which is what the Pareto sweeps use; every design is then run on the nonlinear plant.

Examples
--------
>>> import hasctl
>>> from hasctl.synthesis import bryson_lqr
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
>>> K = bryson_lqr(plant, dt=1e-3, limits={"body_acc": 1.0, "susp_travel": 0.04, "tyre_force_dyn": 1000.0})
>>> CL = closed_loop(plant, K)
>>> bool(max(abs(CL.poles())) < 1.0), CL.input_labels
(True, ['road_velocity'])
"""

from __future__ import annotations

import control
import numpy as np

from .controllers import LinearController
from ..model.operating import OperatingPoint
from ..model.plant import Plant
from ..linear.scaling import scale_model

__all__ = ["discretize", "closed_loop", "measurement_matrix"]


def discretize(plant: Plant, *, dt: float, op: OperatingPoint | None = None) -> control.StateSpace:
    """Exact ZOH discretisation of the plant's linear model at ``op`` (default reference), SI units."""
    G = plant.linearize(op)
    sm = scale_model(G)
    Gd = control.c2d(sm.sys, dt, "zoh")
    sx, su, sy = sm.sx, sm.su, sm.sy
    return control.ss(Gd.A * sx[:, None] / sx[None, :], Gd.B * sx[:, None] / su[None, :],
                      Gd.C * sy[:, None] / sx[None, :], Gd.D * sy[:, None] / su[None, :], dt,
                      states=list(G.state_labels), inputs=list(G.input_labels), outputs=list(G.output_labels),
                      name=f"{plant.name}_d")


def measurement_matrix(plant: Plant, names, G: control.StateSpace) -> tuple[np.ndarray, np.ndarray]:
    """``(Cm, Dm)`` with ``m = Cm x + Dm u`` for measured plant outputs or states ``names``."""
    rows_c, rows_d = [], []
    for n in names:
        if n in plant.output_names:
            i = plant.output_names.index(n)
            rows_c.append(G.C[i])
            rows_d.append(G.D[i])
        elif n in plant.state_names:
            e = np.zeros(G.nstates)
            e[plant.state_names.index(n)] = 1.0
            rows_c.append(e)
            rows_d.append(np.zeros(G.ninputs))
        else:
            raise ValueError(f"{n!r} is neither an output nor a state of the {plant.name} plant")
    n_x, n_u = G.nstates, G.ninputs
    return (np.array(rows_c).reshape(len(rows_c), n_x), np.array(rows_d).reshape(len(rows_d), n_u))


def closed_loop(plant: Plant, controller: LinearController | None, *, op: OperatingPoint | None = None,
                dt: float | None = None) -> control.StateSpace:
    """Discrete closed loop ``road_velocity -> (plant outputs, commands)`` of a linear design.

    ``controller`` is a LinearController, or a discrete ``control.StateSpace`` from measured signals
    (its input labels) to commands (its output labels), e.g. a design's ``linear_equivalent``.
    """
    if isinstance(controller, control.StateSpace):
        controller = _StateSpaceLaw(controller)
    dt = controller.dt if controller is not None else dt
    if dt is None:
        raise ValueError("give dt when there is no controller")
    Gd = discretize(plant, dt=dt, op=op)
    j_road = plant.input_index("road_velocity")
    cmd_idx = [plant.input_index(c) for c in (controller.commands if controller is not None else ())]
    Phi, Gr = Gd.A, Gd.B[:, [j_road]]
    Gu = Gd.B[:, cmd_idx]
    C, Dr = Gd.C, Gd.D[:, [j_road]]
    Du = Gd.D[:, cmd_idx]
    if controller is None or not len(cmd_idx):
        return control.ss(Phi, Gr, C, Dr, dt, states=list(Gd.state_labels), inputs=["road_velocity"],
                          outputs=list(Gd.output_labels))
    Cm, Dm = measurement_matrix(plant, controller.measurements, Gd)
    if np.any(Dm[:, cmd_idx] != 0):
        raise ValueError("a measured signal depends directly on the command: not supported")
    Ak, Bk, Ck, Dk, Ek = controller.A, controller.B, controller.C, controller.D, controller.E
    nk = Ak.shape[0]
    Dmr = Dm[:, [j_road]]
    # u = Ck xi + Dk (Cm x + Dmr v)
    Ux, Uk, Uv = Dk @ Cm, Ck, Dk @ Dmr
    A = np.block([[Phi + Gu @ Ux, Gu @ Uk], [(Bk + Ek @ Dk) @ Cm, Ak + Ek @ Ck]])
    B = np.vstack([Gr + Gu @ Uv, (Bk + Ek @ Dk) @ Dmr])
    Cy = np.hstack([C + Du @ Ux, Du @ Uk])
    extra = [i for i, c in enumerate(controller.commands) if c not in Gd.output_labels]   # ideal force: is an output
    Cu = np.hstack([Ux, Uk])[extra]
    return control.ss(A, B, np.vstack([Cy, Cu]), np.vstack([Dr + Du @ Uv, Uv[extra]]), dt,
                      states=list(Gd.state_labels) + [f"xi{i}" for i in range(nk)], inputs=["road_velocity"],
                      outputs=list(Gd.output_labels) + [controller.commands[i] for i in extra],
                      name=f"{controller.name}_cl")


class _StateSpaceLaw:
    """A discrete StateSpace seen as a LinearController's matrices (no applied-command feedback)."""

    def __init__(self, sys: control.StateSpace):
        if not sys.isdtime(strict=True):
            raise ValueError("closed_loop needs a discrete controller (dt > 0); discretise it first")
        self.A, self.B, self.C, self.D = (np.asarray(M, float) for M in (sys.A, sys.B, sys.C, sys.D))
        self.E = np.zeros((self.A.shape[0], self.C.shape[0]))
        self.dt = float(sys.dt)
        self.measurements, self.commands = tuple(sys.input_labels), tuple(sys.output_labels)
        self.name = sys.name
