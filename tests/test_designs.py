"""Designs: registry, skyhook, LQR, LQG, the ideal-force bound, the parameter sets, the choices."""

import json
from pathlib import Path

import numpy as np
import pytest

from hasctl import registry
from hasctl.cli import main
from hasctl.model.parameters import UPGRADE, changed_fields, named, thesis, upgraded
from hasctl.simulation.metrics import spectral_rms
from hasctl.synthesis import bryson_lqr, closed_loop
from hasctl.synthesis.kalman import FILTER_NOISE, SENSORS, lqg_controller
from hasctl.synthesis.sky import flow_gain, skyhook_controller
from hasctl.synthesis.tuning import choose

LIMITS = {"body_acc": 1.0, "susp_travel": 0.04, "tyre_force_dyn": 1000.0}
NAMES = ["body_acc", "susp_travel", "tyre_force_dyn"]
V = 60 / 3.6


def test_catalogue_has_the_standard_designs():
    assert {"passive", "skyhook", "lqr", "lqg", "ideal-lqr", "valve-closed"} <= set(registry.names())
    with pytest.raises(ValueError, match="unknown design"):
        registry.get("fuzzy")


@pytest.mark.parametrize("name", ["skyhook", "lqr", "lqg", "ideal-lqr"])
@pytest.mark.parametrize("set_name", ["thesis", "upgraded"])
def test_every_design_is_stable_on_its_linear_model(name, set_name):
    d = registry.design(name, named(set_name))
    CL = closed_loop(d.build_plant(), d.controller)
    assert np.max(np.abs(CL.poles())) < 1.0


def test_upgraded_set_changes_only_the_hydraulic_hardware():
    assert set(changed_fields(upgraded())) == set(UPGRADE)
    p = upgraded()
    assert p.pump_flow == pytest.approx(2 * thesis().pump_flow)
    with pytest.raises(ValueError, match="unknown parameter set"):
        named("racing")


def test_skyhook_feedforward_matches_the_piston_flow(hydraulic, params):
    """k_v = A / K_q: with the force loop off the valve passes exactly the piston's flow (linear)."""
    K = skyhook_controller(hydraulic, dt=1e-3, c_sky=0.0, force_gain=0.0)
    kq = params.discharge_coefficient * params.valve_full_area * np.sqrt(
        (hydraulic.reference.state("p_supply") - params.return_pressure) / params.oil_density)
    assert flow_gain(hydraulic) == pytest.approx(kq, rel=1e-12)
    assert K.D[0, 1] * kq == pytest.approx(params.piston_area, rel=1e-12)


def test_lqg_approaches_lqr_with_precise_sensors(hydraulic):
    """With sensors 1e6 x better (and the filter on the full model) the estimate is nearly the state:
    the LQG becomes the LQR (the separation principle, on the full linear plant)."""
    lq = spectral_rms(closed_loop(hydraulic, bryson_lqr(hydraulic, dt=1e-3, limits=LIMITS)),
                      road_class="C", speed=V, outputs=NAMES)
    fine = {k: v * 1e-6 for k, v in FILTER_NOISE.items()}
    lg = spectral_rms(closed_loop(hydraulic, lqg_controller(hydraulic, dt=1e-3, limits=LIMITS, sensors=fine, filter_model="full")),
                      road_class="C", speed=V, outputs=NAMES)
    coarse = spectral_rms(closed_loop(hydraulic, lqg_controller(hydraulic, dt=1e-3, limits=LIMITS)),
                          road_class="C", speed=V, outputs=NAMES)
    for n in NAMES:
        assert lg[n] == pytest.approx(lq[n], rel=1e-3), n
    assert coarse["body_acc"] >= lq["body_acc"] * (1 - 1e-6)      # estimation costs performance


def test_lqg_measures_realistic_sensors(hydraulic):
    K = lqg_controller(hydraulic, dt=1e-3, limits=LIMITS)
    assert K.measurements == ("body_acc", "susp_travel", "p_a", "p_b", "spool_pos")
    assert K.info["sensor_noise"]["p_a"] == 2e4 and K.info["filter_noise"]["p_a"] == 2e5
    assert np.max(np.abs(K.info["estimator_poles"])) < 1.0
    with pytest.raises(ValueError, match="sensor"):
        lqg_controller(hydraulic, dt=1e-3, limits=LIMITS, sensors={"wheel_acc": 1.0})


