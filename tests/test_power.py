"""The power account (hasctl.model.power): it closes at every instant, over a run to the audit's 1e-6,
and its terms match closed forms where the circuit has one."""

import numpy as np
import pytest

import hasctl
from hasctl import HydraulicSuspension
from hasctl.model.elements import effort
from hasctl.model.faults import Fault
from hasctl.model.parameters import named
from hasctl.model.power import HYDRAULIC_LOSSES, HYDRAULIC_STORES
from hasctl.roads import iso8608
from hasctl.simulation.openloop import power_audit, simulate_open_loop
from hasctl.synthesis.controllers import ConstantController


def _signals(plant, x, u):
    return dict(zip(plant.signal_names, np.asarray(plant.signals(x, u)).ravel()))


def _plants():
    up = HydraulicSuspension(hasctl.parameters.upgraded())
    yield "upgraded", up
    yield "thesis", HydraulicSuspension(hasctl.parameters.thesis())
    for f in (Fault("seal-leak", 0.0), Fault("supply-leak", 0.0), Fault("pump-loss", 0.0, 0.5)):
        yield str(f), up.faulted(f)
    yield "fail-safe", up.fail_safe()


@pytest.mark.parametrize("name, plant", list(_plants()), ids=[n for n, _ in _plants()])
def test_the_account_closes_at_every_instant(name, plant):
    """pump = losses + storage rate + actuator power, at random states around the reference."""
    rng = np.random.default_rng(3)
    x0, scale = plant.reference.x, np.asarray(plant.state_scale)
    for _ in range(20):
        x = x0 + 0.05 * scale * rng.standard_normal(len(x0))
        x[4] = rng.uniform(-1, 1)
        u = [rng.uniform(-1, 1), rng.uniform(-0.5, 0.5)]
        s = _signals(plant, x, u)
        out = sum(s[k] for k in HYDRAULIC_LOSSES) + s["hydraulic_storage_rate"] + s["actuator_power"]
        assert out == pytest.approx(s["pump_power"], rel=1e-9, abs=1e-6)
        for k in HYDRAULIC_LOSSES:
            assert s[k] >= -1e-9 * max(1.0, s["pump_power"]), (k, s[k])


def test_the_storage_rate_is_the_rate_of_the_stores(hydraulic):
    """hydraulic_storage_rate = d/dt of the hydraulic stores, against a finite difference along xdot."""
    x = hydraulic.reference.x.copy()
    x[4], u = 0.4, [0.4, 0.1]
    xdot = np.asarray(hydraulic.rhs(x, u)).ravel()
    h = 1e-7
    stores = lambda z: np.asarray(hydraulic.power(z, u)[2]).ravel()  # noqa: E731
    names = hydraulic.store_names
    d = (stores(x + h * xdot) - stores(x - h * xdot)) / (2 * h)
    s = _signals(hydraulic, x, u)
    fd = sum(d[names.index(n)] for n in HYDRAULIC_STORES)
    assert s["hydraulic_storage_rate"] == pytest.approx(fd, rel=1e-5)
    assert s["accumulator_power"] == pytest.approx(d[names.index("accumulator_gas")], rel=1e-5)


@pytest.mark.parametrize("set_name", ["thesis", "upgraded"])
def test_the_account_closes_over_a_bump_with_valve_motion(set_name):
    """Integrated by CVODES: pump work = losses + actuator work + change of the hydraulic stores, to 1e-6."""
    plant = HydraulicSuspension(named(set_name))
    t = np.linspace(0.0, 1.5, 1501)
    v = np.where((t >= 0.2) & (t < 0.45), 0.025 * 8 * np.pi * np.sin(8 * np.pi * (t - 0.2)), 0.0)
    u = np.column_stack([0.5 * np.sin(2 * np.pi * 3 * t), v])
    acc = power_audit(simulate_open_loop(plant, t=t, u=u, audit=True, rtol=1e-9, atol=1e-11))["account"]
    assert acc["relative"] < 1e-6
    # every term is there: the valve throttles and the actuator works, in either direction
    assert acc["valve_work"] > 0.05 * acc["pump_work"] and abs(acc["actuator_work"]) > 1.0


def test_pump_power_is_flow_times_pressure_with_the_valve_closed(hydraulic):
    """Valve held at null on a flat road: the car stays at its equilibrium; the pump delivers its flow
    at the supply pressure (shaft power w_pump g(p_s)) and the relief dumps what null leakage does not take."""
    p, op = hydraulic.params, hydraulic.reference
    road = iso8608("C", speed=10.0, duration=1.0, seed=1)
    road = type(road)(t=road.t, height=0 * road.height, velocity=0 * road.velocity, speed=10.0, name="flat")
    res = hasctl.simulate(hydraulic, ConstantController([0.0], road.dt, ("valve_command",)), road)
    m = res.metrics
    ps = op.state("p_supply")
    g = float(effort(ps, p0=p.return_pressure, bulk_modulus=p.oil_bulk_modulus))
    assert m["pump_power_mean"] == pytest.approx(p.pump_flow * g, rel=1e-9)
    assert m["pump_power_peak"] == pytest.approx(m["pump_power_mean"], rel=1e-9)
    s = _signals(hydraulic, op.x, op.u)
    assert m["relief_flow_mean"] == pytest.approx(s["q_relief"], rel=1e-6)
    assert m["relief_flow_mean"] == pytest.approx(p.pump_flow - s["q_pa"] - s["q_pb"], rel=1e-6)
    assert m["relief_loss_mean"] + m["valve_loss_mean"] == pytest.approx(m["pump_power_mean"], rel=1e-6)
    assert m["accumulator_energy_in"] < 1e-6 and m["accumulator_energy_out"] < 1e-6


def test_a_closed_loop_run_reports_the_account(hydraulic):
    """The LQR on class C: the means add up, and the accumulator stores and returns about as much as it
    held at the start and the end (its gas energy changes by their difference)."""
    design = hasctl.registry.design("lqr", hydraulic.params)
    res = hasctl.simulate(hydraulic, design.controller, iso8608("C", speed=60 / 3.6, duration=5.0, seed=2))
    m = res.metrics
    assert m["power_balance_error"] < 1e-9
    parts = sum(m[f"{k}_mean"] for k in HYDRAULIC_LOSSES) + m["hydraulic_storage_rate_mean"] + m["actuator_power_mean"]
    assert parts == pytest.approx(m["pump_power_mean"], rel=1e-9)
    gas = res.signals["accumulator_power"]
    assert m["accumulator_energy_in"] > 0 and m["accumulator_energy_out"] > 0
    assert m["accumulator_energy_in"] - m["accumulator_energy_out"] == pytest.approx(np.sum(gas) * res.t[1], rel=1e-9)
    assert m["valve_loss_peak"] >= m["valve_loss_mean"] > 0


def test_the_passive_car_has_no_hydraulic_power(passive):
    res = hasctl.simulate(passive, None, iso8608("C", speed=60 / 3.6, duration=1.0, seed=2))
    m = res.metrics
    assert m["pump_power_mean"] == 0 and m["valve_loss_mean"] == 0 and m["power_balance_error"] == 0
