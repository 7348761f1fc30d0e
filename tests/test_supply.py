"""The supplies (hasctl.model.supply): each one's equilibrium against its closed form, the exact
Jacobian, the power audit, and what each costs in pump power with the same LQR."""

from dataclasses import replace

import numpy as np
import pytest

import hasctl
from hasctl import HydraulicSuspension
from hasctl.model.parameters import SUPPLIES, upgraded
from hasctl.model.supply import RAMP_SMOOTHING, nominal_supply_pressure
from hasctl.roads import iso8608
from hasctl.simulation.openloop import power_audit, simulate_open_loop
from test_linear import assert_jacobian_exact


def _params(kind):
    return replace(upgraded(), supply=kind, **({"bypass_pilot_pressure": 1.0e6} if kind == "load-sensing" else {}))


@pytest.fixture(scope="module", params=SUPPLIES)
def plant(request):
    return HydraulicSuspension(_params(request.param))


def _signals(plant, x, u):
    return dict(zip(plant.signal_names, np.asarray(plant.signals(x, u)).ravel()))


def test_each_supply_holds_its_closed_form_pressure_at_rest(plant):
    """The pump delivers what the circuit takes (the valve's null leakage, the relief's weep) at the pressure
    its compensator sets: the relief's (fixed pump), the deadhead less the stroke that flow needs
    (pressure-compensated), the load signal plus the margin less that stroke (load-sensing)."""
    p, op = plant.params, plant.reference
    assert op.residual < 1e-10
    s = _signals(plant, op.x, op.u)
    taken = s["q_pa"] + s["q_pb"] + s["q_relief"]
    assert s["q_pump"] == pytest.approx(taken, rel=1e-9)
    dp = op.state("p_supply") - p.return_pressure
    stroke = taken / p.pump_flow
    tol = 2 * RAMP_SMOOTHING * p.compensator_band
    if p.supply == "fixed-pump":
        assert s["pump_stroke"] == 1.0
        # the relief passes what the valve does not, on its linear override above cracking
        over = p.relief_cracking_pressure + (p.pump_flow - s["q_pa"] - s["q_pb"]) / p.relief_flow_gradient
        assert dp == pytest.approx(over, abs=p.relief_smoothing_pressure)
    elif p.supply == "pressure-compensated":
        assert dp == pytest.approx(p.compensator_pressure - p.compensator_band * stroke, abs=tol)
    else:
        # equal ports at rest: the shuttle's smooth max reads half its width above them
        load = op.state("p_port_a") + 0.5 * p.orifice_transition_pressure
        assert op.state("p_port_a") == pytest.approx(op.state("p_port_b"), rel=1e-9)
        assert op.state("p_supply") == pytest.approx(load + p.load_sensing_margin - p.compensator_band * stroke,
                                                     abs=tol)
    # the chambers at half the supply (two equal null-leakage paths)
    assert op.state("p_a") - p.return_pressure == pytest.approx(0.5 * dp, rel=1e-3)
    assert dp > 0.9 * nominal_supply_pressure(p)


@pytest.mark.parametrize("cmd", [0.0, 0.3])
def test_each_supply_linearises_exactly(plant, cmd):
    G = assert_jacobian_exact(plant, plant.equilibrium(valve_command=cmd))
    assert np.max(np.linalg.eigvals(G.A).real) < 0


def test_each_supply_closes_the_power_audit(plant):
    """Over Alleyne's bump with the valve moving: the bond graph's audit and the hydraulic account, to 1e-6."""
    t = np.linspace(0.0, 1.5, 1501)
    v = np.where((t >= 0.2) & (t < 0.45), 0.025 * 8 * np.pi * np.sin(8 * np.pi * (t - 0.2)), 0.0)
    u = np.column_stack([0.5 * np.sin(2 * np.pi * 3 * t), v])
    audit = power_audit(simulate_open_loop(plant, t=t, u=u, audit=True, rtol=1e-9, atol=1e-11))
    assert audit["relative"] < 1e-6 and audit["account"]["relative"] < 1e-6
    # the pump works against what the valve takes, not against the relief, unless it is the fixed pump
    acc = audit["account"]
    if plant.params.supply == "fixed-pump":
        assert acc["relief_work"] > 0.3 * acc["pump_work"]
    else:
        assert acc["relief_work"] < 1e-3 * acc["pump_work"]


def test_a_supply_is_part_of_the_model():
    """Cars that differ in their supply are different models (one compiled step would serve the wrong equations)."""
    from hasctl.model.parametric import model_key

    keys = {model_key(HydraulicSuspension(_params(k))) for k in SUPPLIES}
    assert len(keys) == len(SUPPLIES)


def test_an_unknown_supply_is_refused():
    with pytest.raises(ValueError, match="Parameters.supply: 'electric' is not one of fixed-pump"):
        replace(upgraded(), supply="electric")
    with pytest.raises(ValueError, match="compensator_pressure"):
        replace(upgraded(), supply="pressure-compensated", compensator_pressure=12e6)


def test_variable_supplies_cost_a_fraction_of_the_fixed_pump():
    """The same LQR weights on class C: the pressure-compensated pump draws less than half the fixed pump's
    shaft power (it no longer dumps over the relief), and the load-sensing one less again (it no longer
    throttles the whole supply pressure); every supply's account closes."""
    road = iso8608("C", speed=60 / 3.6, duration=5.0, seed=2)
    w = {"limits": {"body_acc": 1.0, "susp_travel": 0.01, "tyre_force_dyn": 3162.278}, "command_limit": 10.0}
    power = {}
    for kind in SUPPLIES:
        p = _params(kind)
        d = hasctl.registry.with_weights("lqr", p, dt=1e-3, **w)
        m = hasctl.simulate(HydraulicSuspension(p), d.controller, road).metrics
        assert m["power_balance_error"] < 1e-9
        power[kind] = m
    fixed = power["fixed-pump"]["pump_power_mean"]
    assert power["pressure-compensated"]["pump_power_mean"] < 0.5 * fixed
    assert power["load-sensing"]["pump_power_mean"] < 0.5 * power["pressure-compensated"]["pump_power_mean"]
    assert power["pressure-compensated"]["relief_loss_mean"] < 1e-3 * fixed


def test_the_mpc_can_carry_a_flow_term():
    """Power as a design objective in the MPC: a Bryson weight on the suspension velocity is one on the piston's
    flow A v_rel, which a pressure-compensated pump delivers at its pressure: it draws less pump power."""
    p = _params("pressure-compensated")
    road = iso8608("C", speed=60 / 3.6, duration=3.0, seed=2)
    w = {"body_acc": 1.0, "susp_travel": 0.01, "tyre_force_dyn": 3162.278}
    free, held = (hasctl.evaluate(hasctl.synthesis.mpc(p, limits={**w, **extra}, command_limit=10.0), road)
                  for extra in ({}, {"susp_vel": 0.1}))
    assert held.metrics["pump_power_mean"] < 0.7 * free.metrics["pump_power_mean"]
    assert held.ratios["body_acc_rms"] > free.ratios["body_acc_rms"]
