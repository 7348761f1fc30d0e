"""The public API a design script uses: designs as values through evaluate, acceptance, report, sweep, export.

A controller class written here (a groundhook damper through the valve) goes through every stage a
catalogue design does.
"""

import dataclasses
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hasctl
from hasctl.registry import WeightsMissing

ROOT = Path(__file__).resolve().parents[1]
LIMITS = {"body_acc": 1.0, "susp_travel": 0.025, "tyre_force_dyn": 2500.0}


class Groundhook:
    """Valve command proportional to minus the wheel velocity (Valasek's groundhook, through the valve)."""

    measurements = ("v_wheel",)
    commands = ("valve_command",)

    def __init__(self, gain: float, *, dt: float = 1e-3, name: str = "groundhook"):
        self.gain, self.dt, self.name = gain, dt, name
        self.calls = 0

    def reset(self):
        self.calls = 0

    def step(self, t, m):
        self.calls += 1
        return np.clip([-self.gain * m[0]], -1.0, 1.0)


@pytest.fixture(scope="module")
def params():
    return hasctl.parameters.upgraded()


@pytest.fixture(scope="module")
def mine(params):
    return hasctl.synthesis.lqr(params, limits=LIMITS, name="my-lqr")


@pytest.fixture(scope="module")
def gh(params):
    return hasctl.Design.custom("groundhook", Groundhook(0.3), params=params, summary="groundhook through the valve")


@pytest.fixture(scope="module")
def road():
    return hasctl.roads.iso8608("C", speed=60 / 3.6, duration=3.0, seed=3)


def test_my_weights_give_the_catalogue_procedure(params, mine):
    cat = hasctl.registry.design("lqr", params)
    w = hasctl.registry.choices()["sets"]["upgraded"]["lqr"]
    same = hasctl.synthesis.lqr(params, limits=w["limits"], command_limit=w["command_limit"], name="copy")
    np.testing.assert_array_equal(same.controller.D, cat.controller.D)      # same procedure, same gain
    assert not np.allclose(mine.controller.D, cat.controller.D)            # other weights, other gain
    assert mine.name == "my-lqr" and mine.is_lti and mine.params is params
    assert isinstance(mine.linear_equivalent, hasctl.synthesis.controllers.LinearController) is False
    assert mine.linear_equivalent.dt == 1e-3 and mine.controller.supervision is not None   # supervisor added


def test_evaluate_ratios_are_to_the_passive_car_on_the_same_car_and_road(params, mine, road):
    ev = hasctl.evaluate(mine, road)
    pas = hasctl.simulate(hasctl.PassiveSuspension(params), None, road)
    assert ev.passive["body_acc_rms"] == pytest.approx(pas.metrics["body_acc_rms"], rel=1e-12)
    for k, r in ev.ratios.items():
        assert r == pytest.approx(ev.metrics[k] / ev.passive[k], rel=1e-12)
    assert 0.5 < ev.ratios["body_acc_rms"] < 0.95                 # the LQR rides better than passive here
    assert ev.warnings == list(ev.result.warnings)
    s = ev.summary()
    json.dumps(s)
    assert s["design"] == "my-lqr" and s["params"] == "upgraded"


def test_evaluate_on_a_perturbed_car_compares_with_the_same_perturbed_passive_car(params, mine, road):
    heavy = dataclasses.replace(params, sprung_mass=params.sprung_mass * 1.3)
    ev = hasctl.evaluate(mine, road, params=heavy)
    pas = hasctl.simulate(hasctl.PassiveSuspension(heavy), None, road)
    assert ev.passive["body_acc_rms"] == pytest.approx(pas.metrics["body_acc_rms"], rel=1e-12)
    assert ev.params is heavy and ev.design is mine


def test_custom_controller_runs_through_evaluate(gh, road):
    ev = hasctl.evaluate(gh, road)
    assert gh.controller.calls == len(road.t) - 1          # stepped once per sample, in the Python loop
    assert ev.result.info["engine"] == "python"
    assert all(np.isfinite(v) for v in ev.ratios.values())
    assert ev.ratios["susp_travel_rms"] != pytest.approx(1.0, abs=1e-3)    # it does act on the car


