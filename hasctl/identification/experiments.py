"""Excitations a rig plays for identification, what each one identifies, and synthetic records made from them.

A rig identifies a valve-controlled suspension by driving the valve with a known command while the ground
stays still.  :func:`multisine` (Schroeder phases: a low crest factor, so the most power within the
stroke), :func:`sine_sweep` (a logarithmic chirp) and :func:`steps` (doublets: a step and its opposite, so
the travel comes back) make the command; :func:`write` saves it as the CSV a rig controller plays
(``time [s],valve_command [-]``).  :func:`check` simulates the prior model under an excitation and
refuses one that would reach the travel stops or saturate the spool.

:func:`sensitivity` says which parameters an excitation identifies: the relative sensitivity of every
recorded output to each parameter along the prior's response, and the information matrix those give at
the sensors' noise levels.  ``rank`` orders the parameters from the best seen to the least; ``collinearity``
(Brun, Reichert & Kuensch, Water Resour. Res. 37(4), 2001) is ``1 / sqrt(lambda_min)`` of the unit-norm
sensitivities of the parameters ranked up to that one: above about 15 the set is not identifiable together.

:func:`synthesize` makes a record from an excitation on a chosen "true" car with the CVODES reference
integrator and sensor noise: the test data a fit must recover.

Examples
--------
>>> ex = multisine(duration=1.0, amplitude=0.2, seed=3)
>>> round(float(abs(ex.command).max()), 6), ex.dt, ex.name
(0.2, 0.001, 'multisine')
>>> d = steps(amplitude=0.1, hold=0.05, repeats=2)
>>> abs(float(d.command.sum())) < 1e-12                 # doublets: the travel comes back
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.hydraulic import HydraulicSuspension
from ..model.parameters import Parameters
from ..simulation.openloop import simulate_open_loop
from ..synthesis.kalman import SENSORS
from .record import DEVIATION as _DEVIATION, SIGNALS_OUT, Record, record_from_arrays, write_record

__all__ = ["Excitation", "multisine", "sine_sweep", "steps", "write", "check", "sensitivity", "synthesize",
           "SENSOR_NOISE", "DEFAULT_SIGNALS"]

#: the rig's sensors and their noise (standard deviation per 1 kHz sample, SI): the LQG's
#: (:data:`hasctl.synthesis.kalman.SENSORS`) without the spool LVDT, which a rig seldom has
SENSOR_NOISE = {k: v for k, v in SENSORS.items() if k != "spool_pos"}
#: what a rig records by default
DEFAULT_SIGNALS = ("body_acc", "susp_travel", "p_a", "p_b")


@dataclass(frozen=True)
class Excitation:
    """A valve command on a uniform grid: ``t`` [s], ``command`` [-] (a fraction of the spool stroke)."""

    t: np.ndarray
    command: np.ndarray
    name: str

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])


def _grid(duration: float, dt: float) -> np.ndarray:
    if not (math.isfinite(duration) and duration > 0 and math.isfinite(dt) and 0 < dt <= duration / 10):
        raise ValueError(f"excitation: duration {duration!r} s and dt {dt!r} s must be positive, with at least "
                         f"10 samples")
    return np.arange(int(round(duration / dt)) + 1) * dt


def _amplitude(a: float) -> float:
    if not (math.isfinite(a) and 0 < a <= 1):
        raise ValueError(f"excitation: amplitude {a!r} must be in (0, 1] (a fraction of the spool stroke)")
    return float(a)


def multisine(*, duration: float = 2.0, amplitude: float = 0.2, f_low: float = 0.5, f_high: float = 30.0,
              lines: int = 40, dt: float = 1e-3, seed: int = 0) -> Excitation:
    """A sum of ``lines`` sines, log-spaced from ``f_low`` to ``f_high`` [Hz], with Schroeder phases (plus a
    seeded random offset) scaled to peak ``amplitude``; it fades in and out over 0.1 s."""
    t = _grid(duration, dt)
    a = _amplitude(amplitude)
    if not (0 < f_low < f_high < 0.5 / dt) or lines < 1:
        raise ValueError(f"multisine: need 0 < f_low < f_high below Nyquist ({0.5 / dt:g} Hz) and lines >= 1")
    f = np.geomspace(f_low, f_high, lines)
    k = np.arange(1, lines + 1)
    phase = -np.pi * k * (k - 1) / lines + np.random.default_rng(seed).uniform(0, 2 * np.pi)
    u = np.sin(2 * np.pi * f[:, None] * t[None, :] + phase[:, None]).sum(axis=0)
    u *= _fade(t, 0.1)
    return Excitation(t=t, command=a * u / np.max(np.abs(u)), name="multisine")


def sine_sweep(*, duration: float = 4.0, amplitude: float = 0.15, f_low: float = 0.5, f_high: float = 30.0,
               dt: float = 1e-3) -> Excitation:
    """A logarithmic chirp from ``f_low`` to ``f_high`` [Hz] at ``amplitude``, faded in and out over 0.1 s."""
    t = _grid(duration, dt)
    a = _amplitude(amplitude)
    if not (0 < f_low < f_high < 0.5 / dt):
        raise ValueError(f"sine_sweep: need 0 < f_low < f_high below Nyquist ({0.5 / dt:g} Hz)")
    T = t[-1]
    r = math.log(f_high / f_low)
    phase = 2 * np.pi * f_low * T / r * (np.exp(r * t / T) - 1.0)
    return Excitation(t=t, command=a * np.sin(phase) * _fade(t, 0.1), name="sine-sweep")


def steps(*, amplitude: float = 0.1, hold: float = 0.1, repeats: int = 3, rest: float = 0.1, ramp: float = 0.01,
          dt: float = 1e-3) -> Excitation:
    """Doublets: ``+amplitude`` for ``hold`` seconds, ``-amplitude`` for as long, then ``rest`` at null;
    ``repeats`` times (the travel comes back after each).  Each step is a raised-cosine ramp of ``ramp``
    seconds (0: ideal steps), which keeps the excitation below about ``1 / ramp`` Hz: an ideal step
    excites the 610 Hz line mode, which a 1 kHz record aliases and the fit's fixed-step integration damps,
    and the bulk modulus comes out biased by several standard errors (``tools/identification_study.py``
    measures it: docs/identification_results.md)."""
    a = _amplitude(amplitude)
    if not (isinstance(repeats, int) and repeats >= 1):
        raise ValueError(f"steps: repeats {repeats!r} must be a positive integer")
    nh, nr = int(round(hold / dt)), int(round(rest / dt))
    if nh < 1 or nr < 0:
        raise ValueError(f"steps: hold {hold!r} s must be at least one sample and rest {rest!r} s not negative")
    one = np.concatenate([np.zeros(nr), np.full(nh, a), np.full(nh, -a)])
    u = np.concatenate([np.tile(one, repeats), np.zeros(nr + 1)])
    nramp = int(round(ramp / dt))
    if ramp < 0 or nramp > nh:
        raise ValueError(f"steps: ramp {ramp!r} s must be between 0 and the hold {hold!r} s")
    if nramp > 1:                      # each step a raised cosine of nramp samples (a moving average of it)
        w = 0.5 * (1 - np.cos(2 * np.pi * (np.arange(nramp) + 0.5) / nramp))
        u = np.convolve(u, w / w.sum())[: len(u)]
    return Excitation(t=np.arange(len(u)) * dt, command=u, name="steps")


def _fade(t, tf):
    w = np.ones_like(t)
    for x in (t, t[-1] - t):
        m = x < tf
        w[m] *= 0.5 * (1 - np.cos(np.pi * x[m] / tf))
    return w


def write(excitation: Excitation, path) -> None:
    """Save the command as the CSV (or NPZ) a rig plays: ``time [s],valve_command [-]``."""
    write_record(Path(path), excitation.t, {"valve_command": excitation.command})


def check(params: Parameters, excitation: Excitation, *, travel_fraction: float = 0.5) -> dict:
    """Simulate the prior under ``excitation``; refuse (ValueError) one whose travel would exceed
    ``travel_fraction`` of the distance to the stops or whose spool would saturate.  Returns the peak
    travel [m], the peak spool position [-] and the pressures' range [Pa]."""
    plant = HydraulicSuspension(params)
    r = _open_loop(plant, excitation)
    travel = float(np.max(np.abs(r.output("susp_travel"))))
    spool = float(np.max(np.abs(r.output("spool_pos"))))
    limit = travel_fraction * plant.travel_to_stop
    if travel > limit:
        raise ValueError(f"excitation {excitation.name}: the travel reaches {travel * 1e3:.1f} mm, beyond "
                         f"{travel_fraction:g} of the {plant.travel_to_stop * 1e3:.0f} mm to the stops; lower the "
                         f"amplitude or raise the lowest frequency")
    if spool >= 0.999:
        raise ValueError(f"excitation {excitation.name}: the spool saturates; lower the amplitude")
    p = np.concatenate([r.output("p_a"), r.output("p_b")])
    return {"travel_peak": travel, "spool_peak": spool, "pressure_range": (float(p.min()), float(p.max()))}


