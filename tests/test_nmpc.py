"""Nonlinear MPC: the reduced model, the small-signal LQR move, the travel budget, fallbacks."""

import dataclasses

import control
import numpy as np
import pytest

from hasctl import HydraulicSuspension, registry
from hasctl.linear.reduction import FAST_HYDRAULIC_STATES, residualize
from hasctl.linear.scaling import scale_model
from hasctl.model.parameters import upgraded
from hasctl.model.roads import bump
from hasctl.simulation.closedloop import simulate
from hasctl.synthesis import bryson_lqr
from hasctl.synthesis.nonlinear_mpc import REDUCED_STATES, CostSchedule, NMPCSettings, NonlinearMPC, reduced_model


@pytest.fixture(scope="module")
def setup():
    plant = HydraulicSuspension(upgraded())
    c = registry.choices()["sets"]["upgraded"]["nmpc"]          # the weights the catalogue's NMPC runs
    return plant, c


def test_reduced_model_matches_the_plant_below_50_hz(setup):
    """Its linearisation against the plant's with supply and lines residualised: valve -> body acc
    and road -> travel within 10 % from 0.3 to 50 Hz."""
    import casadi as ca

    plant, _ = setup
    f = reduced_model(plant)
    x0 = np.array([plant.reference.state(n) for n in REDUCED_STATES])
    x, u, v = ca.SX.sym("x", 7), ca.SX.sym("u"), ca.SX.sym("v")
    xd, y = f(x, u, v)
    J = ca.Function("J", [x, u, v], [ca.jacobian(xd, x), ca.jacobian(xd, ca.vertcat(u, v)),
                                     ca.jacobian(y, x), ca.jacobian(y, ca.vertcat(u, v))])
    A, B, C, D = (np.asarray(M) for M in J(x0, 0.0, 0.0))
    Gr = control.ss(A, B, C, D)
    full = scale_model(plant.linearize()).physical
    Gp = residualize(full, tuple(s for s in FAST_HYDRAULIC_STATES if s in plant.state_names)).sys
    outs = [list(Gp.output_labels).index(o) for o in ("body_acc", "susp_travel")]
    ins = [list(Gp.input_labels).index(i) for i in ("valve_command", "road_velocity")]
    for fhz in (0.3, 1.0, 3.0, 10.0, 30.0, 50.0):
        s = 2j * np.pi * fhz
        a = complex(np.asarray(Gr(s))[0, 0]), complex(np.asarray(Gr(s))[1, 1])
        b = complex(np.asarray(Gp(s))[outs[0], ins[0]]), complex(np.asarray(Gp(s))[outs[1], ins[1]])
        for ar, br in zip(a, b):
            assert abs(ar - br) <= 0.10 * abs(br), (fhz, ar, br)


@pytest.mark.parametrize("solver", ["rti", "ipopt"])
@pytest.mark.parametrize("kick", [("v_body", 1e-3), ("p_a", 2e4), ("v_wheel", 1e-2)])
def test_small_signal_move_is_its_lqr_move(setup, kick, solver):
    """With the DARE terminal cost and nothing active, the first move is the reduced model's LQR move."""
    plant, c = setup
    K = NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                     settings=NMPCSettings(ts=1e-3, substeps=1, solver=solver))
    x = plant.reference.x.copy()
    x[plant.state_index(kick[0])] += kick[1]
    z0 = K._z0(x)
    u, st = K.solve(z0)
    assert st["success"]
    assert u == pytest.approx(float(-(K._K @ z0)[0]), rel=1e-3, abs=1e-7)
    lqr = bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    assert u == pytest.approx(float(lqr.step(0.0, x)[0] - lqr.u0[0]), rel=0.12)   # the full model's LQR