def test_ideal_force_bound_beats_the_hydraulic_linear_design():
    """The same limits on the ideal actuator: the hydraulic design cannot do better (linear)."""
    data = registry.choices()
    bound = data["ideal"]["bound"]
    assert bound == choose(data["ideal"]["sweep"], travel_max=1.0, tyre_max=1.2)
    for set_name in ("thesis", "upgraded"):
        hyd = [c for c in data["sets"][set_name]["lqr_sweep"]
               if c["ratios"]["susp_travel"] <= 1.0 and c["ratios"]["tyre_force_dyn"] <= 1.2]
        assert min(c["ratios"]["body_acc"] for c in hyd) >= bound["ratios"]["body_acc"] - 0.01


def test_choices_are_consistent_with_their_sweeps():
    """Every stored choice is a point of its sweep (a refined design's, of its refined sweep around the coarse
    choice), screened from several candidates; the LQ family's are chosen on the acceptance grid, each with its
    own closed loop, on the selection's road seeds."""
    from hasctl.studies.grid import SELECTION_GRID

    data = registry.choices()
    assert data["generated_by"] == "tools/lqr_pareto.py"
    assert (Path(__file__).parents[1] / data["generated_by"]).exists()
    drop = ("nonlinear", "feasible", "screened", "selection", "margin", "grid")
    for set_name, d in data["sets"].items():
        # the catalogue's own sets carry every design's choice; a set made for one question (low-power) some
        need = set_name in ("thesis", "upgraded", "large-accumulator")
        keys = [(k, "lqr_sweep") for k in LQ_FAMILY if (need and k not in LQ_SOME_SETS) or k in d]
        keys += [("skyhook", "skyhook_sweep")] if need or "skyhook" in d else []
        keys += [("lqr-class-c", "lqr_sweep")] if "lqr-class-c" in d else []
        assert "lqr" in d, set_name
        for key, sweep_key in keys:
            sweep_key = f"{key}_refined_sweep" if f"{key}_refined_sweep" in d else sweep_key
            c = d[key]
            assert {k: v for k, v in c.items() if k not in drop} in d[sweep_key], (set_name, key)
            assert c["screened"] > 1
            if key != "lqr-class-c":
                assert c["selection"] == "grid" and c["grid"]["seed"] == SELECTION_GRID.seed, (set_name, key)
        for key in (k.removesuffix("_refined_sweep") for k in d if k.endswith("_refined_sweep")):
            # a quarter decade either side of a point of the coarse grid, in the travel and tyre-load limits
            for q in ("susp_travel", "tyre_force_dyn"):
                v = sorted({c["limits"][q] for c in d[f"{key}_refined_sweep"]})
                assert len(v) == 3 and v[1] in data["grid"][q], (set_name, key, q)
                np.testing.assert_allclose(np.diff(np.log10(v)), 0.25, atol=1e-4)


LQ_FAMILY = ("lqr", "lqg", "mpc", "mpc-preview", "nmpc", "nmpc-preview")
#: LQ-family designs whose weights are chosen for some sets only (the upgraded set's)
LQ_SOME_SETS = ("nmpc-preview",)


def _class_c_lqr(params):
    """The LQR chosen on ISO 8608 class C alone (the schedule's rough-road gain)."""
    c = registry.choices()["sets"][params.name]["lqr-class-c"]
    return registry.with_weights("lqr", params, limits=c["limits"], command_limit=c["command_limit"])


def test_with_weights_builds_the_catalogue_design_from_other_weights():
    w = registry.choices()["sets"]["upgraded"]["lqr"]
    d = registry.with_weights("lqr", upgraded(), limits=w["limits"], command_limit=w["command_limit"])
    cat = registry.design("lqr", upgraded())
    assert np.array_equal(d.controller.D, cat.controller.D) and d.summary == cat.summary
    with pytest.raises(ValueError, match="not an LQ-family design; those are lqr, lqg"):
        registry.with_weights("skyhook", upgraded(), limits=w["limits"])


def test_class_c_lqr_meets_the_iso_acceptance_on_the_nonlinear_plant():
    """The ISO comfort acceptance, ISO 8608 class C at 60 km/h (60 s, seed 2, not the selection's seed 1),
    for the LQR chosen on class C alone."""
    from hasctl.studies.evaluate import evaluate

    r = evaluate(_class_c_lqr(upgraded()), "iso-c-60").ratios
    assert r["body_acc_rms"] <= 0.80 and r["susp_travel_rms"] <= 1.0 and r["tyre_load_rms_rel"] <= 1.2


