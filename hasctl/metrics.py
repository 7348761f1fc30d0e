"""Performance metrics.  Spectral (linear) RMS on ISO 8608 roads by a Lyapunov equation.

For a stable linear model with input ``road_velocity`` driven by white noise of one-sided PSD S
(an ISO 8608 w = 2 road, :func:`hasctl.roads.velocity_psd`), the state covariance P solves
``A P + P A' + B (S/2) B' = 0`` and the output variances are ``diag(C P C')``.  It is a fast design
evaluation (microseconds per design); the model is scaled first so that the Lyapunov solve is well
conditioned.  The ISO band's upper limit (10 cycles/m) is not modelled: the white velocity covers
all frequencies.

Examples
--------
>>> import hasctl
>>> G = hasctl.PassiveSuspension(hasctl.parameters.thesis()).linearize()
>>> rms = spectral_rms(G, road_class="C", speed=60 / 3.6)
>>> 0.5 < rms["body_acc"] < 2.0
True
"""

from __future__ import annotations

import control
import numpy as np

from .roads import velocity_psd
from .scaling import scale_model

__all__ = ["spectral_rms"]


def spectral_rms(G: control.StateSpace, *, road_class: str, speed: float, outputs=None) -> dict[str, float]:
    """RMS of each output (default all) on an ISO 8608 road at ``speed`` [m/s], SI units."""
    if "road_velocity" not in G.input_labels:
        raise ValueError(f"model has no road_velocity input (inputs: {list(G.input_labels)})")
    names = list(G.output_labels) if outputs is None else list(outputs)
    unknown = [n for n in names if n not in G.output_labels]
    if unknown:
        raise ValueError(f"unknown output {unknown[0]!r}; outputs are {', '.join(G.output_labels)}")
    if G.nstates and np.max(np.linalg.eigvals(G.A).real) >= 0:
        raise ValueError("spectral_rms needs a stable model")
    sm = scale_model(G)
    Gs = sm.sys
    j = list(Gs.input_labels).index("road_velocity")
    rows = [list(Gs.output_labels).index(n) for n in names]
    D = Gs.D[rows, j]
    if np.any(D != 0):
        bad = names[int(np.flatnonzero(D)[0])]
        raise ValueError(f"output {bad!r} has direct feedthrough from the road velocity: infinite RMS")
    S = velocity_psd(road_class, speed=speed) / sm.su[j] ** 2
    b = Gs.B[:, [j]]
    P = control.lyap(Gs.A, 0.5 * S * (b @ b.T))
    C = Gs.C[rows, :]
    var = np.einsum("ij,jk,ik->i", C, P, C)
    return {n: float(np.sqrt(max(v, 0.0)) * sm.sy[r]) for n, v, r in zip(names, var, rows)}
