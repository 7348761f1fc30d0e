"""H-infinity loop shaping of the full vehicle on its modal coordinates: heave, pitch and roll.

The quarter car's ``hinf-ls`` cascade (:mod:`hasctl.synthesis.hinfls`), taken to the whole car:

1. inner loop: the centralised full-state LQR (:func:`~hasctl.synthesis.vehicle.centralised_lqr`'s weights),
   ``u = -K x + T v``, which passes the pistons' flow and holds the tyres (a valve near null is a hydraulic
   lock);
2. outer loop, on the body's modes: ``v = K_ls(z) [a_heave, a_pitch, a_roll]``, the three modal
   accelerations (``heave_acc``, ``pitch_acc``, ``roll_acc``: what three accelerometers on the body give)
   to three modal commands ``v``, which ``T`` spreads over the four valves: heave all four alike, pitch the
   front against the rear, roll the left against the right (each column unit length; the warp, which moves
   no body mode, is left to the inner loop).  ``W2`` weights each modal acceleration by ``k_acc`` times a
   band-pass (``f_low .. f_high``: comfort), divided by the inner loop's gain of that mode at the band's
   centre so that the three modes are shaped alike; ``W1`` is a first-order roll-off at ``f_roll`` on each
   modal command.  :func:`~hasctl.synthesis.loopshaping.ncfsyn` robustifies the 3 x 3 shaped plant
   (``factor`` x gamma_min); ``Ks`` is reduced by balanced truncation to the smallest order that keeps 95 %
   of its margin.

Sampled data as for the quarter car: the inner loop's ZOH model at ``dt`` is mapped to the w-plane
(:func:`~hasctl.synthesis.hinfls.to_w_plane`), shaped and robustified there, and the controller mapped back
with Tustin, which keeps the margin.

Reported in ``info``: ``gamma_min``, ``gamma``, ``eps_full`` and ``eps`` (before and after reduction),
``order``, and per mode the frequency where the achieved loop's diagonal gain falls through 1 above ``f_low``
(``crossover_hz``, None where it never reaches 1: that mode's outer loop is only a small correction).

Examples
--------
>>> import hasctl
>>> K = hinf_ls_modal(hasctl.parameters.saloon(), limits={"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
...     **{f"susp_travel_{c}": 0.02 for c in ("fl", "fr", "rl", "rr")}})
>>> K.info["eps"] > 0.2, K.measurements[-3:]
(True, ('heave_acc', 'pitch_acc', 'roll_acc'))
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..linear.frequency import crossovers
from ..model.parameters import CORNERS, VehicleParameters
from .controllers import LinearController
from .hinfls import to_w_plane
from .lq import check_weights
from .loopshaping import ncfmargin, ncfsyn

__all__ = ["ModalLSSettings", "hinf_ls_modal", "vehicle_hinf_ls", "MODES", "modal_input_map"]

#: the body's modes the outer loop shapes, and the accelerations it measures
MODES = ("heave", "pitch", "roll")


@dataclass(frozen=True)
class ModalLSSettings:
    """Weights of :func:`hinf_ls_modal` (module docstring)."""

    k_acc: float = 0.3            # W2 gain on each mode, relative to the inner loop's gain at the band's centre
    f_low: float = 1.0            # W2 band-pass corners [Hz]
    f_high: float = 4.0
    f_roll: float = 30.0          # W1 roll-off [Hz]
    factor: float = 1.1           # gamma = factor * gamma_min
    reduce: bool = True

    def __post_init__(self):
        for k in ("k_acc", "f_low", "f_high", "f_roll", "factor"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ValueError(f"ModalLSSettings.{k}: {v!r} must be positive")
        if not self.f_low < self.f_high:
            raise ValueError(f"ModalLSSettings: f_low {self.f_low:g} Hz must be below f_high {self.f_high:g} Hz")
        if not self.factor > 1:
            raise ValueError(f"ModalLSSettings.factor: {self.factor!r} must be > 1")


def modal_input_map() -> np.ndarray:
    """``T`` (4 x 3): the valve commands ``fl, fr, rl, rr`` of a unit heave, pitch and roll command (columns of
    unit length; pitch: the front against the rear, roll: the left against the right)."""
    return 0.5 * np.array([[1.0, 1.0, 1.0], [1.0, 1.0, -1.0], [1.0, -1.0, 1.0], [1.0, -1.0, -1.0]])


def _tf(num, den):
    return control.ss(control.tf(num, den))


def hinf_ls_modal(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                  settings: ModalLSSettings | None = None, name: str = "hinf-ls-modal",
                  loop_points: int = 200) -> LinearController:
    """The modal cascade of the module docstring as one LinearController (measures the plant's states and the
    three modal accelerations); ``limits``, ``command_limit``: the inner LQR's Bryson weights."""
    from .vehicle import _check, _design_model, _full_state_gain, bryson_cost

    s = ModalLSSettings() if settings is None else settings
    plant = _check(params)
    check_weights(plant, limits, command_limit)
    G, Tp, Gs, Gd = _design_model(plant, dt)
    A, B, C, D = (np.asarray(M, float) for M in (Gd.A, Gd.B, Gd.C, Gd.D))
    nu = len(plant.commands)
    Bu = B[:, :nu]
    out = list(Gs.output_labels)
    K = bryson_cost(Gd, limits, command_limit)["K"]          # the centralised LQR's gain, the inner loop
    T = modal_input_map()
    meas = [f"{m}_acc" for m in MODES]
    Cm, Dm = C[[out.index(o) for o in meas]], D[[out.index(o) for o in meas]][:, :nu]
    if np.any(Dm != 0):
        raise ValueError("a modal acceleration depends directly on the valve commands: not supported")
    # the outer plant: the inner loop closed, v (3 modal commands) -> the modal accelerations, in the w-plane
    Go = to_w_plane(A - Bu @ K, Bu @ T, Cm - Dm @ K, Dm @ T, dt)
    w = lambda f: 2 * np.pi * f   # noqa: E731
    fc = np.sqrt(s.f_low * s.f_high)
    jc = 1j * (2.0 / dt) * np.tan(w(fc) * dt / 2)
    g0 = np.abs(np.diag(np.atleast_2d(Go(jc))))             # each mode's own gain at the band's centre
    band = _tf([1.0 / w(s.f_low), 0.0], [1.0 / w(s.f_low), 1.0]) * _tf([1.0], [1.0 / w(s.f_high), 1.0])
    W2 = control.append(*[band * (s.k_acc / g) for g in g0])
    W1 = control.append(*[_tf([w(s.f_roll)], [1.0, w(s.f_roll)]) for _ in MODES])
    Kfull, _, gamma, info = ncfsyn(Go, W1, W2, factor=s.factor)
    Gsh, Ks = info["Gs"], info["Ks"]
    eps_full = ncfmargin(Gsh, Ks)
    Ks_used = Ks
    if s.reduce and np.all(np.linalg.eigvals(Ks.A).real < 0):
        for r in range(1, Ks.nstates):
            Kr = control.balred(Ks, r, method="truncate")
            if ncfmargin(Gsh, Kr) >= 0.95 * eps_full:
                Ks_used = Kr
                break
    eps = ncfmargin(Gsh, Ks_used)
    Kd = control.c2d(W1 * Ks_used * W2, dt, "tustin")
    # on the plant: u = -K_plant (x - x_ref) + T (Cd xk + Dd a),  xk+ = Ad xk + Bd a
    Kx = _full_state_gain(plant, G, Gs, Tp, K)
    nS = len(plant.state_names)
    Bk = np.hstack([np.zeros((Kd.nstates, nS)), np.asarray(Kd.B)])
    Dk = np.hstack([-Kx, T @ np.asarray(Kd.D)])
    ref = plant.reference
    m0 = np.r_[ref.x, [ref.output(o) for o in meas]]
    ctrl = LinearController(A=np.asarray(Kd.A), B=Bk, C=T @ np.asarray(Kd.C), D=Dk, dt=dt,
                            measurements=(*plant.state_names, *meas), commands=plant.commands, m0=m0,
                            u0=np.zeros(nu), name=name, lower=-1.0, upper=1.0)
    f = np.logspace(-1, np.log10(0.45 / dt), loop_points)
    jw = 1j * (2.0 / dt) * np.tan(np.pi * f * dt)
    Lw = Gsh * Ks_used
    diag = np.array([np.abs(np.diag(np.atleast_2d(Lw(x)))) for x in jw])          # each mode's own loop gain
    shaped = np.array([np.abs(np.diag(np.atleast_2d(Gsh(x)))) for x in jw])
    cross = {}
    for i, m in enumerate(MODES):
        xs = [x for x in crossovers(f, diag[:, i], falling=True) if x >= s.f_low]
        cross[m] = xs[0] if xs else None
    ctrl.info = {"settings": s, "gamma_min": info["gamma_min"], "gamma": gamma, "eps_full": eps_full, "eps": eps,
                 "order_full": Kfull.nstates, "order": Kd.nstates, "crossover_hz": cross, "mode_gain_at_centre": g0,
                 "loop": {"f": f, "L": diag, "Gs": shaped}, "limits": dict(limits), "command_limit": command_limit,
                 "modal_input_map": T, "corners": CORNERS}
    return ctrl


def vehicle_hinf_ls(params: VehicleParameters, *, limits: dict, command_limit: float = 1.0, dt: float = 1e-3,
                    settings: ModalLSSettings | None = None, name: str = "hinf-ls-modal", summary: str = ""):
    """:func:`hinf_ls_modal` as a Design."""
    from .vehicle import _design

    ctrl = hinf_ls_modal(params, limits=limits, command_limit=command_limit, dt=dt, settings=settings, name=name)
    s = ctrl.info["settings"]
    return _design(name, ctrl, params, summary=summary or (
        f"H-infinity loop shaping of heave, pitch and roll ({s.f_low:g}-{s.f_high:g} Hz) around the centralised "
        f"LQR; eps {ctrl.info['eps']:.2f}"), details={"limits": dict(limits), "command_limit": command_limit,
                                                       "settings": s, "eps": ctrl.info["eps"],
                                                       "crossover_hz": ctrl.info["crossover_hz"]})
