"""The sampled-data closed loop: accuracy against CVODES, engines, failures, warnings, files."""

import dataclasses
import json

import numpy as np
import pytest

from hasctl.cli import main
from hasctl.errors import SimulationError
from hasctl.model.roads import bump, flat, iso8608
from hasctl.simulation.closedloop import simulate
from hasctl.studies.bench import BENCH_LIMITS, run_bench
from hasctl.synthesis import bryson_lqr
from hasctl.synthesis.controllers import ConstantController

V = 60 / 3.6
FRACTIONS = {"spool_saturation_fraction", "tyre_liftoff_fraction"}


@pytest.fixture(scope="module")
def lqr(hydraulic):
    return bryson_lqr(hydraulic, dt=1e-3, limits=BENCH_LIMITS)


#: power metrics whose mean is a small difference of large flows (the storage rate: the stored energy's change
#: over the run; the leakage and line losses, which are small; the accumulator's energies [J]): compared on the
#: scale of the pump's power (its work over the run for the energies)
POWER_BALANCED = ("hydraulic_storage_rate_mean", "leakage_loss_mean", "line_loss_mean", "actuator_power_mean",
                  "accumulator_energy_in", "accumulator_energy_out")


def assert_metrics_close(a, b, duration, rel=5e-3):
    """Continuous metrics within ``rel``; sample-count metrics within ``rel`` of the run length."""
    for k, va in a.items():
        vb = b[k]
        if isinstance(va, str):
            assert va == vb, k
        elif np.isnan(vb):
            assert np.isnan(va), k
        elif k in FRACTIONS:
            assert abs(va - vb) <= rel, (k, va, vb)
        elif k == "time_above_travel_limit":
            assert abs(va - vb) <= rel * duration, (k, va, vb)
        elif k == "power_balance_error":        # the account closes at every sample: round-off in both
            assert va < 1e-9 and vb < 1e-9, (k, va, vb)
        elif k in POWER_BALANCED:               # balance terms near zero mean: on the scale of the pump's power
            scale = b["pump_power_mean"] * (duration if k.startswith("accumulator_energy") else 1.0)
            assert abs(va - vb) <= rel * max(abs(vb), scale) + 1e-12, (k, va, vb)
        else:
            assert abs(va - vb) <= rel * abs(vb) + 1e-12, (k, va, vb, (va - vb) / vb)


CASES = [pytest.param("lqr", "iso", 10.0, marks=pytest.mark.slow), ("lqr", "bump", 3.0), ("valve-closed", "bump", 3.0),
         ("passive", "iso", 10.0)]


@pytest.mark.parametrize("design,road_kind,duration", CASES)
def test_fused_engine_within_half_a_percent_of_cvodes(request, hydraulic, passive, lqr, design, road_kind, duration):
    """Every reported metric of the fast loop against CVODES at rtol 1e-10 on the same sampled loop."""
    road = (iso8608("C", speed=V, duration=duration, seed=1) if road_kind == "iso"
            else bump(0.08, speed=30 / 3.6, length=2.0, duration=duration))
    plant, ctrl = {"lqr": (hydraulic, lqr), "passive": (passive, None),
                   "valve-closed": (hydraulic, ConstantController([0.0], 1e-3, ("valve_command",)))}[design]
    fast = simulate(plant, ctrl, road)
    ref = simulate(plant, ctrl, road, engine="reference")
    assert fast.info["engine"] == "fused" and ref.info["engine"] == "reference"
    assert_metrics_close(fast.metrics, ref.metrics, duration)


def test_python_engine_equals_fused_with_noise_and_delay(hydraulic, lqr):
    road = iso8608("C", speed=V, duration=2.0, seed=2)
    kw = {"noise": {"p_a": 2e4, "v_body": 0.01}, "delay": 2e-3, "seed": 5}
    a = simulate(hydraulic, lqr, road, engine="fused", **kw)
    b = simulate(hydraulic, lqr, road, engine="python", **kw)
    assert np.allclose(a.x, b.x, rtol=1e-9, atol=1e-9 * np.asarray(hydraulic.state_scale))
    assert np.allclose(a.u, b.u, atol=1e-12)
    c = simulate(hydraulic, lqr, road, engine="fused", **{**kw, "noise": {}})
    assert not np.allclose(a.u, c.u)                       # the noise reached the controller


