"""The full-preview NLP machinery against theory: the collocation NLP on the linear ideal-force car
reproduces the exact non-causal LQ optimum; the recursion itself against a direct least-squares solve."""

import numpy as np
import pytest

import hasctl
from hasctl.roads import iso8608, parse_road
from hasctl.studies.bound import BoundSettings, PlaybackController, bound, lq_bound, lq_check


def test_lq_recursion_is_the_least_squares_optimum():
    """The backward Riccati / feed-forward recursion against the same problem written as one linear
    least-squares problem in the commands (states eliminated), on a random stable system."""
    rng = np.random.default_rng(4)
    n, N = 3, 25
    A = 0.6 * rng.standard_normal((n, n)) / np.sqrt(n)
    B, G = rng.standard_normal((n, 1)), rng.standard_normal((n, 1))
    Cy, Dy = rng.standard_normal((2, n)), rng.standard_normal((2, 1))
    Q, r = np.diag([1.0, 0.3]), 0.05
    w = rng.standard_normal(N)
    u, x, J = lq_bound(A, B, G, Cy, Dy, Q, r, w)
    # x_k = sum_j A^(k-1-j) (B u_j + G w_j): y = Fu u + Fw w, cost |Q^1/2 y|^2 + r |u|^2
    Fu, Fw = np.zeros((2 * N, N)), np.zeros((2 * N, N))
    for k in range(N):
        Fu[2 * k:2 * k + 2, k] = Dy[:, 0]
        for j in range(k):
            P = Cy @ np.linalg.matrix_power(A, k - 1 - j)
            Fu[2 * k:2 * k + 2, j] += (P @ B)[:, 0]
            Fw[2 * k:2 * k + 2, j] += (P @ G)[:, 0]
    S = np.kron(np.eye(N), np.sqrt(Q))
    M = np.vstack([S @ Fu, np.sqrt(r) * np.eye(N)])
    rhs = -np.r_[S @ Fw @ w, np.zeros(N)]
    u_ls = np.linalg.lstsq(M, rhs, rcond=None)[0]
    J_ls = float(np.sum((M @ u_ls - rhs) ** 2))
    np.testing.assert_allclose(u[:, 0], u_ls, rtol=1e-9, atol=1e-12)
    assert J == pytest.approx(J_ls, rel=1e-10)


@pytest.mark.parametrize("subintervals", [1, 2])
def test_collocation_nlp_reproduces_the_non_causal_lq_optimum(subintervals):
    """The linear ideal-force car (seed 5.3, bilateral tyre) on 2 s of class C road: the collocation NLP
    solved by ipopt against the exact LQ optimum of the ZOH-discretised car, to far better than the 2 %
    the physical-limit study asks of it."""
    road = iso8608("C", speed=60 / 3.6, duration=2.0, seed=1)
    r = lq_check(hasctl.parameters.upgraded(), road, settings=BoundSettings(warm_start=None, subintervals=subintervals))
    assert r["status"] == "Solve_Succeeded"
    assert r["cost_nlp"] == pytest.approx(r["cost_lq"], rel=1e-6)
    assert np.max(np.abs(r["u_nlp"] - r["u_lq"])) <= 1e-5 * np.max(np.abs(r["u_lq"]))


def test_the_optimum_beats_any_causal_law_on_the_same_cost():
    """A sanity check on the theory: the non-causal optimum costs less than the LQ cost of doing nothing
    (zero force), which is the passive car's."""
    road = iso8608("C", speed=60 / 3.6, duration=1.0, seed=2)
    r = lq_check(hasctl.parameters.upgraded(), road, weights={"susp_travel": 0.0, "tyre_force_dyn": 0.0})
    from hasctl.model.passive import IdealForceSuspension
    from hasctl.synthesis.analysis import discretize

    plant = IdealForceSuspension(hasctl.parameters.upgraded(), tyre_contact="bilateral")
    Gd = discretize(plant, dt=road.dt)
    i = list(Gd.output_labels).index("body_acc")
    jr = list(Gd.input_labels).index("road_velocity")
    x, J0 = np.zeros(Gd.nstates), 0.0
    for v in road.velocity[:-1]:
        J0 += float(Gd.C[i] @ x) ** 2
        x = Gd.A @ x + Gd.B[:, jr] * v
    assert r["cost_lq"] < 0.1 * J0


