"""Glover-McFarlane H-infinity loop shaping: ``ncfsyn`` and ``ncfmargin``, with MATLAB's meaning.

python-control and slycot have no ``ncfsyn`` (slycot wraps no SB10ID), so it is written here from
the formulas of McFarlane & Glover (IEEE TAC 37(6), 1992; REFERENCES.md), on python-control's
Riccati solver (``care``) and H-infinity norm (``linfnorm``).  Positive feedback, as MATLAB:
``u = K y``.  For the shaped plant ``Gs = W2 G W1 = (A, B, C, D)``::

    R = I + D D',  S = I + D' D,  Abar = A - B S^-1 D' C
    Abar' X + X Abar - X B S^-1 B' X + C' R^-1 C = 0          (control ARE)
    Abar Z + Z Abar' - Z C' R^-1 C Z + B S^-1 B' = 0          (filter ARE)
    gamma_min = sqrt(1 + rho(X Z)),  eps_max = 1 / gamma_min

and the central controller for ``gamma = factor * gamma_min``::

    F = -S^-1 (D' C + B' X),  L = (1 - gamma^2) I + X Z
    Ak = A + B F + gamma^2 L'^-1 Z C' (C + D F),  Bk = gamma^2 L'^-1 Z C',  Ck = B' X,  Dk = -D'

``K = W1 Ks W2``.  The closed loop ``[I; K] (I - G K)^-1 [I, G]`` maps the disturbances at the plant
output and input to the plant output and the command; its H-infinity norm is at most ``gamma``.

Examples
--------
>>> import control
>>> G = control.tf(200, [10, 1]) * control.tf(1, [0.05, 1]) ** 2       # Skogestad & Postlethwaite Ex. 9.3
>>> W1 = control.tf([1, 2], [1, 0])
>>> K, CL, gamma, info = ncfsyn(G, W1)
>>> round(info["gamma_min"], 2), bool(gamma <= 1.1 * info["gamma_min"] * (1 + 1e-6))
(2.34, True)
"""

from __future__ import annotations

import control
import numpy as np

__all__ = ["ncfsyn", "ncfmargin", "loop_norm"]


def _as_ss(sys, what: str) -> control.StateSpace:
    if isinstance(sys, (int, float, np.ndarray)):
        sys = control.ss([], [], [], np.atleast_2d(np.asarray(sys, float)))
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise ValueError(f"{what} must be a control.StateSpace or TransferFunction, not {type(sys).__name__}")
    if sys.isdtime(strict=True):
        raise ValueError(f"{what} is discrete-time (dt = {sys.dt}); ncfsyn is for continuous-time systems: "
                         f"design in continuous time and discretise the controller")
    return control.ss(sys)


def _check_stabilisable(A, B, C, tol=1e-9):
    n = A.shape[0]
    for lam in np.linalg.eigvals(A):
        if lam.real < -tol * max(1.0, abs(lam)):
            continue
        M = A - lam * np.eye(n)
        if np.linalg.matrix_rank(np.hstack([M, B]), tol=1e-8 * max(1.0, np.abs(M).max())) < n:
            raise ValueError(f"the shaped plant is not stabilisable: mode {lam:.4g} cannot be reached from the input")
        if np.linalg.matrix_rank(np.vstack([M, C]), tol=1e-8 * max(1.0, np.abs(M).max())) < n:
            raise ValueError(f"the shaped plant is not detectable: mode {lam:.4g} is not seen at the output")


def loop_norm(G: control.StateSpace, K: control.StateSpace) -> control.StateSpace:
    """``[I; K] (I - G K)^-1 [I, G]`` (positive feedback): inputs (output disturbance, input
    disturbance), outputs (plant output y, command u)."""
    G, K = control.ss(G), control.ss(K)
    p, m = G.noutputs, G.ninputs
    Ag, Bg, Cg, Dg = G.A, G.B, G.C, G.D
    Ak, Bk, Ck, Dk = K.A, K.B, K.C, K.D
    E = np.eye(p) - Dg @ Dk
    if abs(np.linalg.det(E)) < 1e-12:
        raise ValueError("the loop is not well posed: I - D_G D_K is singular")
    Ei = np.linalg.inv(E)
    # y = Ei (Cg xg + Dg Ck xk + Dg wu + wy),  u = Ck xk + Dk y
    Yx = np.hstack([Ei @ Cg, Ei @ Dg @ Ck])
    Yw = np.hstack([Ei, Ei @ Dg])
    Ux = np.hstack([np.zeros((m, Ag.shape[0])), Ck]) + Dk @ Yx
    Uw = Dk @ Yw
    A = np.block([[Ag, np.zeros((Ag.shape[0], Ak.shape[0]))], [np.zeros((Ak.shape[0], Ag.shape[0])), Ak]])
    A = A + np.vstack([Bg @ Ux, Bk @ Yx])
    B = np.vstack([Bg @ Uw + np.hstack([np.zeros((Ag.shape[0], p)), Bg]), Bk @ Yw])
    return control.ss(A, B, np.vstack([Yx, Ux]), np.vstack([Yw, Uw]))


