"""Model reduction for synthesis: balanced truncation or residualisation (python-control ``balred``).

Reduction works on the scaled model (:func:`hasctl.linear.scaling.scale_model`), where the Hankel singular
values mean something; it returns the reduced model in the same scaled coordinates, its Hankel
singular values and the a-priori error bound ``2 * sum(discarded HSV)`` on ``||G - Gr||_inf`` (valid
for both truncation and singular-perturbation residualisation, ``method="matchdc"``, which keeps the
DC gain).  Synthesis may use the reduced model; every controller is then checked on the full model.

Examples
--------
>>> import hasctl
>>> from hasctl.linear.scaling import scale_model
>>> G = scale_model(hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize()).sys
>>> red = reduce_model(G, order=8)
>>> red.sys.nstates, red.bound >= red.error
(8, True)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import control
import numpy as np

__all__ = ["ReducedModel", "reduce_model", "hinf_error", "residualize", "hankel_singular_values",
           "FAST_HYDRAULIC_STATES"]

#: the supply node and the lines: 0.6-1.9 kHz, above the 500 Hz Nyquist frequency of a 1 kHz loop
FAST_HYDRAULIC_STATES = ("p_supply", "p_port_a", "p_port_b", "q_line_a", "q_line_b")


@dataclass(frozen=True)
class ReducedModel:
    """Reduced model ``sys``, Hankel singular values ``hsv`` of the full model, the a-priori
    ``bound`` and the achieved ``error`` = ``||G - Gr||_inf`` (frequency sweep)."""

    sys: control.StateSpace
    full: control.StateSpace
    hsv: np.ndarray
    bound: float
    error: float
    method: str


def hinf_error(G: control.StateSpace, Gr: control.StateSpace, *, omega=None) -> float:
    """``max_w sigma_max(G(jw) - Gr(jw))`` on a dense log grid (default 1e-3 ... 1e6 rad/s)."""
    omega = np.logspace(-3, 6, 3000) if omega is None else np.asarray(omega)
    Hg = G(1j * omega)
    Hr = Gr(1j * omega)
    H = np.atleast_3d(Hg - Hr)
    return float(max(np.linalg.svd(H[:, :, k], compute_uv=False)[0] for k in range(H.shape[2])))


def hankel_singular_values(G: control.StateSpace) -> np.ndarray:
    """Hankel singular values of a stable ``G``, largest first, from python-control's gramians.

    ``control.hsvd`` (python-control 0.10) takes the square root of the eigenvalues of ``Wo Wc`` as they
    come: a round-off negative (about -1e-15 on the hydraulic model) becomes NaN, with a RuntimeWarning,
    and ``np.sort`` puts the NaN first, so every value after it is shifted by one place.  Here the
    eigenvalues' real parts are clipped at zero before the square root (they are real and non-negative
    in exact arithmetic).  ``tests/test_linear.py`` pins the upstream behaviour.
    """
    Wc, Wo = control.gram(G, "c"), control.gram(G, "o")
    w = np.linalg.eigvals(Wo @ Wc).real
    return np.sort(np.sqrt(np.clip(w, 0.0, None)))[::-1]


def reduce_model(G: control.StateSpace, *, order: int,
                 method: Literal["truncate", "matchdc"] = "truncate") -> ReducedModel:
    """Balanced truncation (``"truncate"``) or residualisation (``"matchdc"``) to ``order`` states.

    ``G`` must be stable (the plants are, at their equilibria); use the scaled model.
    """
    if method not in ("truncate", "matchdc"):
        raise ValueError(f"method: {method!r} is not one of 'truncate', 'matchdc'")
    if not (isinstance(order, int) and 0 < order <= G.nstates):
        raise ValueError(f"order: {order!r} must be an integer in 1..{G.nstates}")
    if np.max(np.linalg.eigvals(G.A).real) >= 0:
        raise ValueError("reduce_model needs a stable model (balanced truncation of unstable parts is "
                         "not supported)")
    hsv = hankel_singular_values(G)
    Gr = control.balred(G, order, method=method)
    Gr = control.ss(Gr.A, Gr.B, Gr.C, Gr.D, inputs=list(G.input_labels), outputs=list(G.output_labels),
                    name=f"{G.name}_r{order}")
    return ReducedModel(sys=Gr, full=G, hsv=hsv, bound=float(2.0 * hsv[order:].sum()),
                        error=hinf_error(G, Gr), method=method)


def residualize(G: control.StateSpace, fast: tuple[str, ...] = FAST_HYDRAULIC_STATES, *,
                omega=None) -> ReducedModel:
    """Singular perturbation: the ``fast`` states (by name) are set to their quasi-static values.

    ``x2 = -A22^-1 (A21 x1 + B2 u)`` gives ``(A11 - A12 A22^-1 A21, B1 - A12 A22^-1 B2, ...)``; the
    slow states keep their names and meaning, so a state feedback designed on the reduced model acts
    on a subset of the plant's states.  The DC gain is kept; ``error`` is the achieved
    ``||G - Gr||_inf`` on ``omega`` (default up to 2 pi 100 Hz, the band a 1 kHz controller works in)
    and ``bound`` is ``nan`` (modal residualisation has no a-priori bound); ``hsv`` is empty.

    Examples
    --------
    >>> import hasctl
    >>> from hasctl.linear.scaling import scale_model
    >>> Gs = scale_model(hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize()).sys
    >>> r = residualize(Gs)
    >>> r.sys.nstates, r.sys.state_labels[-2:]
    (7, ['p_a', 'p_b'])
    """
    names = list(G.state_labels)
    unknown = [f for f in fast if f not in names]
    if unknown:
        raise ValueError(f"unknown state {unknown[0]!r}; states are {', '.join(names)}")
    i2 = [names.index(f) for f in fast]
    i1 = [k for k in range(len(names)) if k not in i2]
    A, B, C, D = G.A, G.B, G.C, G.D
    A22 = A[np.ix_(i2, i2)]
    X = np.linalg.solve(A22, np.hstack([A[np.ix_(i2, i1)], B[i2, :]]))
    X1, X2 = X[:, : len(i1)], X[:, len(i1):]
    Ar = A[np.ix_(i1, i1)] - A[np.ix_(i1, i2)] @ X1
    Br = B[i1, :] - A[np.ix_(i1, i2)] @ X2
    Cr = C[:, i1] - C[:, i2] @ X1
    Dr = D - C[:, i2] @ X2
    Gr = control.ss(Ar, Br, Cr, Dr, states=[names[k] for k in i1], inputs=list(G.input_labels),
                    outputs=list(G.output_labels), name=f"{G.name}_resid")
    omega = np.logspace(-2, np.log10(2 * np.pi * 100.0), 800) if omega is None else omega
    return ReducedModel(sys=Gr, full=G, hsv=np.zeros(0), bound=float("nan"), error=hinf_error(G, Gr, omega=omega),
                        method="residualize")
