"""Element laws: orifice, relief, effort and oil energy (closed forms and properties)."""

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hasctl.model.elements import (
    effort,
    node_pressure_rate,
    oil_energy,
    orifice_flow,
    relief_flow,
    smooth_ramp,
)

CD, RHO, DPT, AREA = 0.61, 850.0, 2e4, 1.0e-5
_dp = ca.SX.sym("dp")
_Q = ca.Function("Q", [_dp], [orifice_flow(AREA, _dp, cd=CD, rho=RHO, dp_t=DPT)])
_dQ = ca.Function("dQ", [_dp], [ca.jacobian(orifice_flow(AREA, _dp, cd=CD, rho=RHO, dp_t=DPT), _dp)])
pressures = st.floats(min_value=-5e7, max_value=5e7, allow_nan=False)


def sqrt_law(dp):
    return CD * AREA * math.copysign(math.sqrt(2 * abs(dp) / RHO), dp)


@settings(max_examples=200, deadline=None)
@given(pressures)
def test_orifice_is_odd(dp):
    assert float(_Q(-dp)) == -float(_Q(dp))


@settings(max_examples=200, deadline=None)
@given(pressures, pressures)
def test_orifice_is_monotone(a, b):
    lo, hi = min(a, b), max(a, b)
    assert float(_Q(lo)) <= float(_Q(hi))
    assert float(_dQ(a)) > 0


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=10 * DPT, max_value=5e7))
def test_orifice_follows_square_root_law_above_transition(dp):
    # the ratio to the square-root law is (1 + (dp_t/dp)^2)^(-1/4) >= 1.01^(-1/4) for dp >= 10 dp_t
    assert float(_Q(dp)) == pytest.approx(sqrt_law(dp), rel=1 - 1.01 ** -0.25 + 1e-12)
    assert float(_Q(dp)) < sqrt_law(dp)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=-30 * DPT, max_value=30 * DPT))
def test_orifice_derivative_is_continuous(dp):
    h = 1e-3
    # the derivative changes by at most (max |Q''|) h; |Q''| is bounded by the smooth law
    d2max = CD * AREA * math.sqrt(2 / RHO) * 2.0 / DPT ** 1.5
    assert abs(float(_dQ(dp + h)) - float(_dQ(dp))) <= d2max * h


def test_orifice_slope_at_zero_is_finite_laminar():
    assert float(_dQ(0.0)) == pytest.approx(CD * AREA * math.sqrt(2 / RHO) / math.sqrt(DPT), rel=1e-12)


def test_smooth_ramp_limits():
    assert float(smooth_ramp(0.0, 1e-4)) == pytest.approx(0.5e-4)
    assert float(smooth_ramp(0.3, 1e-4)) == pytest.approx(0.3, abs=1e-8)
    assert float(smooth_ramp(-0.3, 1e-4)) == pytest.approx(0.0, abs=1e-8)


def test_relief_closed_below_and_linear_above_cracking():
    kw = {"cracking": 1e7, "gradient": 1e-9, "width": 2e4}
    # hyperbolic tail below cracking: gradient * width^2 / (4 (cracking - dp))
    assert float(relief_flow(0.0, **kw)) == pytest.approx(1e-9 * 4e8 / 4e7, rel=1e-6)
    # (next term of the expansion: relative w^2 / (4 x^2) = 1 % at 0.1 MPa below cracking)
    assert float(relief_flow(9.9e6, **kw)) == pytest.approx(1e-9 * 4e8 / 4e5, rel=0.011)
    # above: gradient * (override + width^2 / (4 override))
    assert float(relief_flow(1.05e7, **kw)) == pytest.approx(1e-9 * (5e5 + 4e8 / 2e6), rel=1e-6)


@settings(max_examples=100, deadline=None)
@given(st.floats(min_value=-1e5, max_value=5e7))
def test_effort_is_pressure_to_second_order(p):
    E, p0 = 1.6e9, 1e5
    x = p - p0
    g = float(effort(p, p0=p0, bulk_modulus=E))
    assert g == pytest.approx(x - x * x / (2 * E), abs=abs(x) ** 3 / (6 * E * E) * (1 + abs(x) / E) + 1e-9)


def test_oil_energy_gradient_matches_effort_and_piston_work():
    """dH = g dM - (p - p0) dV with M = rho V / rho0: the identity the power audit rests on."""
    E, p0 = 1.6e9, 1e5
    p, V = ca.SX.sym("p"), ca.SX.sym("V")
    H = oil_energy(p, volume=V, p0=p0, bulk_modulus=E)
    M = ca.exp((p - p0) / E) * V
    # express dH in (M, V) coordinates via the chain rule on (p, V)
    dH_dp, dH_dV = ca.jacobian(H, p), ca.jacobian(H, V)
    dM_dp, dM_dV = ca.jacobian(M, p), ca.jacobian(M, V)
    dH_dM_at_V = dH_dp / dM_dp
    dH_dV_at_M = dH_dV - dH_dM_at_V * dM_dV
    f = ca.Function("f", [p, V], [dH_dM_at_V - effort(p, p0=p0, bulk_modulus=E), dH_dV_at_M + (p - p0)])
    for pv, vv in ((1e5, 1e-4), (5e6, 5e-4), (2e7, 3e-4)):
        a, b = (float(v) for v in f(pv, vv))
        assert abs(a) < 1e-6 and abs(b) < 1e-6


def test_node_rate_is_textbook_at_reference_density():
    # dp/dt = E/V (Q - dV/dt)
    r = float(node_pressure_rate(1e5, 2e-4, volume=5e-4, volume_rate=1e-4, p0=1e5, bulk_modulus=1.6e9))
    assert r == pytest.approx(1.6e9 / 5e-4 * (2e-4 - 1e-4), rel=1e-14)
    # with a parallel compliance C: dp/dt = Q / (V/E + C)
    r = float(node_pressure_rate(1e5, 2e-4, volume=5e-4, extra_compliance=1e-13, p0=1e5,
                                 bulk_modulus=1.6e9))
    assert r == pytest.approx(2e-4 / (5e-4 / 1.6e9 + 1e-13), rel=1e-14)
    assert np.isfinite(r)
