"""Passive and ideal-force quarter cars against closed forms (seed 5.2, 5.3)."""

import dataclasses

import numpy as np
import pytest

from hasctl import IdealForceSuspension, PassiveSuspension
from hasctl.simulation.openloop import power_audit, simulate_open_loop


def textbook_poles(p, m_s):
    """Eigenvalues of M x'' + C x' + K x = 0 for the 2-DOF car (independent of hasctl's states)."""
    M = np.diag([m_s, p.unsprung_mass])
    K = np.array([[p.spring_stiffness, -p.spring_stiffness],
                  [-p.spring_stiffness, p.spring_stiffness + p.tyre_stiffness]])
    C = p.damping * np.array([[1.0, -1.0], [-1.0, 1.0]])
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
    return np.sort_complex(np.linalg.eigvals(A))


def test_static_deflection_is_mg_over_k(passive, params):
    op = passive.equilibrium()
    g = params.gravity
    # the passive reference carries the hydraulic car's body: sprung mass plus piston and rod
    assert params.body_mass == params.sprung_mass + params.piston_mass > params.sprung_mass
    assert op.state("spring_ext") == pytest.approx(-params.body_mass * g / params.spring_stiffness, rel=1e-13)
    assert op.state("tyre_ext") == pytest.approx(
        -(params.body_mass + params.unsprung_mass) * g / params.tyre_stiffness, rel=1e-13)
    assert op.residual < 1e-12
    assert np.allclose(op.y, 0.0, atol=1e-9)


def test_the_passive_reference_weighs_what_the_hydraulic_car_weighs(params):
    """Both cars hang the same body on the spring: their static spring forces are equal."""
    from hasctl import HydraulicSuspension
    hyd, pas = HydraulicSuspension(params).equilibrium(), PassiveSuspension(params).equilibrium()
    assert pas.state("tyre_ext") == pytest.approx(hyd.state("tyre_ext"), rel=1e-9)
    seed = PassiveSuspension(dataclasses.replace(params, piston_mass=0.0)).equilibrium()     # seed 5.2: 290 kg
    assert seed.state("spring_ext") == pytest.approx(-params.sprung_mass * params.gravity / params.spring_stiffness,
                                                     rel=1e-13)


def test_poles_match_textbook_matrices(passive, params):
    poles = np.sort_complex(np.linalg.eigvals(passive.linearize().A))
    assert np.allclose(poles, textbook_poles(params, params.body_mass), rtol=1e-12)


def test_undamped_natural_frequencies_closed_form(params):
    p = dataclasses.replace(params, damping=0.0, piston_mass=0.0)      # the seed's 290 kg body
    ms, mu, ks, kt = p.body_mass, p.unsprung_mass, p.spring_stiffness, p.tyre_stiffness
    # m_s m_u w^4 - (m_s (k_s + k_t) + m_u k_s) w^2 + k_s k_t = 0
    w2 = np.roots([ms * mu, -(ms * (ks + kt) + mu * ks), ks * kt])
    expected = np.sort(np.sqrt(w2)) / (2 * np.pi)
    poles = np.linalg.eigvals(PassiveSuspension(p).linearize().A)
    got = np.unique(np.round(np.abs(poles) / (2 * np.pi), 10))
    assert np.allclose(got, expected, rtol=1e-10)
    # REFERENCES.md: body ~ 1.17 Hz, wheel ~ 9.4 Hz
    assert expected[0] == pytest.approx(1.17, abs=0.01) and expected[1] == pytest.approx(9.4, abs=0.1)


def test_ideal_force_equilibrium_with_constant_force(params):
    plant = IdealForceSuspension(params)
    F = 3000.0
    op = plant.equilibrium(actuator_force=F)
    assert op.state("spring_ext") == pytest.approx(
        (F - params.body_mass * params.gravity) / params.spring_stiffness, rel=1e-12)
    assert op.output("susp_travel") == pytest.approx(F / params.spring_stiffness, rel=1e-12)
    assert op.output("actuator_force") == pytest.approx(F)


def test_passive_power_balance_over_bump(passive):
    t = np.linspace(0.0, 2.0, 2001)
    v = np.where((t >= 0.2) & (t < 0.45), 0.025 * 8 * np.pi * np.sin(8 * np.pi * (t - 0.2)), 0.0)
    res = simulate_open_loop(passive, t=t, u=v[:, None], audit=True, rtol=1e-10, atol=1e-12)
    audit = power_audit(res)
    assert audit["dissipated"] > 1.0           # the damper did work
    assert audit["relative"] < 1e-6


def test_equilibrium_rejects_moving_road_and_unknown_inputs(passive):
    with pytest.raises(ValueError, match="road_velocity must be 0"):
        passive.equilibrium(road_velocity=0.1)
    with pytest.raises(ValueError, match="unknown input 'valve_command'"):
        passive.equilibrium(valve_command=0.1)


def test_unilateral_tyre_never_pulls(params):
    plant = PassiveSuspension(params, tyre_contact="unilateral")
    x = plant.reference.x.copy()
    x[plant.state_index("tyre_ext")] = 0.01          # wheel above the road
    sig = np.asarray(plant.signals(x, [0.0])).ravel()
    assert sig[plant.signal_names.index("tyre_force")] == 0.0
    bil = PassiveSuspension(params, tyre_contact="bilateral")
    sig = np.asarray(bil.signals(x, [0.0])).ravel()
    assert sig[bil.signal_names.index("tyre_force")] == pytest.approx(-0.01 * params.tyre_stiffness)
    with pytest.raises(ValueError, match="tyre_contact"):
        PassiveSuspension(params, tyre_contact="glued")