@pytest.mark.parametrize("solver", ["rti", pytest.param("ipopt", marks=pytest.mark.slow)])
def test_nmpc_keeps_the_travel_budget(setup, solver):
    """bump:0.08:2 at 30 km/h: the LQR uses more than 40 mm; the NMPC with a 40 mm budget at most 42 mm, no
    fallback storm."""
    plant, c = setup
    road = bump(0.08, speed=30 / 3.6, length=2.0, duration=1.0)
    # ipopt (tens of ms a solve) at 5 ms moves, to keep the run short, with up to 200 iterations (at the
    # default 50, 6 of the 200 solves near the budget stop short of convergence); the RTI at its default 2 ms
    settings = NMPCSettings(solver=solver, travel_budget=0.04) if solver == "rti" else \
        NMPCSettings(solver=solver, ts=5e-3, substeps=4, travel_budget=0.04, max_iter=200)
    K = NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], settings=settings)
    res = simulate(plant, K, road)
    moves = -(-(len(road.t) - 1) // K.every)
    assert res.metrics["susp_travel_peak"] <= 0.042
    assert K.info["solves"] == moves and K.info["fallbacks"] <= 5
    assert res.info["mpc_solves"] == moves


def test_linear_equivalent_is_the_small_signal_move(setup):
    """The report's Bode plots use the NMPC's small-signal law: the same move as the reduced LQR."""
    plant, c = setup
    K = NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    x = plant.reference.x.copy()
    x[plant.state_index("v_body")] += 1e-3
    lin = K.linear_equivalent()
    assert float(lin.step(0.0, x)[0] - lin.u0[0]) == pytest.approx(float(-(K._K @ K._z0(x))[0]), rel=1e-12)


def test_rti_iterated_converges_to_the_nlp_solution(setup):
    """Real-time iterations repeated at one state (a hard wheel kick: the travel budget and the orifice
    law matter) converge to ipopt's solution of the same NLP: first move to 1e-4."""
    plant, c = setup
    kw = dict(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
    # 5 ms moves: over that interval one Gauss-Newton step is visibly short of the NLP's solution
    rti = NonlinearMPC(**kw, settings=NMPCSettings(solver="rti", ts=5e-3, substeps=4))
    nlp = NonlinearMPC(**kw, settings=NMPCSettings(solver="ipopt", tol=1e-10, max_iter=200, ts=5e-3, substeps=4))
    x = plant.reference.x.copy()
    x[plant.state_index("v_wheel")] += 1.5
    x[plant.state_index("spring_ext")] += 0.03
    z0 = rti._z0(x)
    u_nlp, st = nlp.solve(z0)
    assert st["success"]
    v = np.zeros(20)
    ug, zg = np.zeros(20), [z0]
    for k in range(20):
        zg.append(np.asarray(rti._F(zg[-1], 0.0, 0.0)).ravel())
    zg, first = np.array(zg), None
    for _ in range(15):
        out = rti._rti.solve(z0, zg, ug, v)
        assert out["success"]
        first = first if first is not None else out["u"][0]
        ug, zg = out["u"], out["z"]
    assert abs(first - u_nlp) > 1e-3               # one step is not the solution here ...
    assert ug[0] == pytest.approx(u_nlp, abs=1e-4)  # ... the iterated steps are


def test_time_budget_falls_back_and_is_reported(setup):
    plant, c = setup
    K = NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"],
                     settings=NMPCSettings(time_budget=1e-9, horizon=5))
    res = simulate(plant, K, bump(0.05, speed=60 / 3.6, duration=0.1))
    moves = 100 // K.every
    assert res.info["engine"] == "python"            # a wall-clock budget is the Python loop's to check
    assert K.info["fallbacks"] == K.info["solves"] == moves
    assert any(f"fell back to the LQR move in {moves} of {moves}" in w for w in res.warnings)


def test_settings_validation(setup):
    with pytest.raises(ValueError, match="solver"):
        NMPCSettings(solver="snopt")
    with pytest.raises(ValueError, match="horizon"):
        NMPCSettings(horizon=0)
    plant, c = setup
    with pytest.raises(ValueError, match="multiple"):
        NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], settings=NMPCSettings(ts=2.5e-3 + 1e-4))
    with pytest.raises(ValueError, match="hydraulic"):
        reduced_model(registry.design("passive", dataclasses.replace(upgraded())).build_plant())


def test_preview_enters_the_prediction(setup):
    """A previewed road rise changes the first move; a road on another grid is refused."""
    plant, c = setup
    K = NonlinearMPC(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], preview=True,
                     settings=NMPCSettings(horizon=10))
    z0 = np.zeros(7)
    u0, _ = K.solve(z0)
    u1, st = K.solve(z0, 0.5 * np.ones(10))
    assert st["success"] and abs(u1 - u0) > 1e-3
    with pytest.raises(ValueError, match="sample time"):
        K.set_road(bump(0.05, speed=10.0, duration=0.5, dt=2e-3))


