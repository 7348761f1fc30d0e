"""Faults: the run completes, degradation is reported, supply loss ends in the safe state."""

import numpy as np

import hasctl
import pytest

from hasctl import registry
from hasctl.cli import main
from hasctl.model.faults import Fault, parse_fault
from hasctl.model.parameters import named
from hasctl.model.roads import iso8608
from hasctl.simulation.closedloop import simulate
from hasctl.studies.evaluate import passive_run
from hasctl.synthesis import designs

ROAD = iso8608("C", speed=60 / 3.6, duration=5.0, seed=3)
T_FAULT = 1.0
LAST = ROAD.t >= 3.5                       # the last 1.5 s, long after the monitor trips
#: the linear MPCs solve a QP per move: their runs are in the slow set
MPC = pytest.param("mpc", marks=pytest.mark.slow)
MPC_PREVIEW = pytest.param("mpc-preview", marks=pytest.mark.slow)


@pytest.fixture(scope="module")
def passive():
    plant = registry.design("passive", named("upgraded")).build_plant()
    return simulate(plant, None, ROAD)


def _rms(x):
    return float(np.sqrt(np.mean(x ** 2)))


@pytest.mark.parametrize("spec, kind, time, severity, target", [
    ("pump-loss@2", "pump-loss", 2.0, 1.0, None), ("pump-loss@0.5:0.5", "pump-loss", 0.5, 0.5, None),
    ("supply-leak@1", "supply-leak", 1.0, 2.0, None), ("valve-stuck@3", "valve-stuck", 3.0, None, None),
    ("sensor-dropout@1:v_body", "sensor-dropout", 1.0, None, "v_body")])
def test_parse(spec, kind, time, severity, target):
    f = parse_fault(spec)
    assert (f.kind, f.time, f.severity, f.target) == (kind, time, severity, target)
    assert parse_fault(str(f)) == f


@pytest.mark.parametrize("spec, words", [
    ("pump-loss", "KIND@T"), ("pump-lost@1", "not one of"), ("pump-loss@x", "not a number"),
    ("pump-loss@-1", "non-negative"), ("pump-loss@1:2", "(0, 1]"), ("supply-leak@1:-3", "positive"),
    ("valve-stuck@1:0.5", "no argument")])
def test_bad_specs(spec, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")
                       .replace("]", r"\]")):
        parse_fault(spec)


@pytest.mark.parametrize("design", ["lqr", "lqg", "skyhook", "hinf-ls", MPC, MPC_PREVIEW])
@pytest.mark.parametrize("kind", ["pump-loss", "supply-leak"])
def test_supply_loss_ends_on_spring_and_damper(design, kind, passive):
    """Every shipped valve design's supervisor trips (a stopped pump on the pump's speed, a burst line on
    the supply pressure), centres the valve and releases the fail-safe valve, which floats the cylinder:
    over the last 1.5 s the car rides like the passive car (its spring and damper)."""
    d = registry.design(design, named("upgraded"))
    plant, ctrl = d.build_plant(), d.controller
    r = simulate(plant, ctrl, ROAD, fault=Fault(kind, T_FAULT), noise=d.sensor_noise)
    trip = r.info["tripped_at"]
    assert trip is not None and T_FAULT < trip < 3.5, trip
    if kind == "pump-loss":
        assert r.info["trip_cause"] == "pump speed low" and trip <= T_FAULT + 0.021
    else:
        assert r.info["trip_cause"] == "supply pressure low"
    assert r.info["fail_safe_at"] == pytest.approx(trip + plant.params.fail_safe_response)
    assert r.warnings[0].startswith(f"fault {kind}@1") and "the fail-safe valve open from" in r.warnings[0]
    u = r.u[:, 0]
    assert np.all(u[r.t > trip + 1e-3][:-1] == 0.0)             # the valve stays centred once tripped
    acc, acc0 = _rms(r.output("body_acc")[LAST]), _rms(passive.output("body_acc")[LAST])
    trav, trav0 = _rms(r.output("susp_travel")[LAST]), _rms(passive.output("susp_travel")[LAST])
    assert 0.8 < acc / acc0 < 1.25 and 0.8 < trav / trav0 < 1.25, (acc / acc0, trav / trav0)
    assert _rms(r.output("actuator_force")[LAST] - np.mean(r.output("actuator_force")[LAST])) < 100.0  # floats
    assert not any("stop" in w or "cavitation" in w for w in r.warnings), r.warnings


