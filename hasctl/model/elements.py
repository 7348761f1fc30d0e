"""Constitutive laws of the hydraulic elements, as CasADi-compatible expressions.

Each function takes CasADi symbols or plain floats (it then returns a ``casadi.DM``) and uses only
smooth operations, so the plant's Jacobians are exact and finite everywhere.

Conventions (held by every plant in :mod:`hasctl.plant`):

* pressures ``p`` are absolute [Pa]; ``p0`` is the return (tank) pressure, where the oil density is
  the reference density ``rho0`` (Table 10's 850 kg/m^3);
* the oil has a constant bulk modulus ``E``: ``rho = rho0 * exp((p - p0) / E)``;
* flows ``w`` are *reference volume flows*, mass flow / rho0 [m^3/s].  At a node of volume V the mass
  balance gives the textbook ``dp/dt = (E / V) (Q - dV/dt)`` with ``Q = w rho0 / rho`` the volume
  flow at the node's density;
* the effort conjugate to ``w`` is ``g(p) = rho0 * integral(dp / rho) = E (1 - exp(-(p - p0)/E))``
  [Pa], within p^2/(2E) (0.3 % at 10 MPa) of ``p - p0``.  With it the power balance of the network
  closes exactly: a store of oil holds ``E V (exp(x) - 1 - x)``, x = (p - p0)/E, and every orifice
  dissipates ``w (g1 - g2) >= 0``.  (With the textbook law and effort ``p`` it cannot close: the
  piston work of a variable-volume chamber leaves a residual p^2 dV/dt / (2E).)  This is the
  mass-flow formulation of isothermal-liquid libraries such as Simscape's.
"""

from __future__ import annotations

import casadi as ca

__all__ = [
    "smooth_ramp", "orifice_flow", "relief_flow", "laminar_flow", "density_ratio", "effort",
    "node_pressure_rate", "oil_energy",
]


def smooth_ramp(x, width):
    """Smooth positive part ``(x + sqrt(x^2 + width^2)) / 2`` (-> max(x, 0) as width -> 0).

    Examples
    --------
    >>> abs(float(smooth_ramp(1.0, 1e-6)) - 1.0) < 1e-12, float(smooth_ramp(-1.0, 1e-6)) < 1e-12
    (True, True)
    """
    return 0.5 * (x + ca.sqrt(x * x + width * width))


def orifice_flow(area, dp, *, cd, rho, dp_t):
    """Turbulent orifice flow with a laminar regularisation near ``dp = 0`` [m^3/s].

    ``Q = cd * area * sqrt(2/rho) * dp / (dp^2 + dp_t^2)^(1/4)``: odd and monotone in ``dp``, linear
    (laminar) for ``|dp| << dp_t``, within 0.25 % of the square-root law
    ``cd * area * sign(dp) * sqrt(2 |dp| / rho)`` for ``|dp| >= 10 dp_t``; its slope at zero,
    ``cd * area * sqrt(2 / rho) / sqrt(dp_t)``, is finite.

    Examples
    --------
    >>> q = float(orifice_flow(1e-5, 5e6, cd=0.61, rho=850.0, dp_t=2e4))
    >>> abs(q / (0.61 * 1e-5 * (2 * 5e6 / 850.0) ** 0.5) - 1) < 1e-4
    True
    """
    return cd * area * ca.sqrt(2.0 / rho) * dp / (dp * dp + dp_t * dp_t) ** 0.25


def relief_flow(dp, *, cracking, gradient, width):
    """Relief (bypass) valve flow: ``gradient * smooth_ramp(dp - cracking, width)`` [m^3/s].

    Closed below the cracking pressure difference (flow ~ gradient * width^2 / (4 (cracking - dp))),
    linear in the override above it.  Static, as in the seed (6.2.2: valve dynamics neglected).

    Examples
    --------
    >>> q = float(relief_flow(9e6, cracking=1e7, gradient=1e-9, width=2e4))   # 1 MPa below cracking
    >>> abs(q / (1e-9 * 2e4 ** 2 / 4e6) - 1) < 1e-3
    True
    """
    return gradient * smooth_ramp(dp - cracking, width)