def test_delay_shifts_the_measurement(hydraulic):
    from hasctl.synthesis.controllers import LinearController

    soft = LinearController.static_gain([[-20.0]], dt=1e-3, measurements=("susp_travel",),
                                        commands=("valve_command",), m0=[0.0], u0=[0.0])
    road = bump(0.05, speed=V, duration=1.0)
    a = simulate(hydraulic, soft, road)
    b = simulate(hydraulic, soft, road, delay=5e-3)
    first = lambda r: int(np.argmax(np.abs(r.u[:, 0]) > 1e-4))   # the first command the bump causes
    assert first(a) > 0 and first(b) == first(a) + 5


@pytest.mark.parametrize("design", ["lqr", "passive", "valve-closed"])
def test_no_drift_on_a_flat_road(hydraulic, passive, lqr, design):
    plant, ctrl = {"lqr": (hydraulic, lqr), "passive": (passive, None),
                   "valve-closed": (hydraulic, ConstantController([0.0], 1e-3, ("valve_command",)))}[design]
    res = simulate(plant, ctrl, flat(speed=V, duration=10.0))
    assert res.metrics["susp_travel_peak"] < 1e-6 and res.metrics["body_acc_peak"] < 1e-6
    assert res.warnings == []


def test_same_seed_same_bits(hydraulic, lqr):
    road = iso8608("C", speed=V, duration=2.0, seed=9)
    a = simulate(hydraulic, lqr, road, noise={"p_a": 1e4}, seed=3)
    b = simulate(hydraulic, lqr, road, noise={"p_a": 1e4}, seed=3)
    assert a.metrics == b.metrics and np.array_equal(a.x, b.x)


def test_impossible_state_raises_with_time_and_state(hydraulic):
    """A piston started far beyond the stroke empties chamber B: caught at the step it blows up."""
    x0 = hydraulic.reference.x.copy()
    x0[hydraulic.state_index("spring_ext")] = 0.4
    with pytest.raises(SimulationError) as exc:
        simulate(hydraulic, ConstantController([0.0], 1e-3, ("valve_command",)), flat(speed=V, duration=0.5), x0=x0)
    assert 0.0 < exc.value.time < 0.5 and np.all(np.isfinite(exc.value.state))
    assert "t = " in str(exc.value)


class NaNController:
    name, dt, measurements, commands = "nan", 1e-3, ("body_acc",), ("valve_command",)

    def reset(self):
        pass

    def step(self, t, m):
        return np.array([np.nan if t > 0.1 else 0.0])


def test_non_finite_command_raises(hydraulic):
    with pytest.raises(SimulationError, match="non-finite command") as exc:
        simulate(hydraulic, NaNController(), flat(speed=V, duration=0.5))
    assert exc.value.time == pytest.approx(0.101, abs=1.5e-3)


def test_cavitation_is_flagged(params):
    from hasctl import HydraulicSuspension

    # a 0.5 MPa supply, and no fail-safe bypass (it would open at this supply and float the cylinder)
    weak = HydraulicSuspension(dataclasses.replace(params, relief_cracking_pressure=0.5e6, bypass_area=0.0))
    res = simulate(weak, ConstantController([0.0], 1e-3, ("valve_command",)),
                   bump(0.08, speed=30 / 3.6, length=2.0, duration=2.0))
    assert res.metrics["min_chamber_pressure"] < params.vapour_pressure
    assert any(w.startswith("cavitation") for w in res.warnings)


def test_travel_stop_and_saturation_are_flagged(hydraulic):
    res = simulate(hydraulic, ConstantController([1.0], 1e-3, ("valve_command",)), flat(speed=V, duration=2.0))
    assert any("travel stop hit" in w for w in res.warnings)
    assert any("saturated" in w for w in res.warnings)
    assert res.metrics["susp_travel_peak"] < 0.5 * hydraulic.params.stroke + 0.01   # held by the stop


def test_bad_inputs_are_rejected(hydraulic, passive, lqr):
    road = flat(speed=V, duration=1.0)
    with pytest.raises(ValueError, match="give a controller"):
        simulate(hydraulic, None, road)
    with pytest.raises(ValueError, match="commands"):
        simulate(passive, lqr, road)
    with pytest.raises(ValueError, match="dt"):
        simulate(hydraulic, lqr, flat(speed=V, duration=1.0, dt=2e-3))
    with pytest.raises(ValueError, match="multiple of dt"):
        simulate(hydraulic, lqr, road, delay=1.5e-3)
    with pytest.raises(ValueError, match="does not measure"):
        simulate(hydraulic, lqr, road, noise={"wheel_acc": 1.0})
    with pytest.raises(ValueError, match="engine"):
        simulate(hydraulic, lqr, road, engine="warp")