def _open_loop(plant, excitation: Excitation, *, rtol: float = 1e-8):
    u = np.column_stack([excitation.command, np.zeros_like(excitation.command)])
    return simulate_open_loop(plant, t=excitation.t, u=u, rtol=rtol)


def synthesize(params: Parameters, excitation: Excitation, *, signals=DEFAULT_SIGNALS, noise: dict | None = None,
               seed: int = 0, name: str | None = None) -> Record:
    """A record of ``signals`` from the car ``params`` under ``excitation`` (CVODES, rtol 1e-9) with white
    sensor noise (``noise``: signal -> standard deviation SI; default :data:`SENSOR_NOISE`).  Deviation
    outputs are about the car's own static equilibrium, as a rig zeroes its sensors at rest."""
    noise = dict(SENSOR_NOISE if noise is None else noise)
    clean = _clean_response(params, excitation, tuple(signals))
    rng = np.random.default_rng(seed)
    out = {"valve_command": excitation.command}
    for s in signals:
        y = clean[s]
        out[s] = y + rng.standard_normal(len(y)) * noise.get(s, 0.0)
    return record_from_arrays(excitation.t, out, name=name or f"{excitation.name}-{seed}")


#: the noiseless responses of the last few (car, excitation) pairs: records that differ only in their noise
#: seed (a coverage study) share one CVODES run
_CLEAN: dict = {}