def ncfsyn(G, W1=None, W2=None, *, factor: float = 1.1):
    """Glover-McFarlane loop-shaping controller ``(K, CL, gamma, info)`` (see the module docstring).

    Parameters
    ----------
    G : control.StateSpace or TransferFunction
        Continuous-time plant, ``p`` outputs and ``m`` inputs, any ``D``.
    W1, W2 : optional
        Square pre- (m x m) and post- (p x p) compensators, continuous; default identity.
    factor : float
        ``gamma = factor * gamma_min``, ``factor > 1`` (MATLAB's default 1.1).

    Returns
    -------
    K : control.StateSpace
        The controller for ``G`` (positive feedback), ``K = W1 Ks W2``.
    CL : control.StateSpace
        ``[I; K] (I - G K)^-1 [I, G]``.
    gamma : float
        The achieved ``||[I; Ks] (I - Gs Ks)^-1 [I, Gs]||_inf`` of the shaped loop (<= factor * gamma_min).
    info : dict
        ``gamma_min``, ``emax`` (= 1 / gamma_min), ``Gs``, ``Ks``, ``X``, ``Z``.
    """
    if not (np.isfinite(factor) and factor > 1.0):
        raise ValueError(f"factor must be > 1 (gamma = factor * gamma_min), got {factor!r}")
    G = _as_ss(G, "G")
    p, m = G.noutputs, G.ninputs
    W1 = control.ss([], [], [], np.eye(m)) if W1 is None else _as_ss(W1, "W1")
    W2 = control.ss([], [], [], np.eye(p)) if W2 is None else _as_ss(W2, "W2")
    if W1.ninputs != W1.noutputs or W1.noutputs != m:
        raise ValueError(f"W1 must be square and {m}x{m} (the plant has {m} inputs), got {W1.noutputs}x{W1.ninputs}")
    if W2.ninputs != W2.noutputs or W2.ninputs != p:
        raise ValueError(f"W2 must be square and {p}x{p} (the plant has {p} outputs), got {W2.noutputs}x{W2.ninputs}")
    Gs = W2 * G * W1          # no minreal: a hidden unstable mode must be reported, not removed
    A, B, C, D = (np.asarray(M, float) for M in (Gs.A, Gs.B, Gs.C, Gs.D))
    if A.shape[0] == 0:
        raise ValueError("the shaped plant has no states: nothing to loop-shape")
    _check_stabilisable(A, B, C)
    R = np.eye(p) + D @ D.T
    S = np.eye(m) + D.T @ D
    Si, Ri = np.linalg.inv(S), np.linalg.inv(R)
    Abar = A - B @ Si @ D.T @ C
    sym = lambda M: 0.5 * (M + M.T)       # noqa: E731  (round-off asymmetry trips python-control's check)
    X, _, _ = control.care(Abar, B, sym(C.T @ Ri @ C), sym(S))
    Z, _, _ = control.care(Abar.T, C.T, sym(B @ Si @ B.T), sym(R))
    gamma_min = float(np.sqrt(1.0 + np.max(np.linalg.eigvals(X @ Z).real)))
    gam = factor * gamma_min
    F = -Si @ (D.T @ C + B.T @ X)
    L = (1.0 - gam ** 2) * np.eye(A.shape[0]) + X @ Z
    LtZC = np.linalg.solve(L.T, Z @ C.T)
    Ak = A + B @ F + gam ** 2 * LtZC @ (C + D @ F)
    Bk = gam ** 2 * LtZC
    Ks = control.ss(Ak, Bk, B.T @ X, -D.T)
    K = W1 * Ks * W2
    shaped = loop_norm(Gs, Ks)
    if np.max(np.linalg.eigvals(shaped.A).real) >= 0:
        raise ValueError("the central controller does not stabilise the shaped plant (numerical trouble)")
    achieved = float(control.linfnorm(shaped)[0])
    info = {"gamma_min": gamma_min, "emax": 1.0 / gamma_min, "gamma_bound": gam, "Gs": Gs, "Ks": Ks, "X": X, "Z": Z}
    return K, loop_norm(G, K), achieved, info


def ncfmargin(G, K, *, sign: int = 1) -> float:
    """Normalised coprime-factor stability margin ``b(G, K) = 1 / ||[I; K] (I - G K)^-1 [I, G]||_inf``.

    ``sign = +1`` is positive feedback ``u = K y`` (ncfsyn's convention), ``-1`` negative feedback;
    0 when the loop is unstable.

    Examples
    --------
    >>> import control
    >>> G = control.tf(1, [1, 1])
    >>> round(ncfmargin(G, -1.0), 4)           # unity negative feedback written as K = -1, positive sign
    0.7071
    """
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    G, K = _as_ss(G, "G"), _as_ss(K, "K")
    if sign == -1:
        K = -K
    T = loop_norm(G, K)
    if T.nstates and np.max(np.linalg.eigvals(T.A).real) >= 0:
        return 0.0
    return 1.0 / float(control.linfnorm(T)[0])
