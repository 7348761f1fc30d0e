"""The ``hinf-ls`` design: Glover-McFarlane loop shaping of the body acceleration around an inner LQR.

Why two loops.  With the valve near null the cylinder is a hydraulic lock: a controller must pass the
piston's flow, and soften it with pressure feedback, with the right phase up to the wheel hop, or the
car rides on a rigid strut.  Loop shaping the valve directly (measured outputs body velocity, travel,
acceleration; several weightings tried, ``tools/hinf_ls.py`` keeps the record) gave robust but
harsh loops, 1.2-4x the passive car's body acceleration.  So the design is a cascade:

1. inner loop: a full-state discrete LQR (:func:`hasctl.synthesis.lq.lq_design`) with Bryson limits
   ``inner_limits``, ``u = -K x + v``: on travel and tyre load for road holding, or mostly on the
   actuator force, which makes it a force loop (it holds the cylinder's force near its static value, the car
   rides on its spring and damper and ``v`` moves the force);
2. outer loop: ``v = K_ls(z) [a_body, travel]``, the accelerometer shaped by ``k_acc`` times a
   band-pass (``f_low`` .. ``f_high``: comfort) and the travel by ``k_travel`` times a low-pass
   (``f_travel``: keeps the car centred; ``k_travel = 0`` leaves it out),
   ``W1`` a first-order roll-off at ``f_roll``, robustified by
   :func:`hasctl.synthesis.loopshaping.ncfsyn` (``factor`` x gamma_min).

Sampled data.  ``ncfsyn`` is continuous-time; the 1 kHz loop is designed exactly by the bilinear
(w-plane) transform: the ZOH model of the inner closed loop at ``dt`` is mapped to the continuous
system whose Tustin transform it is (:func:`to_w_plane`), shaped and robustified there, and the
controller mapped back with Tustin.  The bilinear map preserves stability and H-infinity norms, so
the margin computed in the w-plane is the margin of the sampled loop.  (Designing in s and
discretising afterwards was unstable at 1 kHz: the inner loop's gain stays above 1 to ~300 Hz.)
``Ks`` is reduced by balanced truncation to the smallest order that keeps 95 % of ``ncfmargin(Gs, Ks)``.

Reported in ``info``: ``gamma_min``, ``emax`` (= 1/gamma_min), the achieved ``gamma`` of the shaped
outer loop, ``eps_full`` / ``eps`` (``ncfmargin(Gs, Ks)`` before and after reducing ``Ks``),
``order_full`` / ``order`` of ``K_ls = W1 Ks W2``, ``crossover_hz`` / ``shaped_crossover_hz`` (the lowest
frequency above the accelerometer band's lower corner ``f_low`` where the largest singular value of the
achieved loop ``Gs Ks`` / of the shaped plant ``Gs`` falls through 1, the comfort loop's bandwidth; None
when it never does, and then the outer loop is only a small correction to the inner LQR; below ``f_low``
the travel channel's low-pass has crossovers of its own), ``input_margins`` (disk margins at the valve of the
whole loop and of the inner LQR alone), and the singular-value data of
``G`` (inner closed loop, v -> a_body), ``Gs = W2 G W1`` and the achieved loop ``Gs Ks`` for the report.

Examples
--------
>>> import hasctl
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.upgraded())
>>> K = hinf_ls_controller(plant, dt=1e-3)
>>> K.info["eps"] >= 0.25, K.measurements[-2:]
(True, ('body_acc', 'susp_travel'))
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from .controllers import LinearController
from ..linear.frequency import crossovers
from ..model.plant import Plant
from .loopshaping import ncfmargin, ncfsyn
from .lq import lq_design

__all__ = ["HinfLSSettings", "hinf_ls_controller", "to_w_plane", "outer_loop_acts", "CROSSOVER_FACTOR"]


@dataclass(frozen=True)
class HinfLSSettings:
    """Weights of the ``hinf-ls`` design.  The defaults are a reference shaping (an accelerometer band of
    2-5 Hz and a travel channel around the class C inner LQR); the catalogue's ``hinf-ls`` uses
    ``tools/hinf_ls.py``'s choice for the upgraded set, stored in ``hasctl/data/hinf_ls.json``."""

    inner_limits: dict = field(default_factory=lambda: {"body_acc": 1.0, "susp_travel": 0.0316,
                                                        "tyre_force_dyn": 3162.0})
    inner_command_limit: float = 1.0
    k_acc: float = 0.2            # W2 gain on the accelerometer [1 / (m/s^2)], scaled units
    f_low: float = 2.0            # W2 band-pass corners [Hz]
    f_high: float = 5.0
    f_roll: float = 30.0          # W1 roll-off [Hz]
    factor: float = 1.1           # gamma = factor * gamma_min
    reduce: bool = True           # balanced truncation of K_ls while it keeps 95 % of b(G, K_ls)
    k_travel: float = 0.01        # W2 gain on the travel [1/mm] (0: the outer loop measures only the acceleration)
    f_travel: float = 0.3         # its low-pass corner [Hz]

    def __post_init__(self):
        for k in ("k_acc", "f_low", "f_high", "f_roll", "inner_command_limit"):
            v = getattr(self, k)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"HinfLSSettings.{k}: {v!r} must be positive")
        if not self.f_low < self.f_high:
            raise ValueError(f"HinfLSSettings: f_low {self.f_low!r} Hz must be below f_high {self.f_high!r} Hz")
        if not (np.isfinite(self.factor) and self.factor > 1):
            raise ValueError(f"HinfLSSettings.factor: {self.factor!r} must be > 1")


