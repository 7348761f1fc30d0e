"""Frequency responses the report uses, from python-control.

Road channels are given per road *height* (the plant's input is ``road_velocity``, so the response
per height is ``jw`` times the response per velocity), which is how suspension papers plot them and
where the invariant point sits: ``|body_acc / road height| = k_t / m_body`` at ``w = sqrt(k_t / m_u)``
for any force acting between the masses.

Examples
--------
>>> import numpy as np, hasctl
>>> p = hasctl.parameters.thesis()
>>> plant = hasctl.PassiveSuspension(p)
>>> w1 = np.sqrt(p.tyre_stiffness / p.unsprung_mass)
>>> fr = frequency_responses(plant.linearize(), omega=[w1])
>>> bool(np.isclose(abs(fr["road->body_acc"].complex[0]), p.tyre_stiffness / p.body_mass))
True
"""

from __future__ import annotations

import control
import numpy as np

from .scaling import scale_model

__all__ = ["ROAD_OUTPUTS", "frequency_responses", "invariant_point", "crossovers"]

ROAD_OUTPUTS = ("body_acc", "susp_travel", "tyre_force_dyn")


def _channel(G: control.StateSpace, out: str, inp: str, omega) -> np.ndarray:
    """One channel, evaluated on the scaled realisation and mapped back to SI.

    On the SI realisation of the hydraulic plant (cond(A) ~ 1e21) python-control's evaluation of
    G(jw) is wrong by 6 % at the invariant point; scaled (cond ~ 1e6) it is exact to 1e-13.
    """
    sm = scale_model(G)
    i, j = list(G.output_labels).index(out), list(G.input_labels).index(inp)
    sub = sm.sys[i, j]
    s = np.exp(1j * omega * G.dt) if G.isdtime(strict=True) else 1j * omega    # discrete: z = e^(jw dt)
    return np.asarray(sub(s)).reshape(-1) * (sm.sy[i] / sm.su[j])


def frequency_responses(G: control.StateSpace, *, omega=None) -> dict[str, control.FrequencyResponseData]:
    """Named responses of a (plant or closed-loop) model with input ``road_velocity``.

    Returns ``road->body_acc`` [(m/s^2)/m], ``road->body_acc_wk`` (the same, ISO 2631-1 Wk-weighted),
    ``road->susp_travel`` [m/m], ``road->tyre_force_dyn`` [N/m] per road height and, when the model has
    a ``valve_command`` input, ``valve->actuator_force`` [N/-].
    ``omega`` in rad/s (default 0.1 ... 1e4, 600 points).
    """
    omega = np.logspace(-1, 4, 600) if omega is None else np.asarray(omega, float)
    if "road_velocity" not in G.input_labels:
        raise ValueError(f"model has no road_velocity input (inputs: {list(G.input_labels)})")
    out = {}
    for name in ROAD_OUTPUTS:
        if name in G.output_labels:
            h = _channel(G, name, "road_velocity", omega) * (1j * omega)
            out[f"road->{name}"] = control.FrequencyResponseData(h, omega, name=f"road->{name}")
    if "road->body_acc" in out:     # ISO 2631-1 Wk-weighted body acceleration
        from .spectral import wk_weighting

        wk = np.asarray(wk_weighting()(1j * omega)).reshape(-1)
        out["road->body_acc_wk"] = control.FrequencyResponseData(out["road->body_acc"].complex * wk, omega,
                                                                 name="road->body_acc_wk")
    if "valve_command" in G.input_labels and "actuator_force" in G.output_labels:
        h = _channel(G, "actuator_force", "valve_command", omega)
        out["valve->actuator_force"] = control.FrequencyResponseData(h, omega, name="valve->actuator_force")
    return out


def invariant_point(*, tyre_stiffness: float, unsprung_mass: float, body_mass: float) -> tuple[float, float]:
    """``(w1 [rad/s], |body_acc / road height| there)`` = ``(sqrt(k_t/m_u), k_t/m_body)``."""
    return float(np.sqrt(tyre_stiffness / unsprung_mass)), float(tyre_stiffness / body_mass)


def crossovers(f, gain, *, falling: bool = False) -> list[float]:
    """Frequencies [Hz] where ``gain`` crosses 1 (log-linear interpolation between samples); with
    ``falling`` only where it falls through 1 (a loop's gain crossovers: the lowest is its bandwidth).

    >>> [round(x, 3) for x in crossovers([1.0, 10.0, 100.0], [10.0, 0.1, 10.0])]
    [3.162, 31.623]
    >>> [round(x, 3) for x in crossovers([1.0, 10.0, 100.0], [10.0, 0.1, 10.0], falling=True)]
    [3.162]
    """
    f, g = np.asarray(f, float), np.log(np.abs(np.asarray(gain, float)))
    cross = (g[:-1] > 0) & (g[1:] < 0) if falling else np.sign(g[:-1]) * np.sign(g[1:]) < 0
    out = []
    for i in np.nonzero(cross)[0]:
        lf0, lf1 = np.log(f[i]), np.log(f[i + 1])
        out.append(float(np.exp(lf0 + (lf1 - lf0) * g[i] / (g[i] - g[i + 1]))))
    return out
