"""Model reduction for synthesis: balanced truncation or residualisation (python-control ``balred``).

Reduction works on the scaled model (:func:`hasctl.scaling.scale_model`), where the Hankel singular
values mean something; it returns the reduced model in the same scaled coordinates, its Hankel
singular values and the a-priori error bound ``2 * sum(discarded HSV)`` on ``||G - Gr||_inf`` (valid
for both truncation and singular-perturbation residualisation, ``method="matchdc"``, which keeps the
DC gain).  Synthesis may use the reduced model; every controller is then checked on the full model.

Examples
--------
>>> import hasctl
>>> from hasctl.scaling import scale_model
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

__all__ = ["ReducedModel", "reduce_model", "hinf_error"]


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
    hsv = np.asarray(control.hsvd(G), float)
    Gr = control.balred(G, order, method=method)
    Gr = control.ss(Gr.A, Gr.B, Gr.C, Gr.D, inputs=list(G.input_labels), outputs=list(G.output_labels),
                    name=f"{G.name}_r{order}")
    return ReducedModel(sys=Gr, full=G, hsv=hsv, bound=float(2.0 * hsv[order:].sum()),
                        error=hinf_error(G, Gr), method=method)
