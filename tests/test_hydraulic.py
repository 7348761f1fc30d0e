"""The hydraulic plant: equilibrium, signs, plumbing, drift and power balance."""

import dataclasses

import numpy as np
import pytest

from hasctl import HydraulicSuspension
from hasctl.model.elements import orifice_flow, relief_flow
from hasctl.simulation.openloop import power_audit, simulate_open_loop


def sig(plant, x, u, name):
    return float(np.asarray(plant.signals(x, u)).ravel()[plant.signal_names.index(name)])


def test_names_follow_the_contract(hydraulic):
    assert hydraulic.input_names == ("valve_command", "road_velocity")
    for name in ("body_acc", "susp_travel", "tyre_force_dyn", "actuator_force", "p_supply", "p_a", "p_b"):
        assert name in hydraulic.output_names
    G = hydraulic.linearize(hydraulic.equilibrium())
    assert tuple(G.state_labels) == hydraulic.state_names
    assert tuple(G.input_labels) == hydraulic.input_names
    assert tuple(G.output_labels) == hydraulic.output_names


@pytest.mark.parametrize("scale", [0.7, 1.0, 1.3])
def test_equilibrium_is_true_for_loads(params, scale):
    """Residual at round-off; the spring carries the car (balanced chambers at null)."""
    p = dataclasses.replace(params, sprung_mass=params.sprung_mass * scale)
    plant = HydraulicSuspension(p)
    op = plant.equilibrium()
    assert op.residual < 1e-12
    mb = p.sprung_mass + p.piston_mass
    assert op.state("spring_ext") == pytest.approx(-mb * p.gravity / p.spring_stiffness, rel=1e-10)
    assert op.state("tyre_ext") == pytest.approx(-(mb + p.unsprung_mass) * p.gravity / p.tyre_stiffness,
                                                 rel=1e-10)
    assert op.state("p_a") == pytest.approx(op.state("p_b"), rel=1e-12)
    assert np.abs(np.asarray(plant.rhs(op.x, op.u))).max() < 1e-3   # |xdot| in SI (Pa/s at most)


def test_supply_balance_closed_form(hydraulic, params):
    """At null: pump flow = relief flow + two identical P->A->T paths; chambers at mid pressure."""
    p = params
    op = hydraulic.reference
    ps, pa = op.state("p_supply"), op.state("p_a")
    assert pa - p.return_pressure == pytest.approx(0.5 * (ps - p.return_pressure), rel=1e-12)
    area = p.valve_full_area * 0.5 * p.spool_edge_smoothing          # smooth_ramp(0, e) = e / 2
    edge = float(orifice_flow(area, ps - pa, cd=p.discharge_coefficient, rho=p.oil_density,
                              dp_t=p.orifice_transition_pressure)) + p.null_leakage_conductance * (ps - pa)
    relief = float(relief_flow(ps - p.return_pressure, cracking=p.relief_cracking_pressure,
                               gradient=p.relief_flow_gradient, width=p.relief_smoothing_pressure))
    assert p.pump_flow == pytest.approx(relief + 2 * edge, rel=1e-10)
    assert p.relief_cracking_pressure < ps - p.return_pressure < p.relief_cracking_pressure + 0.6e6


def test_no_drift_from_equilibrium(hydraulic):
    t = np.linspace(0.0, 10.0, 1001)
    res = simulate_open_loop(hydraulic, t=t, u=np.zeros((len(t), 2)))
    for name in ("spring_ext", "tyre_ext"):
        assert np.max(np.abs(res.state(name) - hydraulic.reference.state(name))) < 1e-6


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_positive_command_extends(hydraulic, sign):
    """valve_command > 0 opens P->A and B->T: the cylinder extends, pushing the body up.

    With only the spring and damper to push against, the valve sets a velocity (flow / area) and the
    chamber pressures part by what that motion needs.
    """
    t = np.linspace(0.0, 0.05, 51)
    u = np.column_stack([np.full(len(t), 0.2 * sign), np.zeros(len(t))])
    res = simulate_open_loop(hydraulic, t=t, u=u)
    assert sign * res.output("spool_pos")[-1] > 0.199
    assert np.all(sign * (res.output("p_a") - res.output("p_b"))[1:] > 0)
    assert np.all(sign * res.output("actuator_force")[1:] > 0)
    assert sign * res.output("susp_vel")[-1] > 0.03
    assert sign * res.output("susp_travel")[-1] > 1e-3
    assert sign * res.output("body_acc")[1] > 0


def test_compression_raises_chamber_a_pressure(hydraulic):
    """The seed's A (-v34 - v33) sign error, fixed: compressing the cylinder shrinks chamber A."""
    x0 = hydraulic.reference.x.copy()
    x0[hydraulic.state_index("v_body")] = -0.1
    t = np.linspace(0.0, 2e-3, 21)
    res = simulate_open_loop(hydraulic, t=t, u=np.zeros((len(t), 2)), x0=x0)
    assert res.output("p_a")[5] > hydraulic.reference.state("p_a") + 1e5
    assert res.output("p_b")[5] < hydraulic.reference.state("p_b") - 1e5
    assert res.output("actuator_force")[5] > 0.0        # the oil pushes back


def test_spool_offset_equilibrium_conserves_flow(hydraulic, params):
    """A held spool offset: P->A flow = piston leakage = B->T flow, and the body rises."""
    op = hydraulic.equilibrium(valve_command=0.02)
    assert op.residual < 1e-12
    q = {k: sig(hydraulic, op.x, op.u, k) for k in ("q_pa", "q_at", "q_leak", "q_bt", "q_pb")}
    assert q["q_pa"] - q["q_at"] == pytest.approx(q["q_leak"], rel=1e-9)
    assert q["q_bt"] - q["q_pb"] == pytest.approx(q["q_leak"], rel=1e-9)
    assert op.output("actuator_force") > 0 and op.output("susp_travel") > 0
    # the spring carries what the cylinder adds: F = k_s * travel (body equilibrium)
    assert op.output("actuator_force") == pytest.approx(params.spring_stiffness * op.output("susp_travel"),
                                                        rel=1e-9)


def test_command_is_clipped_to_spool_stroke(hydraulic):
    x = hydraulic.reference.x
    a = np.asarray(hydraulic.rhs(x, [5.0, 0.0])).ravel()
    b = np.asarray(hydraulic.rhs(x, [1.0, 0.0])).ravel()
    assert np.array_equal(a, b)


def test_power_balance_over_bump_with_valve_motion(hydraulic):
    """Sources - dissipation = change of stored energy, to 1e-6, over Alleyne's 5 cm bump."""
    t = np.linspace(0.0, 1.5, 1501)
    v = np.where((t >= 0.2) & (t < 0.45), 0.025 * 8 * np.pi * np.sin(8 * np.pi * (t - 0.2)), 0.0)
    u = np.column_stack([0.3 * np.sin(2 * np.pi * 3 * t), v])
    res = simulate_open_loop(hydraulic, t=t, u=u, audit=True, rtol=1e-9, atol=1e-11)
    audit = power_audit(res)
    assert audit["relative"] < 1e-6
    # not dominated by pump -> relief alone: the imbalance is small against the mechanical work too
    stores = res.work["stores"]
    mech = sum(np.ptp(stores[k]) for k in ("kinetic_body", "kinetic_wheel", "spring", "tyre"))
    assert abs(audit["imbalance"]) < 1e-4 * mech
