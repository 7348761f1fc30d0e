"""The supplies a hydraulic corner can have: the pump's delivered flow against the supply pressure.

``Parameters.supply`` names one (:data:`~hasctl.model.parameters.SUPPLIES`); the rest of the circuit, the
relief valve, the accumulator and the equations of :class:`~hasctl.model.hydraulic.HydraulicSuspension`
are the same for all, so the equilibrium, the exact linearisation and the power audit hold for each.
With ``Q = V_p w_p`` the pump's full flow and ``dp_s = p_supply - p0`` the supply's gauge pressure:

* ``fixed-pump`` (the seed's): ``w = Q`` whatever the pressure; what the circuit does not take goes over
  the relief valve at its cracking pressure, so the pump's shaft power is about ``Q p_relief`` at rest.
* ``pressure-compensated``: a variable pump whose compensator destrokes it over ``compensator_band``
  below ``compensator_pressure`` (its deadhead): ``w = Q r((p_c - dp_s) / band)``, ``r`` the unit ramp
  clipped to [0, 1] (smoothed).  At rest it delivers only the valve's null leakage, at ``p_c``.
* ``load-sensing``: the same pump with a margin spool fed by the higher of the two valve port pressures
  (a shuttle valve: the load signal ``p_LS``): ``w = Q r(min((p_LS + margin - p_s) / band,
  (p_c - dp_s) / band))``, the pressure cut-off of the compensator still in force.  The supply then
  sits ``margin`` above the load, so the valve throttles about ``margin`` instead of the whole supply
  pressure; at rest, with the chambers near half the supply, ``dp_s`` is about twice the margin.

The compensators are static (module :mod:`hasctl.model.parameters`, ``compensator_band``): the yoke's own
response is not modelled.

Examples
--------
>>> import dataclasses, hasctl
>>> pc = dataclasses.replace(hasctl.parameters.upgraded(), supply="pressure-compensated")
>>> plant = hasctl.HydraulicSuspension(pc)
>>> dp = plant.reference.state("p_supply") - pc.return_pressure
>>> pc.compensator_pressure - pc.compensator_band < dp < pc.compensator_pressure
True
"""

from __future__ import annotations

from .elements import smooth_ramp

__all__ = ["pump_stroke", "nominal_supply_pressure", "RAMP_SMOOTHING"]

#: smoothing of the compensators' unit ramp (in units of the ramp: 0.1 % of the band)
RAMP_SMOOTHING = 1e-3


def _unit(x):
    """The unit ramp clip(x, 0, 1), smoothed at both corners."""
    return smooth_ramp(x, RAMP_SMOOTHING) - smooth_ramp(x - 1.0, RAMP_SMOOTHING)


def _smooth_max(a, b, width):
    """max(a, b), smoothed over ``width``."""
    return b + smooth_ramp(a - b, width)


def pump_stroke(params, *, p_supply, p_port_a, p_port_b):
    """The fraction of the pump's full flow it delivers (1 for the fixed pump), as a CasADi expression."""
    kind = params.supply
    if kind == "fixed-pump":
        return 1.0 + 0 * p_supply
    band = params.compensator_band
    cut_off = (params.compensator_pressure - (p_supply - params.return_pressure)) / band
    if kind == "pressure-compensated":
        return _unit(cut_off)
    if kind == "load-sensing":
        load = _smooth_max(p_port_a, p_port_b, params.orifice_transition_pressure)
        margin = (load + params.load_sensing_margin - p_supply) / band
        return _unit(margin - smooth_ramp(margin - cut_off, RAMP_SMOOTHING))
    raise ValueError(f"supply {kind!r} is not one of fixed-pump, pressure-compensated, load-sensing")


def nominal_supply_pressure(params) -> float:
    """The gauge pressure a healthy supply holds at least [Pa], which the supply checks measure against:
    the relief setting (fixed pump), the compensator's (pressure-compensated), the margin (load-sensing:
    the supply follows the load down to it when the load signal is at tank pressure).

    Examples
    --------
    >>> import dataclasses, hasctl
    >>> p = hasctl.parameters.upgraded()
    >>> nominal_supply_pressure(p) == p.relief_cracking_pressure
    True
    >>> nominal_supply_pressure(dataclasses.replace(p, supply="load-sensing")) == p.load_sensing_margin
    True
    """
    return params.nominal_supply_pressure