def test_large_accumulator_class_c_lqr_meets_the_iso_and_bump_acceptance():
    """The ISO and bump acceptance in full on the second parameter set (16 L accumulator), with its class C
    LQR (chosen with the bump limit): the ISO limits (60 s, seed 2) and Alleyne's 5 cm bump at <= 0.6 x
    passive without a travel stop; and the mechanism: over the bump the 1 L accumulator lets the supply
    droop by more than 1 MPa under the same kind of LQR, the 16 L one by less than 0.4 MPa."""
    from hasctl.model.parameters import large_accumulator
    from hasctl.studies.evaluate import evaluate

    big = _class_c_lqr(large_accumulator())
    iso = evaluate(big, "iso-c-60").ratios
    assert iso["body_acc_rms"] <= 0.80 and iso["susp_travel_rms"] <= 1.0 and iso["tyre_load_rms_rel"] <= 1.2
    bump = evaluate(big, "bump5")
    assert bump.ratios["body_acc_peak"] <= 0.6
    assert not any("stop" in w for w in bump.warnings)
    small = evaluate(_class_c_lqr(upgraded()), "bump5")
    assert small.ratios["body_acc_peak"] > 0.7
    droop = {k: r.result.output("p_supply")[0] - np.min(r.result.output("p_supply"))
             for k, r in (("1 L", small), ("16 L", bump))}
    assert droop["1 L"] > 1.0e6 and droop["16 L"] < 0.4e6


def test_thesis_hardware_cannot(capsys):
    """The thesis pump, valve and accumulator: the LQR is worse than passive (the valve saturates,
    the supply collapses); see tools/acceptance.py."""
    from hasctl.studies.evaluate import evaluate

    r = evaluate(registry.design("lqr", thesis()), "iso-c-60")
    assert r.ratios["body_acc_rms"] > 1.0
    assert r.metrics["spool_saturation_fraction"] > 0.02
    assert np.min(r.result.output("p_supply")) < 8e6


def test_cli_simulate_lqr_json(capsys):
    assert main(["simulate", "--design", "lqr", "--road", "iso8608:C", "--speed-kmh", "60", "--duration", "2",
                 "--seed", "1", "--json", "--params", "upgraded"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["params"] == "upgraded" and obj["metrics"]["actuator_force_rms"] > 0


def test_cli_lqg_uses_its_stated_sensor_noise(capsys):
    assert main(["simulate", "--design", "lqg", "--duration", "1", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["info"]["noise"] == SENSORS


def test_lqg_small_amplitude_matches_linear_and_cvodes():
    """Regression: a filter trusting the accelerometer to its sensor noise limit-cycled at ~5 m/s^2
    on the nonlinear plant whatever the road; designed for FILTER_NOISE it is stable and linear."""
    from hasctl.model.roads import Road, iso8608
    from hasctl.simulation.closedloop import simulate

    d = registry.design("lqg", upgraded())
    plant, K = d.build_plant(), d.controller
    road = iso8608("C", speed=V, duration=5.0, seed=2)
    small = Road(t=road.t, height=0.01 * road.height, velocity=0.01 * road.velocity, speed=road.speed)
    lin = spectral_rms(closed_loop(plant, K), road_class="C", speed=V, outputs=["body_acc"])["body_acc"]
    fast = simulate(plant, K, small).metrics["body_acc_rms"]
    assert fast == pytest.approx(0.01 * lin, rel=0.15)            # 5 s of road: statistical spread
    ref = simulate(plant, K, small, engine="reference").metrics["body_acc_rms"]
    assert fast == pytest.approx(ref, rel=5e-3)


def test_lqr_pareto_keeps_the_stored_sweep_when_it_is_the_same():
    """``tools/lqr_pareto.py --designs`` keeps a set's other choices, so they and the new ones must be points
    of one sweep: a fresh sweep that differs from the stored one only by rounding (below 1e-6) is replaced by
    the stored copy; one whose figures or candidates differ is not."""
    import copy
    import importlib.util

    spec = importlib.util.spec_from_file_location("lqr_pareto", Path(__file__).resolve().parents[1] / "tools" / "lqr_pareto.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    stored = registry.choices()["sets"]["upgraded"]["lqr_sweep"]
    fresh = copy.deepcopy(stored)
    fresh[3]["ratios"]["body_acc"] *= 1 + 1e-9
    assert tool.same_sweep(stored, fresh)
    fresh[3]["ratios"]["body_acc"] *= 1 + 1e-4
    assert not tool.same_sweep(stored, fresh)
    moved = copy.deepcopy(stored)
    moved[0]["command_limit"] *= 2
    assert not tool.same_sweep(stored, moved) and not tool.same_sweep(None, stored)
    assert not tool.same_sweep(stored[:-1], stored)