def laminar_flow(dp, conductance):
    """Laminar flow ``conductance * dp`` (piston annulus, valve null leakage) [m^3/s].

    The piston annulus conductance is ``pi D c^3 / (12 mu L)`` (the inverse of the seed's R17,
    :attr:`hasctl.Parameters.leakage_conductance`).
    """
    return conductance * dp


def density_ratio(p, *, p0, bulk_modulus):
    """``rho / rho0 = exp((p - p0) / E)`` for a constant bulk modulus."""
    return ca.exp((p - p0) / bulk_modulus)


def effort(p, *, p0, bulk_modulus):
    """Effort conjugate to the reference volume flow, ``E (1 - exp(-(p - p0)/E))`` [Pa].

    Examples
    --------
    >>> g = float(effort(10.1e6, p0=1e5, bulk_modulus=1.6e9))
    >>> abs(g - (1e7 - 1e14 / (2 * 1.6e9))) < 1e3     # p - p0 - (p - p0)^2 / (2E)
    True
    """
    return -bulk_modulus * ca.expm1(-(p - p0) / bulk_modulus)


def node_pressure_rate(p, w_net, *, volume, volume_rate=0.0, extra_compliance=0.0, p0, bulk_modulus):
    """``dp/dt`` of an oil node from its mass balance ``d(rho V)/dt = rho0 w_net`` [Pa/s].

    ``volume`` is the node's oil volume, ``volume_rate`` its geometric rate (piston: ``A dz/dt``) and
    ``extra_compliance`` a compliance in parallel whose volume moves with the pressure (the
    accumulator's gas, seed C3), so ``dp/dt = (w_net rho0/rho - dV/dt) / (V/E + C)``.

    Examples
    --------
    >>> r = float(node_pressure_rate(1e5, 1e-4, volume=1e-3, p0=1e5, bulk_modulus=1.6e9))
    >>> abs(r - 1.6e9 * 1e-4 / 1e-3) < 1e-3      # E Q / V at p = p0
    True
    """
    q = w_net / density_ratio(p, p0=p0, bulk_modulus=bulk_modulus)
    return (q - volume_rate) / (volume / bulk_modulus + extra_compliance)


def oil_energy(p, *, volume, p0, bulk_modulus):
    """Free energy stored by compressing the oil in a node, ``E V (exp(x) - 1 - x)`` [J].

    With :func:`effort` this makes ``dH/dt = g w - (p - p0) dV/dt`` exactly; it is
    ``V (p - p0)^2 / (2E)`` to first order.
    """
    x = (p - p0) / bulk_modulus
    return bulk_modulus * volume * (ca.expm1(x) - x)


def metering_edges(spool, *, p_supply, p_a, p_b, p_tank, full_area, edge_smoothing, cd, rho, dp_t,
                   null_conductance):
    """The four metering edges of the four-way spool valve: ``(w_pa, w_at, w_pb, w_bt)`` [m^3/s].

    ``spool > 0`` opens P->A and B->T, ``spool < 0`` opens P->B and A->T; each opening is
    ``full_area`` times a smooth positive part of the spool position (:func:`smooth_ramp`, width
    ``edge_smoothing``), each edge a regularised turbulent orifice (:func:`orifice_flow`) plus the
    laminar null leakage of the lapped spool (``null_conductance``).  The plant and the NMPC's reduced
    model both use this law.
    """
    open_pos = full_area * smooth_ramp(spool, edge_smoothing)
    open_neg = full_area * smooth_ramp(-spool, edge_smoothing)

    def edge(area, dp):
        return orifice_flow(area, dp, cd=cd, rho=rho, dp_t=dp_t) + laminar_flow(dp, null_conductance)

    return (edge(open_pos, p_supply - p_a), edge(open_neg, p_a - p_tank),
            edge(open_neg, p_supply - p_b), edge(open_pos, p_b - p_tank))