#: how far (a factor either way) the achieved loop's crossover may sit from the shaped plant's and from the
#: accelerometer weight's band for the outer loop to count as acting where the shaping put it
CROSSOVER_FACTOR = 2.0


def outer_loop_acts(info: dict, settings: HinfLSSettings) -> bool:
    """True when the outer loop does what the shaping asks: the achieved loop ``Gs Ks`` crosses 1
    (``info["crossover_hz"]``, from a controller's ``info`` or a design's ``details``) within
    :data:`CROSSOVER_FACTOR` of the accelerometer band ``f_low .. f_high`` and of where the shaped plant
    ``Gs`` crosses 1.  False for a loop whose gain never reaches 1: a small correction to the inner LQR.

    >>> outer_loop_acts({"crossover_hz": 6.0, "shaped_crossover_hz": 8.6}, HinfLSSettings())
    True
    >>> outer_loop_acts({"crossover_hz": None, "shaped_crossover_hz": 8.6}, HinfLSSettings())
    False
    """
    fc, fs = info["crossover_hz"], info["shaped_crossover_hz"]
    k = CROSSOVER_FACTOR
    return (fc is not None and fs is not None and settings.f_low / k <= fc <= settings.f_high * k
            and 1 / k <= fc / fs <= k)


def to_w_plane(Ad, Bd, Cd, Dd, dt: float) -> control.StateSpace:
    """The continuous system whose Tustin (bilinear) transform at ``dt`` is ``(Ad, Bd, Cd, Dd)``.

    Inverse of scipy's ``cont2discrete(method="bilinear")``; ``control.c2d(G, dt, "tustin")`` maps it
    back exactly.

    Examples
    --------
    >>> G = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    >>> Gd = control.c2d(G, 0.1, "tustin")
    >>> W = to_w_plane(Gd.A, Gd.B, Gd.C, Gd.D, 0.1)
    >>> bool(np.allclose([W.A[0, 0], (W.C @ W.B)[0, 0], W.D[0, 0]], [-1.0, 1.0, 0.0]))
    True
    """
    Ad, Bd, Cd, Dd = (np.atleast_2d(np.asarray(M, float)) for M in (Ad, Bd, Cd, Dd))
    eye = np.eye(Ad.shape[0])
    if np.min(np.abs(np.linalg.eigvals(Ad + eye))) < 1e-12:
        raise ValueError("the discrete model has a pole at z = -1: no w-plane equivalent")
    Ac = (2.0 / dt) * np.linalg.solve(Ad + eye, Ad - eye)
    ima = eye - 0.5 * dt * Ac
    Bc = ima @ Bd / dt
    Cc = Cd @ ima
    return control.ss(Ac, Bc, Cc, Dd - 0.5 * Cc @ Bd)


def _input_margins(P, K) -> dict:
    """Disk margins (python-control ``disk_margins``, balanced skew) of the sampled loop broken at the
    valve: the simultaneous gain [dB] and phase [deg] variation it tolerates.  ``u = K y`` is positive
    feedback, so the open loop is ``-K P``."""
    L = -(K * P)
    omega = np.logspace(-1, np.log10(0.999 * np.pi / L.dt), 2000)
    dm, dgm, dpm = control.disk_margins(L, omega, skew=0.0)
    return {"disk_margin": float(dm), "gain_margin_db": float(dgm), "phase_margin_deg": float(dpm)}


def _tf(num, den):
    return control.ss(control.tf(num, den))