def test_acceptance_checks_an_evaluation(params, gh, road):
    c = hasctl.registry.choices()["sets"][params.name]["lqr-class-c"]          # the LQR tuned on class C alone
    tuned = hasctl.registry.with_weights("lqr", params, limits=c["limits"], command_limit=c["command_limit"])
    v = hasctl.ACCEPTANCE["iso-comfort"].check(hasctl.evaluate(tuned, road))
    assert isinstance(v, hasctl.Verdict) and v.passed and not v.failures
    bad = hasctl.ACCEPTANCE["iso-comfort"].check(hasctl.evaluate(gh, road))
    assert not bad.passed and any("body_acc_rms" in f for f in bad.failures)
    with pytest.raises(ValueError, match="unknown acceptance criterion"):
        hasctl.studies.acceptance.criteria("iso-comfort,nope")


def test_acceptance_bounds_are_the_projects(params):
    lim = {(a, lim.metric): lim.bound for a, acc in hasctl.ACCEPTANCE.items() for lim in acc.limits}
    assert lim[("iso-comfort", "body_acc_rms")] == 0.80 and lim[("iso-comfort", "susp_travel_rms")] == 1.0
    assert lim[("iso-comfort", "tyre_load_rms_rel")] == 1.2 and lim[("bump", "body_acc_peak")] == 0.6
    assert lim[("hinf-ls", "body_acc_rms")] == 0.85 and lim[("preview", "body_acc_rms")] == 0.6


def test_catalogue_refuses_weights_chosen_for_another_car(params):
    with pytest.raises(WeightsMissing, match="no lqr weights for the parameter set 'x'"):
        hasctl.registry.design("lqr", dataclasses.replace(params, name="x"))
    with pytest.raises(WeightsMissing, match="fields differ"):
        hasctl.registry.design("lqr", dataclasses.replace(params, sprung_mass=300.0))
    with pytest.raises(WeightsMissing):
        hasctl.registry.design("hinf-ls", hasctl.parameters.thesis())
    assert hasctl.registry.design("passive", dataclasses.replace(params, name="x")).controller is None


def test_has_weights_answers_without_building(params):
    assert hasctl.registry.has_weights("lqr", params) and hasctl.registry.has_weights("mpc-preview", params)
    assert not hasctl.registry.has_weights("hinf-ls", hasctl.parameters.thesis())
    assert hasctl.registry.has_weights("lqr-scheduled", params)
    assert not hasctl.registry.has_weights("lqr-scheduled", hasctl.parameters.thesis())    # scheduled on upgraded sets only
    assert not hasctl.registry.has_weights("lqr", dataclasses.replace(params, sprung_mass=300.0))
    assert hasctl.registry.has_weights("passive", dataclasses.replace(params, name="x"))   # needs no weights
    assert {e.weights for e in hasctl.registry.CATALOGUE.values()} == {None, "lqr", "lqg", "mpc", "mpc-preview", "nmpc",
                                                                     "nmpc-preview", "nmpc-scheduled", "lqr-scheduled", "skyhook",
                                                                     "hinf"}


def test_export_refuses_a_non_lti_design_in_one_line(gh, mine, tmp_path):
    with pytest.raises(ValueError) as exc:
        hasctl.export(gh, out=tmp_path / "gh")
    msg = str(exc.value)
    assert "\n" not in msg and "groundhook" in msg and "LTI" in msg
    assert not (tmp_path / "gh").exists()
    paths = hasctl.export(mine, out=tmp_path / "mine")
    assert [Path(p).name for p in paths] == ["my_lqr.h", "my_lqr.c", "harness.c"]


def test_design_values_are_checked():
    p = hasctl.parameters.thesis()
    with pytest.raises(ValueError, match="lacks name, dt, measurements, commands, reset, step"):
        hasctl.Design.custom("x", object(), params=p)
    with pytest.raises(ValueError, match="plant 'car' is not one of"):
        hasctl.Design(name="x", controller=None, params=p, plant="car")
    with pytest.raises(ValueError, match="distinct name"):
        hasctl.registry.resolve(["passive", "passive"], p)


