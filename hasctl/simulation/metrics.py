"""Performance metrics: time-domain (from a simulation) and spectral (from a linear model).

Time domain, :func:`time_metrics`, over every sample of a run (simulations start at the equilibrium):

=========================== ===============================================================
``body_acc_rms``            RMS body acceleration [m/s^2]
``body_acc_wk_rms``         RMS of the ISO 2631-1 Wk-weighted body acceleration [m/s^2]
``body_acc_vdv``            vibration dose value of the weighted acceleration [m/s^1.75]
``comfort``                 ISO 2631-1 comfort label(s) of ``body_acc_wk_rms`` (the bands overlap)
``body_acc_peak``           max |body acceleration| [m/s^2]
``susp_travel_rms``, ``susp_travel_peak``   suspension travel from the equilibrium [m]
``susp_travel_dyn``         standard deviation of the travel (about its mean: rattle without levelling) [m]
``time_above_travel_limit`` time with |travel| above ``travel_limit`` (default: to the nearer stroke end) [s]
``tyre_load_rms_rel``       RMS dynamic tyre load / static tyre load [-]
``tyre_load_peak_rel``      max |dynamic tyre load| / static tyre load [-]
``tyre_liftoff_fraction``   fraction of time with no tyre contact [-]
``actuator_force_rms``      RMS actuator force deviation [N]
``spool_saturation_fraction`` fraction of valve commands at or beyond the spool stroke [-] (nan without a valve)
``min_chamber_pressure``    lowest p_a, p_b [Pa, absolute] (the cavitation margin)
``hydraulic_power_mean``    mean hydraulic power the valve draws from the supply [W]
``pump_power_mean``         mean pump power [W]
``actuator_power_mean``     mean mechanical power of the actuator into the car [W]
=========================== ===============================================================

Spectral, :func:`spectral_rms`: for a stable linear model (continuous, or discrete with the road
velocity held over each sample as in the simulation, ``P = A P A' + B (S / 2dt) B'``) with input ``road_velocity`` driven by
white noise of one-sided PSD S (an ISO 8608 w = 2 road, :func:`hasctl.roads.velocity_psd`), the state
covariance P solves ``A P + P A' + B (S/2) B' = 0`` and the output variances are ``diag(C P C')``, on
the scaled model so that the Lyapunov solve is well conditioned.  The ISO band's upper limit
(10 cycles/m) is not modelled: the white velocity covers all frequencies.

Examples
--------
>>> import numpy as np
>>> W = wk_weighting()
>>> [round(float(abs(W(2j * np.pi * f))), 3) for f in (0.5, 1.0, 4.0, 6.3, 12.5)]
[0.418, 0.482, 0.967, 1.054, 0.902]
"""

from __future__ import annotations

import functools
import math

import control
import numpy as np
import scipy.signal

from ..linear.spectral import wk_factors, spectral_rms, wk_weighting

__all__ = ["wk_weighting", "wk_filter", "comfort_label", "COMFORT_BANDS", "time_metrics", "spectral_rms",
           "METRIC_UNITS"]

#: ISO 2631-1 Annex C comfort reactions to the weighted RMS acceleration [m/s^2]
COMFORT_BANDS = (
    (0.0, 0.315, "not uncomfortable"), (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"), (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"), (2.0, math.inf, "extremely uncomfortable"),
)

METRIC_UNITS = {
    "body_acc_rms": "m/s^2", "body_acc_wk_rms": "m/s^2", "body_acc_vdv": "m/s^1.75", "body_acc_peak": "m/s^2",
    "susp_travel_rms": "m", "susp_travel_peak": "m", "susp_travel_dyn": "m", "time_above_travel_limit": "s",
    "tyre_load_rms_rel": "-", "tyre_load_peak_rel": "-", "tyre_liftoff_fraction": "-",
    "actuator_force_rms": "N", "spool_saturation_fraction": "-", "min_chamber_pressure": "Pa",
    "hydraulic_power_mean": "W", "pump_power_mean": "W", "actuator_power_mean": "W", "comfort": "",
}


def wk_filter(acc: np.ndarray, dt: float) -> np.ndarray:
    """Wk-weighted acceleration: each second-order factor discretised by the bilinear transform and
    cascaded (second-order sections), zero initial state."""
    return scipy.signal.sosfilt(_wk_sos(float(dt)), acc)


@functools.lru_cache(maxsize=8)
def _wk_sos(dt: float) -> np.ndarray:
    sos = []
    for factor in wk_factors():
        d = control.sample_system(factor, dt, method="bilinear")
        num = np.asarray(d.num[0][0], float).ravel()
        den = np.asarray(d.den[0][0], float).ravel()
        num = np.concatenate([np.zeros(3 - len(num)), num])
        den = np.concatenate([np.zeros(3 - len(den)), den])
        sos.append(np.concatenate([num, den]) / den[0])
    return np.array(sos)


def comfort_label(aw_rms: float) -> str:
    """ISO 2631-1 reaction(s) for a weighted RMS acceleration; overlapping bands are joined by '/'."""
    labels = [name for lo, hi, name in COMFORT_BANDS if lo <= aw_rms < hi]
    return " / ".join(labels)


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(v)))) if len(v) else 0.0


def time_metrics(*, t: np.ndarray, signals: dict[str, np.ndarray], static_tyre_load: float,
                 travel_limit: float, commands: np.ndarray | None = None) -> dict:
    """The metrics of the module table from sampled signals (names as the plant's outputs/signals).

    ``signals`` needs ``body_acc``, ``susp_travel``, ``tyre_force_dyn``; the hydraulic ones
    (``actuator_force``, ``p_a``, ``p_b``, ``supply_power``, ``pump_power``, ``actuator_power``)
    count as zero when absent.
    """
    dt = float(t[1] - t[0])
    acc = signals["body_acc"]
    aw = wk_filter(acc, dt)
    travel = signals["susp_travel"]
    tyre = signals["tyre_force_dyn"]
    zero = np.zeros_like(acc)
    force = signals.get("actuator_force", zero)
    m = {
        "body_acc_rms": _rms(acc),
        "body_acc_wk_rms": _rms(aw),
        "body_acc_vdv": float(np.sum(aw ** 4) * dt) ** 0.25,
        "body_acc_peak": float(np.max(np.abs(acc))),
        "susp_travel_rms": _rms(travel),
        "susp_travel_peak": float(np.max(np.abs(travel))),
        "susp_travel_dyn": float(np.std(travel)),
        "time_above_travel_limit": float(np.sum(np.abs(travel) > travel_limit) * dt),
        "tyre_load_rms_rel": _rms(tyre) / static_tyre_load,
        "tyre_load_peak_rel": float(np.max(np.abs(tyre))) / static_tyre_load,
        "tyre_liftoff_fraction": float(np.mean(tyre <= -static_tyre_load)),
        "actuator_force_rms": _rms(force),
        "spool_saturation_fraction": (float(np.mean(np.abs(commands) >= 1.0)) if commands is not None and len(commands)
                                      else math.nan),
        "min_chamber_pressure": float(min(np.min(signals["p_a"]), np.min(signals["p_b"]))) if "p_a" in signals else math.nan,
        "hydraulic_power_mean": float(np.mean(signals.get("supply_power", zero))),
        "pump_power_mean": float(np.mean(signals.get("pump_power", zero))),
        "actuator_power_mean": float(np.mean(signals.get("actuator_power", zero))),
    }
    m["comfort"] = comfort_label(m["body_acc_wk_rms"])
    return m
