"""Linear MPC: equals the LQR when no constraint is active, KKT-checked solutions, the travel
budget, fallback counting."""

import shutil

import numpy as np
import pytest

from hasctl import registry
from hasctl.model.parameters import upgraded
from hasctl.model.roads import bump
from hasctl.simulation.closedloop import simulate
from hasctl.studies.evaluate import scenario_road
from hasctl.synthesis import bryson_lqr
from hasctl.synthesis.linear_mpc import LinearMPC, MPCSettings, kkt_residual


@pytest.fixture(scope="module")
def setup():
    params = upgraded()
    plant = registry.design("lqr", params).build_plant()
    c = registry.choices()["sets"]["upgraded"]["lqr"]
    return plant, c


@pytest.mark.parametrize("kick", [("v_body", 1e-4), ("p_a", 2e3), ("spring_ext", 1e-5)])
def test_unconstrained_mpc_is_the_dlqr_move(setup, kick):
    """With the DARE terminal cost and no active constraint, the first move is the LQR's (1e-6)."""
    plant, c = setup
    mpc = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                    settings=MPCSettings(ts=1e-3))
    lqr = bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    x = plant.reference.x.copy()
    x[plant.state_index(kick[0])] += kick[1]
    mpc.reset()
    u_mpc, u_lqr = mpc.step(0.0, x)[0], lqr.step(0.0, x)[0]
    assert u_mpc == pytest.approx(u_lqr, rel=1e-6, abs=1e-12)
    assert mpc.info["fallbacks"] == 0 and mpc.info["kkt_max"] < 1e-9


def test_kkt_residual_on_a_known_qp():
    """min (x - 2)^2 s.t. x <= 1: x* = 1, multiplier 2 (CasADi convention H x + g + A' lam = 0)."""
    H, g, A = np.array([[2.0]]), np.array([-4.0]), np.array([[1.0]])
    args = (H, g, A, np.array([-np.inf]), np.array([1.0]), np.array([-np.inf]), np.array([np.inf]))
    assert kkt_residual(*args, np.array([1.0]), np.array([2.0]), np.array([0.0])) == pytest.approx(0.0, abs=1e-15)
    assert kkt_residual(*args, np.array([1.0]), np.array([1.0]), np.array([0.0])) == pytest.approx(1.0)
    assert kkt_residual(*args, np.array([0.5]), np.array([2.0]), np.array([0.0])) > 0.5     # complementarity


def test_mpc_keeps_the_travel_budget_where_the_lqr_does_not(setup):
    """On bump:0.08:2 at 30 km/h the LQR uses more than 40 mm; the MPC with a 40 mm budget at most 42 mm."""
    plant, c = setup
    road = bump(0.08, speed=30 / 3.6, length=2.0, duration=3.0)
    lqr = bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    mpc = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                    settings=MPCSettings(travel_budget=0.04))
    assert simulate(plant, lqr, road).metrics["susp_travel_peak"] > 0.040
    res = simulate(plant, mpc, road)
    assert res.metrics["susp_travel_peak"] <= 0.042
    assert mpc.info["solves"] == 600 and mpc.info["kkt_max"] < 1e-6


def test_the_default_budget_keeps_the_car_off_its_stops(setup):
    """The default budget is 80 % of the half stroke (140 mm of Table 10's 0.35 m); on a 15 cm bump over
    1 m at 30 km/h the LQR runs into the stop at 175 mm, the MPC of the same weights stays within 142 mm."""
    plant, c = setup
    p = plant.params
    mpc = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                    settings=MPCSettings(ts=2e-3))
    assert mpc.problem.travel_budget == mpc.settings.travel_budget == pytest.approx(0.4 * p.stroke) == 0.14
    road = scenario_road("bump15-30")
    lqr = bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    assert simulate(plant, lqr, road).metrics["susp_travel_peak"] > 0.5 * p.stroke - 0.01
    res = simulate(plant, mpc, road)
    assert 0.13 < res.metrics["susp_travel_peak"] <= 0.142
    assert res.info["mpc_fallbacks"] == 0


def test_fallback_to_lqr_is_counted(setup):
    plant, c = setup
    mpc = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                    settings=MPCSettings(time_budget=1e-9))          # no solve can be this fast
    res = simulate(plant, mpc, bump(0.05, speed=60 / 3.6, duration=0.5))
    assert mpc.info["fallbacks"] == mpc.info["solves"] == 100
    assert np.all(np.isfinite(res.u))
    # the user sees it: in the result's info and as a warning
    assert res.info["mpc_fallbacks"] == res.info["mpc_solves"] == 100
    assert "MPC fell back to the LQR move in 100 of 100 solves" in " ".join(res.warnings)


