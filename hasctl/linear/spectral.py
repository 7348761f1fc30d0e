"""Spectral RMS of linear models on ISO 8608 roads.

For a stable linear model (continuous, or discrete with the road velocity held over each sample as in
the simulation, ``P = A P A' + B (S / 2dt) B'``) with input ``road_velocity`` driven by white noise of
one-sided PSD S (an ISO 8608 w = 2 road, :func:`hasctl.roads.velocity_psd`), the state covariance P
solves ``A P + P A' + B (S/2) B' = 0`` and the output variances are ``diag(C P C')``, on the scaled
model so that the Lyapunov solve is well conditioned.  The ISO band's upper limit (10 cycles/m) is not
modelled: the white velocity covers all frequencies.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..model.roads import velocity_psd
from .scaling import scale_model

__all__ = ["spectral_rms", "wk_weighting", "wk_factors"]


def wk_factors() -> list[control.TransferFunction]:
    s = control.tf("s")
    w = {k: 2 * math.pi * f for k, f in {1: 0.4, 2: 100.0, 3: 12.5, 4: 12.5, 5: 2.37, 6: 3.35}.items()}
    q4, q5, q6 = 0.63, 0.91, 0.91
    return [s ** 2 / (s ** 2 + math.sqrt(2) * w[1] * s + w[1] ** 2),              # Hh, high pass
            w[2] ** 2 / (s ** 2 + math.sqrt(2) * w[2] * s + w[2] ** 2),           # Hl, low pass
            (1 + s / w[3]) / (1 + s / (q4 * w[4]) + s ** 2 / w[4] ** 2),          # Ht, transition
            (s ** 2 + s * w[5] / q5 + w[5] ** 2) / (s ** 2 + s * w[6] / q6 + w[6] ** 2)]   # Hs, step


def wk_weighting() -> control.TransferFunction:
    """ISO 2631-1 vertical weighting ``Wk = Hh Hl Ht Hs`` (REFERENCES.md) as a TransferFunction."""
    hh, hl, ht, hs = wk_factors()
    return hh * hl * ht * hs


def spectral_rms(G: control.StateSpace, *, road_class: str, speed: float, outputs=None) -> dict[str, float]:
    """RMS of each output (default all) on an ISO 8608 road at ``speed`` [m/s], SI units.

    Examples
    --------
    >>> import hasctl
    >>> G = hasctl.PassiveSuspension(hasctl.parameters.thesis()).linearize()
    >>> rms = spectral_rms(G, road_class="C", speed=60 / 3.6)
    >>> 0.5 < rms["body_acc"] < 2.0
    True
    """
    if "road_velocity" not in G.input_labels:
        raise ValueError(f"model has no road_velocity input (inputs: {list(G.input_labels)})")
    names = list(G.output_labels) if outputs is None else list(outputs)
    unknown = [n for n in names if n not in G.output_labels]
    if unknown:
        raise ValueError(f"unknown output {unknown[0]!r}; outputs are {', '.join(G.output_labels)}")
    if G.nstates:
        eig = np.linalg.eigvals(G.A)
        unstable = np.max(np.abs(eig)) >= 1.0 if G.isdtime(strict=True) else np.max(eig.real) >= 0.0
        if unstable:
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
    if G.isdtime(strict=True):
        # held white noise: each sample has variance S / (2 dt), as the simulation draws it
        P = control.dlyap(Gs.A, (S / (2.0 * G.dt)) * (b @ b.T))
    else:
        P = control.lyap(Gs.A, 0.5 * S * (b @ b.T))
    C = Gs.C[rows, :]
    var = np.einsum("ij,jk,ik->i", C, P, C)
    return {n: float(np.sqrt(max(v, 0.0)) * sm.sy[r]) for n, v, r in zip(names, var, rows)}
