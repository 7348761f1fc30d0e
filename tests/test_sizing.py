"""Hardware sizing (hasctl.studies.sizing, ``hasctl size``): consistent cars, the fronts, the choice, a
resumable run, and the CLI's refusals."""

import csv
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import hasctl
from hasctl import HydraulicSuspension
from hasctl.cli import main
from hasctl.model.parameters import upgraded
from hasctl.model.supply import nominal_supply_pressure
from hasctl import size
from hasctl.studies.sizing import (GAS_EXPONENT, PILOT_FRACTION, RELIEF_OVER_COMPENSATOR, SizeSpec, best, parse_ranges,
                                   pareto, resize)


def _stiffness(p):
    a = p.piston_area
    return p.oil_bulk_modulus * a * a * (1 / p.chamber_volume_a + 1 / p.chamber_volume_b)


def test_a_larger_bore_keeps_the_dead_length():
    """Chamber volumes scale with the area, so the hydraulic stiffness E A^2 (1/V_a + 1/V_b) scales with it too,
    and the car's static equilibrium is the same."""
    base = upgraded()
    big = resize(base, piston_diameter=1.3 * base.piston_diameter)
    r = 1.3 ** 2
    assert big.chamber_volume_a == pytest.approx(r * base.chamber_volume_a, rel=1e-12)
    assert _stiffness(big) == pytest.approx(r * _stiffness(base), rel=1e-12)
    a, b = HydraulicSuspension(base).reference, HydraulicSuspension(big).reference
    assert b.residual < 1e-10
    assert b.state("spring_ext") == pytest.approx(a.state("spring_ext"), rel=1e-9)


@pytest.mark.parametrize("supply", ["fixed-pump", "pressure-compensated", "load-sensing"])
def test_the_supply_pressure_moves_what_follows_it(supply):
    base = replace(upgraded(), supply=supply, bypass_pilot_pressure=0.7e6)
    p = resize(base, supply_pressure=6e6)
    assert nominal_supply_pressure(p) == pytest.approx(6e6 if supply != "load-sensing" else base.load_sensing_margin)
    if supply == "fixed-pump":
        assert p.relief_cracking_pressure == 6e6
    else:
        assert p.compensator_pressure == 6e6 and p.relief_cracking_pressure == pytest.approx(RELIEF_OVER_COMPENSATOR * 6e6)
    assert p.accumulator_bulk_modulus == pytest.approx(GAS_EXPONENT * 6e6)
    assert p.bypass_pilot_pressure == pytest.approx(PILOT_FRACTION * nominal_supply_pressure(p))
    op = HydraulicSuspension(p).reference
    assert op.residual < 1e-9
    # the bypass stays shut at rest: the supply is above its pilot plus the 0.5 MPa ramp
    assert op.state("p_supply") - p.return_pressure > p.bypass_pilot_pressure + 0.5e6


def test_the_pump_keeps_its_relief_override():
    base = upgraded()
    p = resize(base, pump_displacement=0.5 * base.pump_displacement)
    assert p.pump_flow / p.relief_flow_gradient == pytest.approx(base.pump_flow / base.relief_flow_gradient)


def test_bad_hardware_is_refused():
    with pytest.raises(ValueError, match="unknown hardware variable 'bore'"):
        resize(upgraded(), bore=0.05)
    with pytest.raises(ValueError, match="not LO:HI"):
        parse_ranges(["piston_diameter=0.06:0.04"])
    with pytest.raises(ValueError, match="not a hardware variable"):
        parse_ranges(["sprung_mass=200:300"])
    with pytest.raises(ValueError, match="is not a valid car"):
        SizeSpec(supply="load-sensing", vary={"load_sensing_margin": [2e6, 12e6]})   # above the compensator
    with pytest.raises(ValueError, match="has no weight selection"):
        SizeSpec(design="skyhook", vary={"piston_diameter": [0.04]})
    assert parse_ranges(["supply_pressure=4e6:16e6"], points=3)["supply_pressure"] == pytest.approx([4e6, 8e6, 16e6])


def test_the_front_and_the_choice():
    """The front holds the rows nothing beats on both axes, among those meeting the limits (all, when none
    does); the choice is the smallest objective among those meeting them."""
    rows = [{"case": str(i), "pump_power_mean": str(pw), "body_acc_rms": str(acc), "meets": str(ok), "error": "",
             "accumulator_volume": "0.001"}
            for i, (pw, acc, ok) in enumerate([(1, 0.9, True), (2, 0.8, True), (3, 0.85, True), (4, 0.7, False),
                                               (5, 0.75, True)])]
    assert [r["case"] for r in pareto(rows, "pump_power_mean")] == ["0", "1", "4"]
    assert [r["case"] for r in pareto(rows, "pump_power_mean", feasible=False)] == ["0", "1", "3"]
    none = [dict(r, meets="False") for r in rows]
    assert [r["case"] for r in pareto(none, "pump_power_mean")] == ["0", "1", "3"]
    spec = SizeSpec(vary={"piston_diameter": [0.05]}, objective="pump-power")
    assert best(rows, spec)["case"] == "0" and best(none, spec) is None
    assert best(rows, SizeSpec(vary={"piston_diameter": [0.05]}, objective="comfort"))["case"] == "4"


#: a small grid of Bryson weights around the catalogue's choices, so that the tests' selections are quick
SMALL = {"susp_travel": (0.01, 0.0316, 0.1), "tyre_force_dyn": (1000.0, 3162.278, 10000.0), "command": (1.0, 10.0)}


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("size")
    res = size("lqr", vary={"piston_diameter": [0.04, 0.0517]}, supply="pressure-compensated",
               limits="iso-comfort", screen=2, out=out, workers=1, weights_grid=SMALL)
    return out, res