def test_infeasible_constraints_stay_feasible_and_are_reported(setup):
    """A travel budget no car can keep (0.1 mm on a 5 cm bump): the soft constraints keep every QP
    feasible (no fallback), the slack is used, and the result shows the budget exceeded."""
    plant, c = setup
    mpc = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                    settings=MPCSettings(travel_budget=1e-4))
    road = bump(0.05, speed=60 / 3.6, duration=0.8)
    res = simulate(plant, mpc, road, engine="python")                 # qpOASES
    assert mpc.info["fallbacks"] == 0 and mpc.info["kkt_max"] < 1e-6
    assert mpc.info["active_travel"] > 0
    assert res.metrics["susp_travel_peak"] > 1e-3
    assert res.info["mpc_fallbacks"] == 0
    # the compiled loop (DAQP, primal tolerance 1e-9): the same moves, no fallback, the slack in use; its
    # residual (3e-6 here) is inside the controller's own test, kkt_tol relative to the linear term
    if shutil.which("gcc") is None:
        pytest.skip("no compiler for the compiled loop")
    assert _has_compiled_loop(mpc)                 # with gcc the loop must build (a build error is a failure)
    cres = simulate(plant, mpc, road, engine="compiled")
    assert cres.info["engine"] == "compiled" and cres.info["mpc_fallbacks"] == 0
    assert mpc.info["active_travel"] > 0 and mpc.info["kkt_max"] < 1e-5
    assert np.max(np.abs(cres.u[:, 0] - res.u[:, 0])) <= 1e-7


def _has_compiled_loop(controller) -> bool:
    from hasctl.simulation.compiled import native_controller

    return native_controller(controller)[0] is not None


def test_settings_are_validated():
    with pytest.raises(ValueError, match="horizon"):
        MPCSettings(horizon=0)
    with pytest.raises(ValueError, match="tyre_margin"):
        MPCSettings(tyre_margin=1.5)


@pytest.mark.slow
def test_preview_helps(setup):
    """The road ahead in the prediction: lower body acceleration than the same MPC without it."""
    from hasctl.studies.evaluate import evaluate

    a = evaluate(registry.design("mpc", upgraded()), "iso-c-60-short").ratios
    b = evaluate(registry.design("mpc-preview", upgraded()), "iso-c-60-short").ratios
    assert b["body_acc_rms"] < 0.9 * a["body_acc_rms"]


@pytest.mark.slow
def test_mpc_preview_meets_the_preview_acceptance_on_class_c():
    """mpc-preview on ISO 8608 class C at 60 km/h (60 s, seed 2), nonlinear plant: RMS body
    acceleration <= 0.6 x passive, travel <= passive, tyre load <= 1.2 x passive, no fallback."""
    from hasctl.studies.evaluate import evaluate

    r = evaluate(registry.design("mpc-preview", upgraded()), "iso-c-60")
    q = r.ratios
    assert q["body_acc_rms"] <= 0.6 and q["susp_travel_rms"] <= 1.0 and q["tyre_load_rms_rel"] <= 1.2
    assert not any("fallback" in w for w in r.warnings)


def test_mpc_preview_moves_every_2_ms():
    """The 5 ms hold was what limited the preview MPC (0.69 x passive); at 2 ms it reaches 0.56
    (README).  The registry's design keeps 0.5 s of preview: 20 moves of 2 ms plus a 0.46 s tail."""
    ctrl = registry.design("mpc-preview", upgraded()).controller
    s = ctrl.inner.settings
    assert s.ts == 2e-3 and s.horizon == 20 and s.horizon * s.ts + s.preview_tail == pytest.approx(0.5)


def test_preview_tail_is_exact_lq_preview(setup):
    """Horizon 20 + 0.1 s of preview in the terminal cost = horizon 40 with the road in the prediction
    (dynamic programming), when no constraint is active: first moves agree to 1e-6."""
    plant, c = setup
    kw = dict(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], preview=True)
    tail = LinearMPC(settings=MPCSettings(horizon=20, preview_tail=0.1), **kw)
    long = LinearMPC(settings=MPCSettings(horizon=40), **kw)
    rng = np.random.default_rng(3)
    for _ in range(3):
        v = 0.02 * rng.standard_normal(40)                  # small road velocities (scaled): nothing active
        x0 = np.zeros(len(tail.problem.design_states))
        z1, s1 = tail.solve(x0, v)
        z2, s2 = long.solve(x0, v)
        assert s1["slack_travel"] == 0.0 and s2["slack_travel"] == 0.0
        assert z1[0] == pytest.approx(z2[0], rel=1e-6, abs=1e-9)


def test_preview_road_must_match_the_loop(setup):
    from hasctl.model.roads import flat

    plant, c = setup
    mpc = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], preview=True)
    with pytest.raises(ValueError, match="sample time"):
        mpc.set_road(flat(speed=10.0, duration=1.0, dt=2e-3))


def test_symbolic_kkt_residual_matches_the_numeric_one(setup):
    """The C export decides its fallback with the CasADi form of the KKT test: it must be the same test."""
    import casadi as ca

    from hasctl.synthesis.mpc_qp import _kkt_symbolic

    plant, c = setup
    mpc = LinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    c = mpc.problem.qp_constants
    H, A, lbx, ubx = c["h"], c["a"], c["lbx"], c["ubx"]
    nz, na = H.shape[0], A.shape[0]
    rng = np.random.default_rng(4)
    z, la, lx, g, ub = (ca.MX.sym(n, k) for n, k in (("z", nz), ("la", na), ("lx", nz), ("g", nz), ("ub", na)))
    f = ca.Function("kkt", [g, ub, z, la, lx], [_kkt_symbolic(ca.DM(H), g, ca.DM(A), ub, lbx, ubx, z, la, lx)])
    for _ in range(20):
        args = (rng.normal(size=nz), rng.normal(size=na), rng.normal(size=nz) * 3, rng.normal(size=na),
                rng.normal(size=nz))
        want = kkt_residual(H, args[0], A, -np.inf * np.ones(na), args[1], lbx, ubx, args[2], args[3], args[4])
        assert float(f(*args)) == pytest.approx(want, rel=1e-12)