def test_playback_controller_and_settings():
    c = PlaybackController([0.1, -0.2, 0.3], dt=1e-3)
    c.reset()
    assert [c.step(k * 1e-3, [])[0] for k in range(4)] == [0.1, -0.2, 0.3, 0.3]
    for kw in ({"degree": 0}, {"subintervals": 0}, {"tol": -1.0}, {"hessian": "newton"}, {"stop_margin": -1.0},
               {"threads": 0}, {"transcription": "euler"}, {"substeps": 0}):
        with pytest.raises(ValueError):
            BoundSettings(**kw)


def _limits_hold(ratios, limits, tol):
    return all(ratios[k] <= v * (1 + tol) for k, v in limits.items())


def test_hydraulic_bound_is_a_trajectory_the_plant_follows():
    """50 ms of class C road on the upgraded car: ipopt converges, the NLP meets its limits, and the
    command history replayed open loop through CVODES (rtol 1e-10) reproduces the NLP's ratios to 1 %."""
    road = iso8608("C", speed=60 / 3.6, duration=0.05, seed=1)
    b = bound(hasctl.parameters.upgraded(), road, settings=BoundSettings(transcription="collocation"))
    assert b.success and not b.warnings, (b.status, b.warnings)
    assert b.replay.info["engine"] == "reference"
    for k in ("body_acc_rms", "body_acc_wk_rms", "susp_travel_rms", "tyre_load_rms_rel"):
        assert b.replay_ratios[k] == pytest.approx(b.ratios[k], rel=0.01), k
    assert _limits_hold(b.ratios, b.limits, 1e-6) and _limits_hold(b.replay_ratios, b.limits, 1e-3)
    assert np.max(np.abs(np.diff(b.u))) <= 0.2 + 1e-6
    assert b.ratios["body_acc_rms"] < 1.0                     # any command history that helps beats passive
    assert set(b.to_json()) >= {"ratios", "replay_ratios", "metrics"}


def test_windowed_bound_is_achievable_and_no_better_than_the_whole_road():
    """60 ms solved in two windows of 40 ms (committing 20 ms), with a slew of 0.02 per sample that binds:
    each window converges, the stitched command history keeps the slew across the joint, replays to 1 %
    and keeps the whole road's limits, and, being held to the budgets at each window's end as well, it is
    no better than the one-NLP bound on the same road."""
    road = iso8608("C", speed=60 / 3.6, duration=0.06, seed=1)
    p = hasctl.parameters.upgraded()
    whole = bound(p, road, settings=BoundSettings(transcription="collocation", slew=0.02))
    win = bound(p, road, settings=BoundSettings(transcription="collocation", window=0.04, commit=0.02, slew=0.02))
    assert np.max(np.abs(np.diff(win.u))) <= 0.02 + 1e-6        # the slew holds across the windows' joint too
    assert win.info["windows"] == 2 and win.info["window_statuses"] == ["Solve_Succeeded"] * 2
    assert win.success and not win.warnings, win.warnings
    for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel"):
        assert win.replay_ratios[k] == pytest.approx(win.ratios[k], rel=0.01), k
    assert _limits_hold(win.replay_ratios, win.limits, 1e-3)
    assert win.ratios["body_acc_rms"] >= whole.ratios["body_acc_rms"] * (1 - 1e-4)
    one = bound(p, road, settings=BoundSettings(transcription="collocation", window=1.0, slew=0.02), replay=False)
    assert "windows" not in one.info and np.array_equal(one.u, whole.u)


@pytest.mark.slow
def test_hydraulic_bound_beats_the_causal_designs_and_replays():
    """Half a second of class C road, multiple shooting on the simulator's step (the default): the bound
    (full preview, the designs' own slew) converges, replays to 1 %, and is below what the LQR it starts
    from achieves on the same road within the same limits.  On 50 ms the shooting NLP's step underrates the
    lines' ringing and the replay differs by 3 %: the bound says so."""
    from hasctl.studies.evaluate import evaluate

    params = hasctl.parameters.upgraded()
    road = iso8608("C", speed=60 / 3.6, duration=0.5, seed=1)
    b = bound(params, road)
    assert b.success and not b.warnings, (b.status, b.warnings)
    for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel"):
        assert b.replay_ratios[k] == pytest.approx(b.ratios[k], rel=0.01), k
    assert _limits_hold(b.replay_ratios, b.limits, 1e-3)
    lqr = evaluate(hasctl.registry.design("lqr", params), road, passive=b.passive).ratios
    assert b.replay_ratios["body_acc_rms"] < lqr["body_acc_rms"]
    short = bound(params, iso8608("C", speed=60 / 3.6, duration=0.05, seed=1))
    assert any("replay" in w and "differs" in w for w in short.warnings)