def test_without_the_bypass_the_centred_valve_locks_the_cylinder(passive):
    """The same fault with no bypass: the monitor still centres the valve, which locks the cylinder:
    stable, but far stiffer than the spring and damper (why the bypass is there)."""
    import dataclasses

    params = dataclasses.replace(named("upgraded"), bypass_area=0.0)
    w = registry.design("lqr", named("upgraded")).details           # the catalogue's weights, this car
    d = designs.lqr(params, limits=w["limits"], command_limit=w["command_limit"])
    plant, ctrl = d.build_plant(), d.controller
    r = simulate(plant, ctrl, ROAD, fault="pump-loss@1")
    assert r.info["tripped_at"] is not None
    assert _rms(r.output("body_acc")[LAST]) > 2.0 * _rms(passive.output("body_acc")[LAST])


def test_healthy_runs_unchanged_by_monitor_and_bypass():
    """Bypass closed and monitor idle in a healthy run: metrics bit-identical to the bare LQR."""
    import dataclasses

    params = named("thesis")                         # the hardware whose supply dips lowest
    d = registry.design("lqr", params)
    plant, ctrl = d.build_plant(), d.controller
    bare = d.build_plant(dataclasses.replace(params, bypass_area=0.0))
    bare_ctrl = designs.lqr(bare.params, limits=d.details["limits"], command_limit=d.details["command_limit"],
                            monitor=False).controller                  # no supply monitor
    a = simulate(plant, ctrl, ROAD)
    b = simulate(bare, bare_ctrl, ROAD)
    assert a.info["tripped_at"] is None
    assert a.metrics == b.metrics


@pytest.mark.parametrize("design", ["lqr", "lqg", "skyhook", "hinf-ls", MPC])
def test_a_stuck_spool_trips_the_supervisor_and_the_car_floats(design, passive):
    """The spool freezes at 1 s: the spool check sees it within the first commands that move away
    (window 10 ms + 5 ms to confirm + the move itself), the fail-safe valve floats the cylinder: no
    travel stop, and the last 1.5 s ride like the passive car."""
    d = registry.design(design, named("upgraded"))
    plant, ctrl = d.build_plant(), d.controller
    r = simulate(plant, ctrl, ROAD, fault="valve-stuck@1", noise=d.sensor_noise)
    assert r.info["trip_cause"] == "spool does not follow its command"
    assert T_FAULT < r.info["tripped_at"] < T_FAULT + 0.05
    assert r.warnings[0].startswith("fault valve-stuck@1 from t = 1.000 s; the supervisor tripped")
    spool = r.output("spool_pos")
    assert np.ptp(spool[ROAD.t >= 1.0 + 1e-3]) < 1e-12                 # frozen
    assert not any(w.startswith("travel stop") for w in r.warnings), r.warnings
    acc, acc0 = _rms(r.output("body_acc")[LAST]), _rms(passive.output("body_acc")[LAST])
    assert 0.8 < acc / acc0 < 1.25


def test_a_stuck_spool_without_the_supervisor_hits_the_stops():
    """What the supervisor prevents: the catalogue LQR without it drives the cylinder into its stops."""
    d = registry.design("lqr", named("upgraded"))
    bare = designs.lqr(d.params, limits=d.details["limits"], command_limit=d.details["command_limit"],
                       monitor=False)
    road = iso8608("C", speed=60 / 3.6, duration=8.0, seed=3)          # the fault study's run
    r = simulate(bare.build_plant(), bare.controller, road, fault="valve-stuck@2")
    assert "tripped_at" not in r.info
    assert any(w.startswith("travel stop hit") for w in r.warnings)