def test_result_files(tmp_path, passive):
    res = simulate(passive, None, bump(0.05, speed=V, duration=1.0))
    files = res.save(tmp_path, stem="passive")
    assert sorted(p.rsplit(".", 1)[1] for p in files) == ["csv", "json", "npz"]
    summary = json.loads((tmp_path / "passive.json").read_text())
    assert summary["metrics"]["body_acc_peak"] == pytest.approx(res.metrics["body_acc_peak"])
    table = np.loadtxt(tmp_path / "passive.csv", delimiter=",", skiprows=1)
    assert table.shape == (len(res.t), 1 + len(res.state_names) + len(res.input_names) + len(res.output_names))
    arrays = np.load(tmp_path / "passive.npz")
    assert np.array_equal(arrays["x"], res.x)


def test_cli_simulate_json_and_out(tmp_path, capsys):
    argv = ["simulate", "--design", "passive", "--road", "bump:0.08:2", "--speed-kmh", "30", "--duration", "1",
            "--json", "--out", str(tmp_path / "run")]
    assert main(argv) == 0
    obj = json.loads(capsys.readouterr().out)
    assert set(obj["metrics"]) >= {"body_acc_rms", "body_acc_wk_rms", "body_acc_peak", "susp_travel_rms",
                                   "susp_travel_peak", "tyre_load_rms_rel", "actuator_force_rms",
                                   "hydraulic_power_mean"}
    assert (tmp_path / "run" / "passive.csv").exists()
    assert main(["designs"]) == 0
    assert "valve-closed" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["simulate", "--design", "warp"], ["simulate", "--design", "passive", "--road", "bump:x"],
    ["simulate", "--design", "passive", "--speed-kmh", "-3"], ["simulate", "--design", "passive", "--seed", "-1"],
    ["simulate", "--design", "valve-closed", "--noise", "p_a"], ["simulate", "--design", "valve-closed", "--delay", "x"],
    ["simulate"],
])
def test_cli_simulate_bad_input(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_bench_reports_compile_and_routes():
    b = run_bench(duration=1.0, repeats=1, peers=False)
    assert b["cache_hit_second_time"] and b["compile_s"] > b["cached_load_s"]
    assert {"hasctl fused", "hasctl python", "hasctl sweep (new car per run)", "hasctl batch (16 roads, 2 threads)",
            "design lqr [fused]", "design mpc [compiled]", "design nmpc [compiled]"} <= set(b["routes"])
    assert all(r["realtime_factor"] > 1.0 for r in b["routes"].values())
    assert all(r["speedup_vs_slowest_peer"] is None for r in b["routes"].values())        # no peers measured


@pytest.mark.parametrize("design", ["skyhook", "lqr", "lqg", "ideal-lqr"])
def test_every_shipped_design_within_half_a_percent_of_cvodes(design):
    """The registry's designs on the upgraded set, 8 cm bump at 30 km/h (measured: <= 0.1 %)."""
    from hasctl import registry
    from hasctl.model.parameters import upgraded

    d = registry.design(design, upgraded())
    plant, ctrl = d.build_plant(), d.controller
    road = bump(0.08, speed=30 / 3.6, length=2.0, duration=3.0)
    assert_metrics_close(simulate(plant, ctrl, road).metrics, simulate(plant, ctrl, road, engine="reference").metrics, 3.0)


def test_saturation_metric_only_for_the_valve(ideal):
    """Regression (review): the ideal-force car's newtons were counted as a saturated spool."""
    from hasctl.synthesis.controllers import LinearController

    K = LinearController.static_gain([[-2000.0]], dt=1e-3, measurements=("body_vel",), commands=("actuator_force",),
                                     m0=[0.0], u0=[0.0], lower=-np.inf, upper=np.inf)
    res = simulate(ideal, K, bump(0.05, speed=V, duration=1.0))
    assert np.isnan(res.metrics["spool_saturation_fraction"])


def test_travel_limit_defaults_to_the_nearer_stop(params):
    """Regression (review): with a heavier car the equilibrium is off the cylinder's centre."""
    from hasctl import HydraulicSuspension

    heavy = HydraulicSuspension(dataclasses.replace(params, sprung_mass=377.0))
    offset = heavy.reference.state("spring_ext") - params.cylinder_reference_extension
    res = simulate(heavy, ConstantController([0.0], 1e-3, ("valve_command",)), flat(speed=V, duration=0.1))
    assert abs(offset) > 0.04
    assert res.info["travel_limit"] == pytest.approx(0.5 * params.stroke - abs(offset), rel=1e-12)
    assert res.metrics["time_above_travel_limit"] == 0.0