def hinf_ls_controller(plant: Plant, *, dt: float, settings: HinfLSSettings | None = None, name: str = "hinf-ls",
            loop_points: int = 300) -> LinearController:
    """The cascade of the module docstring as one LinearController (measures the state and ``body_acc``)."""
    s = HinfLSSettings() if settings is None else settings
    if "valve_command" not in plant.input_names:
        raise ValueError(f"hinf-ls needs the hydraulic plant, not {plant.name!r}")
    op = plant.reference
    d = lq_design(plant, dt=dt, limits=s.inner_limits, command_limit=s.inner_command_limit, op=op)
    Gd, sm, K = d.model, d.scaled, d.gain
    Phi, Gam = Gd.A, Gd.B[:, [0]]
    outer = ("body_acc",) + (("susp_travel",) if s.k_travel > 0 else ())
    rows = [list(Gd.output_labels).index(o) for o in outer]
    Ca, Da = Gd.C[rows], Gd.D[rows][:, [0]]
    if np.any(Da != 0):
        raise ValueError("the accelerometer depends directly on the valve command: not supported")
    # outer plant: the inner LQR loop closed, v -> a_body, in the w-plane
    G = to_w_plane(Phi - Gam @ K, Gam, Ca - Da @ K, Da, dt)
    w = lambda f: 2 * np.pi * f   # noqa: E731
    W2 = _tf([s.k_acc / w(s.f_low), 0.0], [1.0 / w(s.f_low), 1.0]) * _tf([1.0], [1.0 / w(s.f_high), 1.0])
    if s.k_travel > 0:      # travel: a low-pass weight, keeps the car centred below f_travel
        W2 = control.append(W2, _tf([s.k_travel], [1.0 / w(s.f_travel), 1.0]))
    W1 = _tf([w(s.f_roll)], [1.0, w(s.f_roll)])
    Kfull, _, gamma, info = ncfsyn(G, W1, W2, factor=s.factor)
    Gs, Ks = info["Gs"], info["Ks"]
    eps_full = ncfmargin(Gs, Ks)
    Ks_used = Ks
    if s.reduce and np.all(np.linalg.eigvals(Ks.A).real < 0):
        for r in range(1, Ks.nstates):             # smallest balanced truncation keeping 95 % of eps
            Kr = control.balred(Ks, r, method="truncate")
            if ncfmargin(Gs, Kr) >= 0.95 * eps_full:
                Ks_used = Kr
                break
    eps_used = ncfmargin(Gs, Ks_used)
    Kls = W1 * Ks_used * W2
    Kd = control.c2d(Kls, dt, "tustin")
    # classical margins at the valve input, the whole controller [-K, K_ls] around the bare plant
    n = Phi.shape[0]
    P = control.ss(Phi, Gam, np.vstack([np.eye(n), Ca]), np.vstack([np.zeros((n, 1)), Da]), dt)
    no = len(outer)
    Kz = control.ss(Kd.A, np.hstack([np.zeros((Kd.nstates, n)), Kd.B]), Kd.C, np.hstack([-K, Kd.D]), dt)
    Kz0 = control.ss([], [], [], np.hstack([-K, np.zeros((1, no))]), dt)
    margins = {lab: _input_margins(P, kk) for lab, kk in (("hinf-ls", Kz), ("inner LQR alone", Kz0))}
    # physical units: u = u0 + su * (-K x~ + Kd a~),  x~ = (x - x0) / sx,  a~ = a / sa
    su = sm.su[plant.input_index("valve_command")]
    sa = np.array([sm.sy[list(sm.physical.output_labels).index(o)] for o in outer])
    row = sm.gain_to_physical(-K, states=d.states, command="valve_command")
    nS = len(plant.state_names)
    B = np.hstack([np.zeros((Kd.nstates, nS)), Kd.B / sa[None, :]])
    D = np.hstack([row, Kd.D * su / sa[None, :]])
    meas = tuple(plant.state_names) + outer
    m0 = np.r_[op.x, [op.output(o) for o in outer]]
    ctrl = LinearController(A=Kd.A, B=B, C=Kd.C * su, D=D, dt=dt, measurements=meas, commands=("valve_command",),
                            m0=m0, u0=op.u[[0]], name=name)
    # singular values (SISO: magnitudes) against real frequency: w-plane frequency (2/dt) tan(w dt / 2)
    f = np.logspace(-1, np.log10(0.45 / dt), loop_points)
    jw = 1j * (2.0 / dt) * np.tan(np.pi * f * dt)
    def mag(sys):      # largest singular value
        return np.array([np.linalg.svd(np.atleast_2d(sys(x)), compute_uv=False)[0] for x in jw])
    loop = {"f": f, "G": mag(G), "Gs": mag(Gs), "L": mag(Gs * Ks_used)}
    # the crossovers in the comfort band: where the loop falls through 1 above the accelerometer weight's
    # lower corner (below it the travel channel's low-pass has crossovers of its own)
    fc, fs = ([x for x in crossovers(f, loop[k], falling=True) if x >= s.f_low] for k in ("L", "Gs"))
    ctrl.info = {"settings": s, "gamma_min": info["gamma_min"], "emax": info["emax"], "gamma": gamma,
                 "eps_full": eps_full, "eps": eps_used, "order_full": Kfull.nstates, "order": Kls.nstates,
                 "Gs": Gs, "Ks": Ks_used,
                 "input_margins": margins,
                 "inner_gain": row, "loop": loop,
                 "crossover_hz": fc[0] if fc else None, "shaped_crossover_hz": fs[0] if fs else None,
                 "limits": dict(s.inner_limits), "command_limit": s.inner_command_limit}
    return ctrl