def test_valve_closed_rides_a_stuck_spool_as_it_is():
    d = registry.design("valve-closed", named("upgraded"))
    r = simulate(d.build_plant(), d.controller, ROAD, fault="valve-stuck@1")
    assert r.warnings[0] == "fault valve-stuck@1 from t = 1.000 s" and np.all(np.isfinite(r.x))


def test_sensor_dropout_freezes_the_named_measurement():
    """Without the supervisor the LQR drifts on a frozen body velocity; with it, the frozen value trips
    it 20 ms on (FROZEN_TIME) and the car rides on its spring and damper, with no more travel than the
    passive car on the same road."""
    d = registry.design("lqr", named("upgraded"))
    bare = designs.lqr(d.params, limits=d.details["limits"], command_limit=d.details["command_limit"],
                       monitor=False)
    plant, ctrl = bare.build_plant(), bare.controller
    healthy = simulate(plant, ctrl, ROAD, engine="python")
    r = simulate(plant, ctrl, ROAD, fault="sensor-dropout@1:v_body")
    assert r.info["engine"] == "python" and r.info["fault_target"] == "v_body"
    k = int(np.argmax(ROAD.t >= 1.0))
    np.testing.assert_array_equal(r.x[:k + 1], healthy.x[:k + 1])        # identical until the dropout
    assert r.metrics["susp_travel_rms"] > 1.5 * healthy.metrics["susp_travel_rms"]   # the LQR drifts without it
    s = simulate(d.build_plant(), d.controller, ROAD, fault="sensor-dropout@1:v_body")
    assert s.info["trip_cause"] == "frozen measurement" and s.info["trip_signal"] == "v_body"
    assert s.info["tripped_at"] == pytest.approx(1.0 + 0.02)
    passive = passive_run(d.params, ROAD)
    assert s.metrics["susp_travel_rms"] < passive.metrics["susp_travel_rms"] < r.metrics["susp_travel_rms"]
    with pytest.raises(ValueError, match="not measured"):
        simulate(plant, ctrl, ROAD, fault="sensor-dropout@1:body_acc")


@pytest.mark.parametrize("design", ["lqg", "skyhook", "hinf-ls", MPC])
def test_sensor_dropout_completes_for_every_design(design):
    """The design's first measurement freezes at 1 s: the run completes, finite, and says so."""
    d = registry.design(design, named("upgraded"))
    plant, ctrl = d.build_plant(), d.controller
    r = simulate(plant, ctrl, ROAD, fault="sensor-dropout@1", noise=d.sensor_noise)
    assert r.info["fault_target"] == ctrl.measurements[0]
    assert r.warnings[0].startswith("fault sensor-dropout@1")
    assert np.all(np.isfinite(r.x))


def test_fused_and_python_agree_under_a_fault():
    d = registry.design("lqr", named("upgraded"))
    plant, ctrl = d.build_plant(), d.controller
    a = simulate(plant, ctrl, ROAD, fault="supply-leak@1", engine="fused")
    b = simulate(plant, ctrl, ROAD, fault="supply-leak@1", engine="python")
    assert a.info["tripped_at"] == b.info["tripped_at"]
    scale = np.abs(a.x).max(axis=0)
    np.testing.assert_allclose(a.x / scale, b.x / scale, rtol=0, atol=1e-9)


def test_fault_rejected_on_the_passive_car():
    plant = registry.design("passive", named("thesis")).build_plant()
    with pytest.raises(ValueError, match="no hydraulics"):
        simulate(plant, None, ROAD, fault="pump-loss@1")


