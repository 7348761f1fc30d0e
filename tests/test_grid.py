"""The acceptance grid: its roads, a design's verdict over them, weight selection on it, and the CLI."""

import functools
import json

import numpy as np
import pytest

import hasctl
from hasctl.cli import main
from hasctl.studies.evaluate import evaluate
from hasctl.studies.grid import GRID_LIMITS, GridEvaluation, RoadGrid, evaluate_grid

P = hasctl.parameters.upgraded()


def test_the_default_grid_is_classes_a_to_d_at_three_speeds_and_the_bump():
    cells = RoadGrid().cells()
    assert [c.label for c in cells] == [f"{c}-{v}" for c in "ABCD" for v in (30, 60, 100)] + ["bump"]
    iso = [c for c in cells if c.iso]
    assert len({c.road.info["seed"] for c in iso}) == 12                       # an independent draw per cell
    assert {round(c.road.speed * 3.6, 6) for c in iso} == {30.0, 60.0, 100.0}
    assert GRID_LIMITS == {"susp_travel_rms": 1.0, "tyre_load_rms_rel": 1.2}
    for kw in ({"classes": ("Z",)}, {"speeds_kmh": (0.0,)}, {"duration": 0.5}, {"classes": ()}):
        with pytest.raises(ValueError):
            RoadGrid(**kw)


@pytest.fixture(scope="module")
def small():
    grid = RoadGrid(classes=("A", "C"), speeds_kmh=(60.0,), duration=3.0, seed=5)
    return evaluate_grid(hasctl.registry.design("lqr", P), grid)


def test_each_cell_is_the_evaluation_of_its_road(small):
    """The batched LTI cells against one evaluate per road (the LQG with its sensor noise too: each cell
    draws the same noise); comfort is the mean over the ISO cells."""
    d = small.design
    lqg = evaluate_grid(hasctl.registry.design("lqg", P), small.grid, seed=3)
    assert lqg.design.sensor_noise
    for c in small.grid.cells():
        ev, evn = evaluate(d, c.road), evaluate(lqg.design, c.road, seed=3)
        for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel"):
            assert small.ratio(c.label, k) == pytest.approx(ev.ratios[k], rel=1e-9), (c.label, k)
            assert lqg.ratio(c.label, k) == pytest.approx(evn.ratios[k], rel=1e-9), (c.label, k)
    iso = [small.ratio(k, "body_acc_rms") for k in ("A-60", "C-60")]
    assert small.comfort == pytest.approx(np.mean(iso), rel=1e-12)
    assert small.cells["bump"].ratios["body_acc_peak"] == small.ratio("bump", "body_acc_peak")


def test_a_broken_limit_is_named_by_its_cell(small):
    """The same runs against tighter limits: every cell above a limit is listed, none below."""
    tight = GridEvaluation(design=small.design, grid=small.grid, cells=small.cells,
                           limits={"susp_travel_rms": 0.9, "tyre_load_rms_rel": 1.1})
    for c in small.cells:
        for m, lim in tight.limits.items():
            listed = any(f.startswith(f"{c}: {m}") for f in tight.failures)
            assert listed == (small.ratio(c, m) > lim), (c, m)
    assert tight.passed == (not tight.failures)
    row = {r["cell"]: r for r in tight.table()}
    assert all(row[c]["meets"] == (not any(f.startswith(c + ":") for f in tight.failures)) for c in row)


def test_selection_on_the_grid_prefers_the_feasible_candidate():
    """Two LQR weightings: the aggressive one breaks the tyre limit on the smooth road, the gentle one
    holds it; the grid selection takes the gentle one even though its linear body acceleration is worse."""
    from hasctl.studies.selection import select_on_grid
    from hasctl.synthesis import bryson_lqr

    plant = hasctl.HydraulicSuspension(P)
    grid = RoadGrid(classes=("A",), speeds_kmh=(60.0,), duration=3.0, seed=5, bump=False)
    hard = {"limits": {"body_acc": 1.0, "susp_travel": 0.031623, "tyre_force_dyn": 3162.278}, "command_limit": 1.0,
            "ratios": {"body_acc": 0.57, "susp_travel": 1.0, "tyre_force_dyn": 1.2}}
    soft = {"limits": {"body_acc": 1.0, "susp_travel": 0.01, "tyre_force_dyn": 1000.0}, "command_limit": 10.0,
            "ratios": {"body_acc": 0.8, "susp_travel": 0.9, "tyre_force_dyn": 1.0}}
    build = lambda c: bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    best = select_on_grid([hard, soft], build, plant, grid=grid)
    assert best["feasible"] and best["limits"] == soft["limits"] and best["screened"] == 2
    assert best["nonlinear"]["tyre_force_dyn"] <= 0.98 * 1.2