def test_bound_rejects_bad_input():
    from hasctl.errors import ArgumentError

    road = iso8608("C", speed=60 / 3.6, duration=0.05, seed=1)
    p = hasctl.parameters.upgraded()
    with pytest.raises(ArgumentError):
        bound("upgraded", road)
    with pytest.raises(ValueError, match="preview"):
        bound(p, road, preview="0.5")
    with pytest.raises(ValueError, match="acceptance"):
        bound(p, road, acceptance={"body_acc_rms": 1.0})
    with pytest.raises(ValueError, match="positive"):
        bound(p, road, acceptance={"susp_travel_rms": -1.0})
    with pytest.raises(ValueError, match="not both"):
        bound(p, road, at_design="mpc-preview", acceptance={"susp_travel_rms": 1.0})
    for name in ("no-such-design", "passive", "ideal-lqr"):            # only the hydraulic car's designs
        with pytest.raises(ValueError, match="not a catalogue design of the hydraulic car"):
            bound(p, road, at_design=name)
    with pytest.raises(ValueError, match="has not moved the car"):
        bound(p, parse_road("bump:0.05", speed=60 / 3.6, duration=0.1), settings=BoundSettings(window=0.03, commit=0.01))


def test_a_power_budget_holds_and_costs_comfort():
    """On a pressure-compensated car (whose pump power follows the commands): the bound under a budget of
    0.9 x the free bound's pump power meets it, in the NLP and in the replay, and rides no better."""
    import dataclasses

    p = dataclasses.replace(hasctl.parameters.upgraded(), supply="pressure-compensated")
    road = iso8608("C", speed=60 / 3.6, duration=0.05, seed=1)
    s = BoundSettings()                                        # shooting on the simulator's step
    free = bound(p, road, settings=s, power_budget=1e6)          # a budget that does not bind
    assert free.ratios["body_acc_rms"] == pytest.approx(bound(p, road, settings=s, replay=False).ratios["body_acc_rms"],
                                                        rel=1e-4)
    budget = 0.9 * free.replay.metrics["pump_power_mean"]
    held = bound(p, road, settings=s, power_budget=budget)
    assert held.success and not held.warnings, held.warnings
    assert held.metrics["pump_power_mean"] <= budget * (1 + 1e-6)
    assert held.replay.metrics["pump_power_mean"] <= budget * 1.01
    assert held.ratios["body_acc_rms"] > free.ratios["body_acc_rms"]
    assert held.info["power_budget"] == budget
    with pytest.raises(ValueError, match="without windows"):
        bound(p, road, settings=BoundSettings(window=0.02), power_budget=budget)
    with pytest.raises(ValueError, match="power_budget"):
        bound(p, road, power_budget=-1.0)