@pytest.mark.slow
def test_report_draws_what_each_design_carries(params, mine, gh, tmp_path):
    files = hasctl.report([mine, gh, "lqr"], params=params, out=tmp_path, workers=2, progress=False, faults=False,
                          identification=False)
    names = sorted(Path(f).name for f in files)
    assert names == ["groundhook.html", "index.html", "lqr.html", "my-lqr.html"]
    index = (tmp_path / "index.html").read_text()
    for n in ("my-lqr", "groundhook", "lqr"):
        assert f'href="{n}.html"' in index
    ghp, mp, lp = ((tmp_path / f"{n}.html").read_text() for n in ("groundhook", "my-lqr", "lqr"))
    assert "no linear equivalent" in ghp and "Road responses, linear closed loop" not in ghp
    assert "Road responses, linear closed loop" in mp and "Alleyne" in ghp and "Hydraulics" in ghp
    assert "Pareto sweep" in lp and "Pareto sweep" not in mp        # the catalogue LQR carries its sweep


@pytest.mark.slow
def test_sweep_runs_a_custom_design_in_worker_processes(gh, tmp_path):
    res = hasctl.sweep([gh], vary={"sprung_mass": (0.8, 1.2)}, samples=4, duration=1.0, out=tmp_path, workers=2)
    assert res["ran"] == 4 and res["failed"] == 0, [r.get("error") for r in res["rows"]]
    masses = sorted(float(r["sprung_mass"]) for r in res["rows"])
    assert len(set(masses)) == 4 and 0.8 <= masses[0] and masses[-1] <= 1.2
    assert all(math.isfinite(float(r["body_acc_rms_ratio"])) for r in res["rows"])
    assert Path(res["report"]).exists() and "groundhook" in Path(res["report"]).read_text()


SCRIPT = '''
import numpy as np
import hasctl


class Hold:
    name, dt, measurements, commands = "hold", 1e-3, (), ("valve_command",)

    def reset(self):
        pass

    def step(self, t, m):
        return np.zeros(1)


def make_designs(params):
    return [hasctl.Design.custom("held", Hold(), params=params)]
'''


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "hasctl.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def test_cli_simulates_a_design_from_a_script(tmp_path):
    script = tmp_path / "mine.py"
    script.write_text(SCRIPT)
    out = _cli("simulate", "--design", f"{script}:make_designs", "--road", "bump:0.05", "--speed-kmh", "60",
               "--duration", "1", "--params", "upgraded", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    obj = json.loads(out.stdout)
    ref = hasctl.evaluate(hasctl.registry.design("valve-closed", hasctl.parameters.upgraded()),
                          hasctl.roads.bump(0.05, speed=60 / 3.6, duration=1.0))
    assert obj["metrics"]["body_acc_peak"] == pytest.approx(ref.metrics["body_acc_peak"], rel=1e-9)
    bad = _cli("simulate", "--design", f"{script}:nope", "--duration", "1", cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "no function 'nope'" in bad.stderr


@pytest.mark.slow
def test_cli_report_takes_designs_from_a_script(tmp_path):
    script = tmp_path / "mine.py"
    script.write_text(SCRIPT)
    out = _cli("report", "--no-identification", "--designs", f"passive,{script}:make_designs", "--params", "upgraded",
               "--out",
               str(tmp_path / "r"), "--jobs", "2", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "r" / "held.html").exists() and "held" in (tmp_path / "r" / "index.html").read_text()


@pytest.mark.slow
def test_readme_example_runs(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "README.md has no python example"
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks[0], "README.md", "exec"), {"__name__": "readme"})


@pytest.mark.slow
def test_ideal_bound_is_chosen_again_for_another_mechanical_car():
    p = hasctl.parameters.upgraded()
    stored = hasctl.registry.design("ideal-lqr", p)           # the named sets share the thesis mechanics
    assert stored.details["limits"] == hasctl.registry.choices()["ideal"]["bound"]["limits"]
    heavy = hasctl.registry.design("ideal-lqr", dataclasses.replace(p, sprung_mass=350.0))
    assert heavy.params.sprung_mass == 350.0
    assert not np.allclose(heavy.controller.D, stored.controller.D)   # designed on the heavier car


def test_custom_design_can_carry_the_supply_monitor(params):
    d = hasctl.Design.custom("gh-monitored", Groundhook(0.3), params=params, monitor=True)
    assert "p_supply" in d.controller.measurements and d.controller.inner.gain == 0.3
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=3.0, seed=3)
    ev = hasctl.evaluate(d, road, fault="supply-leak@0.2")
    assert ev.result.info["tripped_at"] is not None          # it saw the supply go
    with pytest.raises(ValueError, match="needs the hydraulic plant"):
        hasctl.Design.custom("x", Groundhook(0.3), params=params, plant="passive", monitor=True)