@pytest.mark.parametrize("solver", ["rti", pytest.param("ipopt", marks=pytest.mark.slow)])
def test_preview_tail_is_the_lq_preview_of_the_longer_horizon(setup, solver):
    """With nothing active (a small previewed road), 20 moves and a tail of 10 in the terminal cost (the LQ
    preview term ``2 s' z_N``) move as 30 moves of nonlinear prediction with the same road: both are the
    LQ optimum with the road known for 30 moves (Tomizuka's preview law).  A road met only beyond the
    first 20 moves reaches the move through the tail alone."""
    plant, c = setup
    kw = dict(plant=plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], preview=True)
    solver_kw = {} if solver == "rti" else {"solver": "ipopt", "tol": 1e-12}
    tail = NonlinearMPC(**kw, settings=NMPCSettings(horizon=20, preview_tail=0.02, **solver_kw))
    long = NonlinearMPC(**kw, settings=NMPCSettings(horizon=30, **solver_kw))
    short = NonlinearMPC(**kw, settings=NMPCSettings(horizon=20, **solver_kw))
    assert tail.preview_moves == long.preview_moves == 30 and short.preview_moves == 20
    z0 = tail._z0(plant.reference.x)
    for v in (1e-3 * np.random.default_rng(1).standard_normal(30), np.r_[np.zeros(20), 1e-3 * np.ones(10)]):
        (u_tail, a), (u_long, b), (u_short, _) = tail.solve(z0, v), long.solve(z0, v), short.solve(z0, v[:20])
        assert a["success"] and b["success"]
        assert u_tail == pytest.approx(u_long, rel=1e-5)
    u_rest, _ = short.solve(z0, np.zeros(20))
    assert abs(u_short - u_rest) < 1e-9 < 0.01 * abs(u_long - u_rest)
    with pytest.raises(ValueError, match="preview_tail"):
        NMPCSettings(preview_tail=-0.1)


def test_cost_schedule_moves_as_the_smooth_and_the_rough_nmpc_at_its_ends(setup):
    """A scheduled NMPC moves as the NMPC of its gentle cost at blend 0 and as the NMPC of its rough-road
    cost at blend 1 (stage weights, terminal weight and fallback gain blended alike); on a rough road the
    blend rises; a schedule needs the real-time iteration and the same weighted outputs."""
    plant, c = setup
    rough = {"limits": {"body_acc": 1.0, "susp_travel": 0.0316, "tyre_force_dyn": 3162.0}, "command_limit": 1.0}
    sc = CostSchedule(**rough, travel_lo=0.006, travel_hi=0.015, attack=0.05)
    kw = dict(plant=plant, dt=1e-3)
    K = NonlinearMPC(**kw, limits=c["limits"], command_limit=c["command_limit"], schedule=sc)
    smooth = NonlinearMPC(**kw, limits=c["limits"], command_limit=c["command_limit"])
    hard = NonlinearMPC(**kw, **rough)
    x = plant.reference.x.copy()
    x[plant.state_index("v_body")] += 0.05
    x[plant.state_index("spring_ext")] += 0.01
    z0 = K._z0(x)
    for blend, ref in ((0.0, smooth), (1.0, hard)):
        K.reset()                               # no plan from the last solve: both start from the same guess
        K._blend = blend
        u, st = K.solve(z0)
        assert st["success"] and u == pytest.approx(ref.solve(z0)[0], rel=1e-9)
        assert np.allclose((1 - blend) * K._K + blend * K._K_rough, ref._K, rtol=1e-12)
    res = simulate(plant, K, bump(0.08, speed=30 / 3.6, length=2.0, duration=1.0), engine="python")
    assert 0.2 < K.info["blend_mean"] <= 1.0 and res.info["mpc_fallbacks"] == 0
    with pytest.raises(ValueError, match="real-time iteration"):
        NonlinearMPC(**kw, limits=c["limits"], schedule=sc, settings=NMPCSettings(solver="ipopt"))
    with pytest.raises(ValueError, match="same outputs"):
        NonlinearMPC(**kw, limits={"body_acc": 1.0, "susp_travel": 0.01}, schedule=sc)
    with pytest.raises(ValueError, match="preview beyond the horizon"):
        NonlinearMPC(**kw, limits=c["limits"], schedule=sc, preview=True, settings=NMPCSettings(preview_tail=0.1))