def _clean_response(params: Parameters, excitation: Excitation, signals: tuple) -> dict:
    key = (params, excitation.t.tobytes(), np.asarray(excitation.command).tobytes(), signals)
    hit = _CLEAN.get(key)
    if hit is None:
        r = _open_loop(HydraulicSuspension(params), excitation, rtol=1e-9)
        hit = {s: np.asarray(r.output(s)).copy() for s in signals}
        if len(_CLEAN) >= 8:
            _CLEAN.pop(next(iter(_CLEAN)))
        _CLEAN[key] = hit
    return hit


def sensitivity(params: Parameters, excitation: Excitation, fields, *, signals=DEFAULT_SIGNALS,
                noise: dict | None = None) -> list[dict]:
    """Which of ``fields`` the excitation identifies, best first (module docstring).

    Returns one dict per field: ``field``, ``rank`` (1 = best seen), ``sensitivity`` (the RMS over the
    record and the signals of ``d y / d ln(theta)`` in noise units: how many noise standard deviations a 100 %
    change moves the outputs, per sample), ``stderr_rel`` (the relative standard error a fit of all ``fields``
    would reach on this excitation alone) and ``collinearity`` (of the fields ranked up to this one).
    """
    from .fit import _check_fit                      # the same field checks as the fit
    from .shooting import Problem, selection, sensitivities, shooting_model, simulate
    from ..model.parametric import theta_of
    fields = _check_fit(fields, params)
    noise = dict(SENSOR_NOISE if noise is None else noise)
    signals = tuple(signals)
    for s in signals:
        if s not in SIGNALS_OUT:
            raise ValueError(f"sensitivity: {s!r} is not an output of the plant; allowed: {', '.join(SIGNALS_OUT)}")
        if not (noise.get(s, 0) > 0):
            raise ValueError(f"sensitivity: no positive noise level for {s!r}; give noise={{{s!r}: std, ...}}")
    plant = HydraulicSuspension(params)
    model = shooting_model(plant, dt=excitation.dt, nfit=len(fields))
    E = selection(fields)
    rows = np.array([plant.output_names.index(s) for s in signals])
    U = np.column_stack([excitation.command, np.zeros_like(excitation.command)])
    prob = Problem(model=model, theta0=theta_of(params), E=E, nfit=len(fields), lower=np.zeros(len(fields)),
                   upper=np.zeros(len(fields)), inputs=(U,), measured=(np.zeros((len(U), len(signals))),), rows=rows,
                   sigma=np.array([noise[s] for s in signals]), offset_rows=np.zeros((len(signals), 0)),
                   dt=excitation.dt)
    z0 = np.asarray(plant.reference.x, float) / model.scale
    Z = simulate(prob, np.zeros(len(fields)), [z0])
    J, _ = sensitivities(prob, np.zeros(len(fields)), np.zeros(0), Z)
    n, p = model.n, len(fields)
    Js = J[:, n:n + p]                               # the parameters' columns
    sens = np.sqrt(np.mean(Js ** 2, axis=0))
    # the standard errors as identify() forms them: the initial state and the deviation sensors' zeros are
    # nuisances (a column of ones per offset signal, in noise units)
    dev = [j for j, s in enumerate(signals) if _DEVIATION[s]]
    ny = len(signals)
    Jo = np.zeros((J.shape[0], len(dev)))
    for c, j in enumerate(dev):
        Jo[j::ny, c] = 1.0
    Jn = np.hstack([J[:, :n], Jo])
    F = Js.T @ Js - Js.T @ Jn @ np.linalg.pinv(Jn.T @ Jn, rcond=1e-13, hermitian=True) @ Jn.T @ Js
    try:
        se = np.sqrt(np.maximum(np.diag(np.linalg.inv(F)), 0.0))
    except np.linalg.LinAlgError:
        se = np.full(p, np.inf)
    order = np.argsort(-sens)
    unit = Js / np.maximum(np.linalg.norm(Js, axis=0), 1e-300)
    out = []
    for rank, j in enumerate(order, start=1):
        S = unit[:, order[:rank]]
        lam = np.linalg.eigvalsh(S.T @ S).min()
        out.append({"field": fields[j], "rank": rank, "sensitivity": float(sens[j]), "stderr_rel": float(se[j]),
                    "collinearity": float(1.0 / math.sqrt(max(lam, 1e-300)))})
    return out