def test_cli_grid_json_and_bad_input(capsys):
    assert main(["grid", "--design", "lqr", "--params", "upgraded", "--duration", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["cells"]) == 13 and out["cells"][-1]["cell"] == "bump"
    assert out["comfort"] == pytest.approx(np.mean([c["body_acc_rms"] for c in out["cells"][:12]]), rel=1e-12)
    assert out["passed"] == (not out["failures"])
    assert main(["grid", "--design", "lqr", "--duration", "0.5"]) == 2
    assert "duration" in capsys.readouterr().err
    assert main(["grid", "--design", "nope"]) == 2


def test_cli_bound_json(capsys):
    assert main(["bound", "--params", "upgraded", "--duration", "0.05", "--transcription", "collocation", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("ratios", "replay_ratios"):
        assert set(out[key]) >= {"body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel"}
    assert out["replay_ratios"]["body_acc_rms"] == pytest.approx(out["ratios"]["body_acc_rms"], rel=0.01)
    assert "body_acc_rms" in out["metrics"] and out["success"] and out["warnings"] == []
    assert out["transcription"] == "collocation"
    assert main(["bound", "--duration", "11"]) == 2
    assert "at most 10 s" in capsys.readouterr().err
    assert main(["bound", "--duration", "0.05", "--window", "0.02", "--commit", "0.03"]) == 2
    err = capsys.readouterr().err
    assert "commit" in err and "at most the window" in err and len(err.strip().splitlines()) == 1
    assert main(["bound", "--duration", "0.05", "--commit", "0.01"]) == 2
    assert "--commit needs --window" in capsys.readouterr().err
    assert main(["bound", "--params", "upgraded", "--duration", "0.04", "--transcription", "collocation",
                 "--window", "0.03", "--commit", "0.01", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["windows"] == 2 and out["window_statuses"] == ["Solve_Succeeded"] * 2 and out["success"]
    assert main(["bound", "--duration", "0.05", "--at-design", "no-such-design"]) == 2
    err = capsys.readouterr().err
    assert "--at-design 'no-such-design'" in err and len(err.strip().splitlines()) == 1
    # the study's own transcription (shooting): collocation does not converge on this 50-sample road at the
    # design's trade-off
    assert main(["bound", "--params", "upgraded", "--duration", "0.05", "--at-design", "mpc-preview", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["at_design"] == "mpc-preview" and out["warm_start"] == "mpc-preview"
    assert out["limits"] == {k: out["design_ratios"][k] for k in ("susp_travel_rms", "tyre_load_rms_rel")}
    assert out["success"] and all(out["replay_ratios"][k] <= v * (1 + 1e-3) for k, v in out["limits"].items())
    assert out["replay_ratios"]["body_acc_rms"] < out["design_ratios"]["body_acc_rms"]
    assert main(["bound", "--duration", "0.05", "--at-design", "ideal-lqr"]) == 2
    assert "not a catalogue design of the hydraulic car" in capsys.readouterr().err


def test_scheduled_gain_blends_on_the_measured_travel():
    """Below travel_lo the smooth-road gain acts alone, above travel_hi the rough-road gain; between, the
    blend is linear in the RMS estimate; a NaN measurement holds the operating-point command."""
    from hasctl.synthesis.scheduled import ScheduledGain

    K = ScheduledGain(D_smooth=[[-1.0, 0.0]], D_rough=[[-3.0, 0.0]], dt=1e-3, measurements=("spring_ext", "v"),
                      m0=np.zeros(2), u0=np.zeros(1), travel_lo=0.002, travel_hi=0.004, tau=0.05)
    K.reset()
    for k in range(2000):
        u = K.step(k * 1e-3, np.array([0.001, 0.0]))
    assert K.blend == 0.0 and u[0] == pytest.approx(-0.001)
    for k in range(2000):
        u = K.step(k * 1e-3, np.array([0.003, 0.0]))            # RMS 3 mm: half way
    assert K.blend == pytest.approx(0.5, abs=1e-6) and u[0] == pytest.approx(-2.0 * 0.003, rel=1e-5)
    assert K.step(0.0, np.array([np.nan, 0.0])).tolist() == [0.0]
    # an envelope follower: with attack 5 ms the estimate of a sudden 6 mm stroke passes travel_hi within
    # 20 ms, without it not; both decay with tau
    fast = ScheduledGain(D_smooth=[[-1.0, 0.0]], D_rough=[[-3.0, 0.0]], dt=1e-3, measurements=("spring_ext", "v"),
                         m0=np.zeros(2), u0=np.zeros(1), travel_lo=0.002, travel_hi=0.004, tau=0.05, attack=0.005)
    for c in (K, fast):
        c.reset()
        for k in range(20):
            c.step(k * 1e-3, np.array([0.006, 0.0]))
    assert fast.blend == 1.0 and K.blend < 1.0
    for k in range(500):
        fast.step(k * 1e-3, np.array([0.0, 0.0]))
    assert fast.blend == 0.0
    with pytest.raises(ValueError, match="attack"):
        ScheduledGain(D_smooth=[[1.0]], D_rough=[[1.0]], dt=1e-3, measurements=("spring_ext",), m0=[0.0], u0=[0.0],
                      travel_lo=0.001, travel_hi=0.002, tau=0.1, attack=0.5)
    with pytest.raises(ValueError, match="spring_ext"):
        ScheduledGain(D_smooth=[[1.0]], D_rough=[[1.0]], dt=1e-3, measurements=("v",), m0=[0.0], u0=[0.0],
                      travel_lo=0.001, travel_hi=0.002)
    with pytest.raises(ValueError, match="thresholds"):
        ScheduledGain(D_smooth=[[1.0]], D_rough=[[1.0]], dt=1e-3, measurements=("spring_ext",), m0=[0.0], u0=[0.0],
                      travel_lo=0.003, travel_hi=0.002)


@functools.lru_cache(maxsize=None)
def _grid(name: str) -> GridEvaluation:
    """A catalogue design of the upgraded set on the acceptance grid, evaluated once per test session."""
    return evaluate_grid(hasctl.registry.design(name, P))


def _class_c_lqr():
    c = hasctl.registry.choices()["sets"]["upgraded"]["lqr-class-c"]
    return hasctl.registry.with_weights("lqr", P, limits=c["limits"], command_limit=c["command_limit"])


@pytest.mark.slow
def test_the_scheduled_lqr_holds_every_cell_where_the_class_c_lqr_does_not():
    """On the acceptance grid's own seeds (not the selection's): the LQR chosen on class C alone breaks the
    tyre-load limit on the smooth roads; the road-scheduled LQR holds travel and tyre load in every cell, no
    travel stop, and rides better than the best fixed LQR that holds them (the catalogue's)."""
    lqr_c = evaluate_grid(_class_c_lqr())
    sched, fixed = _grid("lqr-scheduled"), _grid("lqr")
    assert not lqr_c.passed and any(f.startswith("A-") and "tyre_load" in f for f in lqr_c.failures)
    assert sched.passed, sched.failures
    assert sched.comfort < fixed.comfort < 0.95


#: the catalogue designs chosen on the grid (their weights' selection found a candidate within the limits)
ON_GRID = ("lqr", "lqg", "hinf-ls", "mpc", "mpc-preview", "nmpc", "nmpc-preview")


@pytest.mark.slow
@pytest.mark.parametrize("name", ON_GRID)
def test_catalogue_designs_hold_every_cell_on_roads_they_were_not_chosen_on(name):
    """Chosen on the selection grid's road seeds (1..12), judged on the acceptance grid's (101..112): travel
    and tyre load within the limits in every cell, no travel stop."""
    g = _grid(name)
    assert g.passed, (name, g.failures)


@pytest.mark.slow
def test_lqg_rides_within_five_percent_of_the_lqr_on_the_grid():
    """The LQG (a Kalman filter on five noisy sensors instead of the full state) holds the limits in every
    cell at a grid comfort within 1.05 x the full-state LQR's."""
    lqg, lqr = _grid("lqg"), _grid("lqr")
    assert lqg.passed, lqg.failures
    assert lqg.comfort <= 1.05 * lqr.comfort, (lqg.comfort, lqr.comfort)


def test_iso_grid_criterion_checks_every_cell_and_the_mean(small):
    """ACCEPTANCE['iso-grid'] on a GridEvaluation: a cell above a limit fails it by name, the body
    acceleration limit applies to the grid comfort; on one Evaluation it is the per-road check."""
    crit = hasctl.ACCEPTANCE["iso-grid"]
    v = crit.check(small)
    for c in small.cells:
        for m, lim in (("susp_travel_rms", 1.0), ("tyre_load_rms_rel", 1.2)):
            assert any(f.endswith(f"on {c}") and f.startswith(m) for f in v.failures) == (small.ratio(c, m) > lim)
    assert any(f.startswith("grid comfort") for f in v.failures) == (small.comfort > 0.80)
    assert dict(v.values)["body_acc_rms"] == small.comfort
    one = crit.check(small.cells["C-60"])
    assert one.passed == all(small.ratio("C-60", m) <= b for m, b in
                             (("body_acc_rms", 0.8), ("susp_travel_rms", 1.0), ("tyre_load_rms_rel", 1.2)))


def test_iso_grid_run_evaluates_the_design_on_the_grid():
    grid = RoadGrid(classes=("C",), speeds_kmh=(60.0,), duration=2.0, seed=5, bump=False)
    verdict, cells = hasctl.ACCEPTANCE["iso-grid"].run(hasctl.registry.design("lqr", P), grid=grid)
    assert list(cells) == ["C-60"]
    r = cells["C-60"].ratios
    assert verdict.passed == (r["body_acc_rms"] <= 0.8 and r["susp_travel_rms"] <= 1.0 and r["tyre_load_rms_rel"] <= 1.2)
    assert dict(verdict.values)["body_acc_rms"] == pytest.approx(r["body_acc_rms"], rel=1e-12)