def test_cli_prints_degradation(capsys):
    assert main(["simulate", "--design", "lqr", "--params", "upgraded", "--duration", "3",
                 "--fault", "pump-loss@1"]) == 0
    out = capsys.readouterr().out
    assert "fault pump-loss@1:1; columns: faulted, healthy, ratio" in out


@pytest.mark.parametrize("spec", ["pump-loss@9", "nonsense", "valve-stuck@1:3"])
def test_cli_bad_fault_exit_2(spec, capsys):
    assert main(["simulate", "--design", "lqr", "--duration", "3", "--fault", spec]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--fault" in err


def test_the_new_plant_faults_change_what_they_name():
    """seal-leak multiplies the piston leakage, slow-spool the spool's time constant, gas-loss takes the
    accumulator's gas: each read off the faulted plant's own signals and rates at one state."""
    from hasctl.model.faults import parse_fault

    plant = hasctl.HydraulicSuspension(hasctl.parameters.upgraded())
    x = plant.reference.x.copy()
    x[plant.state_index("p_a")] += 1e6                       # a pressure difference across the piston
    x[plant.state_index("spool")] = 0.2
    u = np.array([0.6, 0.0])

    def sig(p, name):
        return float(np.asarray(p.signals(x, u)).ravel()[p.signal_names.index(name)])

    def rate(p, name):
        return float(np.asarray(p.rhs(x, u)).ravel()[p.state_index(name)])

    leak = plant.faulted(parse_fault("seal-leak@0"))
    assert sig(leak, "q_leak") == pytest.approx(10 * sig(plant, "q_leak"), rel=1e-12)
    slow = plant.faulted(parse_fault("slow-spool@0:4"))
    assert rate(slow, "spool") == pytest.approx(rate(plant, "spool") / 4, rel=1e-12)
    gas = plant.faulted(parse_fault("gas-loss@0:0.9"))
    x[plant.state_index("p_supply")] += 2e5
    assert abs(rate(gas, "p_supply")) > 5 * abs(rate(plant, "p_supply"))   # a stiffer supply node
    for bad in ("seal-leak@1:0.5", "slow-spool@1:1", "gas-loss@1:1", "noisy-sensor@1:0.3"):
        with pytest.raises(ValueError):
            f = parse_fault(bad)
            if f.kind == "noisy-sensor":          # a target that is zero at the operating point
                hasctl.simulate(plant, hasctl.registry.design("lqr", hasctl.parameters.upgraded()).controller,
                                hasctl.roads.bump(0.01, speed=10.0, duration=1.5), fault="noisy-sensor@1:susp_vel")


def test_a_noisy_sensor_adds_five_percent_noise_from_the_fault_on():
    from hasctl.simulation.closedloop import _Noise

    n = _Noise(np.array([0.0, 0.01]), 3, 5000, fault_noise=(0, 2000, 0.55e6))
    whole = n.full()
    parts = np.vstack([n.chunk(k, 1000) for k in range(0, 5000, 1000)])
    assert np.array_equal(whole, parts)
    assert np.all(whole[:2000, 0] == 0.0) and np.std(whole[2000:, 0]) == pytest.approx(0.55e6, rel=0.05)
    healthy = _Noise(np.array([0.0, 0.01]), 3, 5000).full()
    assert np.array_equal(healthy[:, 1], whole[:, 1])               # the healthy noise is unchanged
    d = hasctl.registry.design("lqr", hasctl.parameters.upgraded())
    res = hasctl.simulate(d.build_plant(), d.controller, hasctl.roads.iso8608("C", speed=60 / 3.6, duration=3.0, seed=1),
                          fault="noisy-sensor@2")
    assert res.info["fault_target"] == "p_supply"
    assert res.info["fault_noise_std"] == pytest.approx(0.05 * d.build_plant().reference.output("p_supply"))
    assert res.info.get("tripped_at") is None        # no false trip on the noise