@pytest.mark.slow
def test_the_bound_at_a_designs_own_tradeoff_rides_better_than_the_design():
    """``bound(at_design=...)`` as one NLP over 0.6 s of class C road: the limits are the design's own RMS
    travel and tyre load there (its :func:`evaluate` run, sensor noise included), its run starts the solver;
    the bound converges, replays to 1 %, keeps those limits, and rides better than the design, whose own
    command history is one the NLP could choose."""
    from hasctl.studies.evaluate import evaluate

    params = hasctl.parameters.upgraded()
    road = iso8608("C", speed=60 / 3.6, duration=0.6, seed=1)
    own = evaluate(hasctl.registry.design("mpc-preview", params), road).ratios
    b = bound(params, road, at_design="mpc-preview")
    assert b.limits == {k: own[k] for k in ("susp_travel_rms", "tyre_load_rms_rel")}
    assert b.info["design_ratios"] == {k: own[k] for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")}
    assert b.info["warm_start"] == "mpc-preview"
    assert b.success and not b.warnings, (b.status, b.warnings)
    for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel"):
        assert b.replay_ratios[k] == pytest.approx(b.ratios[k], rel=0.01), k
    assert _limits_hold(b.replay_ratios, b.limits, 1e-3)
    assert b.replay_ratios["body_acc_rms"] < own["body_acc_rms"]


def test_the_stored_bound_at_the_preview_designs_own_tradeoff(monkeypatch):
    """``tools/bound_study.py --at-design mpc-preview``: on each stored road the limits are the catalogue
    design's own travel and tyre load there; the replayed bound meets them, reproduces its NLP to 1 %, and
    rides no worse than the design, whose own run is one of the command histories the NLP could choose.  Each
    road's NLPs met ipopt's tolerance, or the row says where they stopped short of it (an estimate no tighter
    than the replayed history, which must still hold the limits) and the efficiency counts it.  The
    design still rides the first road at the ratios the bound was solved at (else the stored bound is
    another design's), and :func:`tradeoff_efficiency` refuses a design whose ratios moved."""
    from hasctl.studies.bound import TRADEOFF_TOLERANCE, stored_design_bounds, tradeoff_efficiency
    from hasctl.studies.evaluate import evaluate

    params = hasctl.parameters.upgraded()
    study = stored_design_bounds(params, "mpc-preview")
    assert study is not None and len(study["bounds"]) >= 3
    for b in study["bounds"]:
        own = b["design_ratios"]
        assert b["limits"] == {k: own[k] for k in ("susp_travel_rms", "tyre_load_rms_rel")}
        statuses = b.get("window_statuses", [b["status"]])
        assert b["success"] == all(st == "Solve_Succeeded" for st in statuses), b["status"]
        assert all(st in ("Solve_Succeeded", "Maximum_Iterations_Exceeded") for st in statuses), statuses
        assert _limits_hold(b["replay_ratios"], b["limits"], 1e-3)
        assert b["replay_ratios"]["body_acc_rms"] == pytest.approx(b["ratios"]["body_acc_rms"], rel=0.01)
        assert b["replay_ratios"]["body_acc_rms"] < own["body_acc_rms"]
    design = hasctl.registry.design("mpc-preview", params)
    first = study["bounds"][0]
    now = evaluate(design, first["road"]).ratios
    for k, v in first["design_ratios"].items():
        assert now[k] == pytest.approx(v, rel=TRADEOFF_TOLERANCE), k
    runs = [b["design_ratios"] for b in study["bounds"]]
    eff = tradeoff_efficiency(design, runs=runs)
    assert not eff["stale"] and 0 < eff["efficiency"] < 1 and eff["below"] == len(runs)
    assert eff["converged"] == sum(b["success"] for b in study["bounds"]) >= len(runs) - 1
    assert eff["bound"] == pytest.approx(np.mean([b["replay_ratios"]["body_acc_rms"] for b in study["bounds"]]))
    moved = [dict(r, tyre_load_rms_rel=r["tyre_load_rms_rel"] * 1.02) for r in runs]
    assert tradeoff_efficiency(design, runs=moved)["stale"]
    assert stored_design_bounds(params, "lqr") is None
    # a study whose first road's estimate rides worse than the design: that road is not counted
    import hasctl.studies.bound as bound_module

    worse = dict(study, bounds=[dict(b) for b in study["bounds"]])
    worse["bounds"][0]["replay_ratios"] = dict(worse["bounds"][0]["replay_ratios"],
                                               body_acc_rms=runs[0]["body_acc_rms"] * 1.01)
    monkeypatch.setattr(bound_module, "stored_design_bounds", lambda params, name: worse)
    assert tradeoff_efficiency(design, runs=runs)["below"] == len(runs) - 1


def test_bound_study_tool_refuses_an_unknown_design_and_job_count():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("bound_study", Path(__file__).resolve().parents[1] / "tools" / "bound_study.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    for argv in (["--at-design", "no-such-design"], ["--at-design", "passive"], ["--jobs", "0"]):
        with pytest.raises(SystemExit) as exc:
            tool.main(argv)
        assert exc.value.code == 2
