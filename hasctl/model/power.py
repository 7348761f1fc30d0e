"""The power account of a hydraulic corner: where the pump's power goes, at every instant.

Every term is a power in W, computed from the plant's bond-graph sources, dissipators and stores
(:meth:`~hasctl.model.plant.Plant.power`), so the account closes as the audit does.  Signs: the pump
delivers ``pump_power >= 0``; every loss is ``>= 0``; ``actuator_power = F v_rel`` is the mechanical
power the cylinder puts into the car (negative while the car drives the piston); the storage rates are
the time derivatives of the stored energies (positive while charging).

Hydraulic balance, exact at every instant (the bond graph conserves power)::

    pump_power = relief_loss + valve_loss + leakage_loss + line_loss + hydraulic_storage_rate + actuator_power

``pump_power`` is the shaft power of the pump (an ideal displacement machine, so the hydraulic power it
delivers, ``w_pump g(p_supply)``): what the relief dumps is in it, as ``relief_loss``.  ``valve_loss`` is
the throttling of the four metering edges (their null leakage included); ``leakage_loss`` the piston
seal, the fail-safe bypass and a burst supply line; ``line_loss`` the lines' friction;
``hydraulic_storage_rate`` the rate of the oil's compression energy, the accumulator's gas energy and
the lines' kinetic energy, of which ``accumulator_power`` is the accumulator's gas (positive: storing).

Examples
--------
>>> import hasctl, numpy as np
>>> plant = hasctl.HydraulicSuspension(hasctl.parameters.upgraded())
>>> x = plant.reference.x.copy(); x[4] = 0.3                  # spool opened: flow into chamber A
>>> s = dict(zip(plant.signal_names, np.asarray(plant.signals(x, [0.3, 0.0])).ravel()))
>>> out = sum(s[k] for k in HYDRAULIC_LOSSES) + s["hydraulic_storage_rate"] + s["actuator_power"]
>>> bool(abs(out - s["pump_power"]) < 1e-9 * s["pump_power"])
True
"""

from __future__ import annotations

import casadi as ca

__all__ = ["HYDRAULIC_LOSSES", "HYDRAULIC_STORES", "POWER_SIGNALS", "power_signals"]

#: the hydraulic losses: signal -> the plant's dissipators it sums
HYDRAULIC_LOSSES = {
    "relief_loss": ("relief",),
    "valve_loss": ("edge_pa", "edge_at", "edge_pb", "edge_bt"),
    "leakage_loss": ("piston_leak", "bypass", "supply_burst"),
    "line_loss": ("line_a", "line_b"),
}
#: the hydraulic stores whose rate is ``hydraulic_storage_rate``
HYDRAULIC_STORES = ("accumulator_gas", "oil_supply", "oil_port_a", "oil_port_b", "line_a_kinetic",
                    "line_b_kinetic", "oil_chamber_a", "oil_chamber_b")
#: the power signals a hydraulic plant adds (with ``pump_power`` and ``actuator_power``, which it has)
POWER_SIGNALS = (*HYDRAULIC_LOSSES, "hydraulic_storage_rate", "accumulator_power")


def power_signals(x, xdot, *, dissipators: dict, stores: dict) -> dict:
    """The account's signals (module docstring) from the model's dissipators and stores; the storage
    rates are ``dH/dx . xdot`` (the stores depend on the state alone)."""
    def rate(expr):
        return ca.mtimes(ca.jacobian(expr, x), xdot)

    out = {k: sum(dissipators[n] for n in names) for k, names in HYDRAULIC_LOSSES.items()}
    out["hydraulic_storage_rate"] = rate(sum(stores[n] for n in HYDRAULIC_STORES))
    out["accumulator_power"] = rate(stores["accumulator_gas"])
    return out