def test_a_sizing_run_rechooses_the_controller_and_measures_power(small_run):
    out, res = small_run
    rows = res["rows"]
    assert len(rows) == 2 and res["ran"] == 2 and not any(r["error"] for r in rows)
    for r in rows:
        w = json.loads(r["weights"])
        assert set(w) == {"limits", "command_limit", "feasible"}
        assert float(r["pump_power_mean"]) > float(r["valve_loss_mean"]) > 0
        assert float(r["piston_area"]) == pytest.approx(np.pi * float(r["piston_diameter"]) ** 2 / 4)
        assert (r["meets"] == "True") == (float(r["body_acc_rms"]) <= 0.8 and float(r["susp_travel_rms"]) <= 1.0
                                          and float(r["tyre_load_rms_rel"]) <= 1.2)
    # the same weights re-evaluated give the row's power: the row is the design's own run
    r = rows[0]
    w = json.loads(r["weights"])
    p = resize(replace(upgraded(), supply="pressure-compensated"), piston_diameter=float(r["piston_diameter"]))
    d = hasctl.registry.with_weights("lqr", p, limits=w["limits"], command_limit=w["command_limit"])
    ev = hasctl.evaluate(d, "iso-c-60")
    assert ev.metrics["pump_power_mean"] == pytest.approx(float(r["pump_power_mean"]), rel=1e-9)
    assert (out / "size.html").read_text().count("<tr") == 3


def test_a_sizing_run_resumes_and_refuses_another_spec(small_run):
    out, _ = small_run
    again = size("lqr", vary={"piston_diameter": [0.04, 0.0517]}, supply="pressure-compensated",
                 limits="iso-comfort", screen=2, out=out, workers=1, resume=True, report=False, weights_grid=SMALL)
    assert again["ran"] == 0 and again["skipped"] == 2
    with pytest.raises(ValueError, match="another spec"):
        size("lqr", vary={"piston_diameter": [0.04, 0.0517]}, supply="pressure-compensated",
             limits="iso-comfort", screen=3, out=out, workers=1, resume=True, weights_grid=SMALL)
    with open(out / "results.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == 2


@pytest.mark.parametrize("args, text", [
    (["--vary", "bore=1:2"], "'bore' is not a hardware variable"),
    ([], "give at least one --vary"),
    (["--vary", "piston_diameter=0.04", "--objective", "cost"], "objective 'cost' is not one of"),
    (["--vary", "piston_diameter=0.04", "--supply", "steam"], "supply 'steam' is not one of"),
    (["--vary", "piston_diameter=0.04", "--design", "skyhook"], "has no weight selection"),
])
def test_the_cli_refuses_bad_input(args, text, capsys, tmp_path):
    assert main(["size", "--out", str(tmp_path / "x"), *args]) == 2
    err = capsys.readouterr().err
    assert text in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_the_selection_can_limit_the_pump_power():
    """Power as a design objective: on the pressure-compensated car (whose pump power follows the design),
    a power limit below the free choice's power picks weights that draw at most that, at a comfort cost (the
    top candidates' power differs by about 20 %: a limit at 0.9 of the free choice's is one they can meet)."""
    from hasctl import PassiveSuspension
    from hasctl.studies.selection import select
    from hasctl.synthesis.tuning import sweep

    p = replace(upgraded(), supply="pressure-compensated")
    plant, passive = HydraulicSuspension(p), PassiveSuspension(p)
    linear = sweep(plant, passive, dt=1e-3, grid=SMALL)
    build = lambda c: hasctl.registry.with_weights("lqr", p, limits=c["limits"], command_limit=c["command_limit"])  # noqa: E731
    free = select(linear, build, plant, passive, screen=12, duration=5.0)
    limit = 0.9 * free["nonlinear"]["pump_power_mean"]
    held = select(linear, build, plant, passive, screen=12, duration=5.0, power_limit=limit)
    assert held["feasible"] and held["nonlinear"]["pump_power_mean"] <= limit
    assert held["nonlinear"]["body_acc"] >= free["nonlinear"]["body_acc"]
    with pytest.raises(ValueError, match="power_limit"):
        select(linear, build, plant, passive, screen=1, power_limit=-1.0)


def test_the_low_power_set_is_the_studys_choice():
    """``low-power`` is the pressure-compensated run's smallest candidate in hasctl/data/sizing.json
    (tools/size_study.py), which meets iso-comfort in a clean run at under half the upgraded car's pump power;
    every stored row that cavitated is marked as missing the limits."""
    from hasctl.model.parameters import LOW_POWER, low_power

    data = json.loads((Path(hasctl.__file__).parent / "data" / "sizing.json").read_text())
    run = data["runs"]["pressure-compensated"]
    best_row = next(r for r in run["rows"] if r["case"] == run["best"])
    assert LOW_POWER[0] == {"piston_diameter": float(best_row["piston_diameter"]),
                            "supply_pressure": float(best_row["supply_pressure"])}
    assert best_row["meets"] == "True" and best_row["supply_pressure"] and "cavitation" not in best_row["warnings"]
    p = low_power()
    assert p == replace(resize(replace(upgraded(), supply="pressure-compensated"), **LOW_POWER[0]), name="low-power")
    for r in (row for rn in data["runs"].values() for row in rn["rows"]):
        if "cavitation" in r["warnings"]:
            assert r["meets"] == "False" and "cavitation" in r["failures"]
    today = hasctl.evaluate(hasctl.registry.design("lqr", upgraded()), "iso-c-60").metrics["pump_power_mean"]
    assert float(best_row["pump_power_mean"]) < 0.5 * today
