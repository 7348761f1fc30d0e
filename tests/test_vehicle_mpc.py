"""The full vehicle's constrained MPC: without active constraints it is the LQ-optimal controller for the road it
knows (the LQR, the wheelbase-preview LQR), it knows the road a real car would, and its travel budget holds on
the nonlinear car where the LQRs of its weights break it."""

import numpy as np
import pytest

from hasctl.cli import main
from hasctl.model.parameters import CORNERS, saloon
from hasctl.model.roads import parse_vehicle_road, two_track
from hasctl.registry import vehicle_choices, vehicle_design
from hasctl.studies.evaluate import evaluate
from hasctl.synthesis.vehicle import centralised_lqr, preview_lqr
from hasctl.synthesis.vehicle_mpc import VehicleMPC, VehicleMPCSettings, vehicle_mpc

LIM = {"seat_acc": 1.0, "heave_acc": 1.0, "pitch_acc": 0.77, "roll_acc": 1.33,
       **{f"susp_travel_{c}": 0.0178 for c in CORNERS}, **{f"tyre_force_dyn_{c}": 3162.0 for c in CORNERS}}


@pytest.fixture(scope="module")
def v():
    return saloon()


def test_unconstrained_moves_are_the_lqr_and_the_preview_lqr(v):
    """Tomizuka's LQ preview: with the rear wheels' road known for the wheelbase delay and nothing beyond, the
    horizon plus the terminal cost's preview term give the augmented DARE's move exactly."""
    ts = 5e-3
    s = VehicleMPCSettings(ts=ts, preview="wheelbase", min_speed=60 / 3.6)
    q = VehicleMPC(v, limits=LIM, command_limit=3.16, dt=ts, settings=s).problem
    rng = np.random.default_rng(4)
    plant = q.plant
    x = plant.reference.x + 1e-3 * rng.standard_normal(len(plant.state_names)) * np.asarray(plant.state_scale)
    K = centralised_lqr(v, limits=LIM, command_limit=3.16, dt=ts)
    u_lqr = -K.info["gain"] @ (x - plant.reference.x)
    assert np.abs(u_lqr).max() > 1e-3
    assert np.allclose(q.unconstrained_move(q.x0(x)), u_lqr, rtol=0, atol=1e-7 * np.abs(u_lqr).max())
    P = preview_lqr(v, limits=LIM, command_limit=3.16, dt=ts, speed=60 / 3.6)
    d = P.d
    assert q.moves > d                              # the tail holds the whole delay
    r = 0.1 * rng.standard_normal((2, d))           # the registers: the rear wheels' road for the next d moves
    w = np.zeros((q.moves, 4))
    w[:d, 2], w[:d, 3] = r
    u_prev = -P.Kx @ (x - P.x0) - P.Kr[0] @ r[0] - P.Kr[1] @ r[1]
    u_mpc = q.unconstrained_move(q.x0(x), w)
    assert np.abs(u_mpc - u_lqr).max() > 1e-3      # the preview moves it
    assert np.allclose(u_mpc, u_prev, rtol=0, atol=1e-7 * np.abs(u_prev).max())


@pytest.mark.parametrize("kind", ["wheelbase", "sensor"])
def test_the_controller_knows_what_the_car_would(v, kind):
    """The rear wheels' road is the front wheels' measured road the wheelbase delay earlier; the front wheels'
    own road ahead only a look-ahead sensor sees, and only within its range."""
    dt = 1e-3
    s = VehicleMPCSettings(ts=2e-3, preview=kind, sensor_range=0.05)
    mpc = VehicleMPC(v, limits=LIM, command_limit=3.16, dt=dt, settings=s)
    road = two_track("C", speed=40 / 3.6, duration=1.0, seed=5, track=v.track_front, wheelbase=v.wheelbase)
    mpc.reset()
    mpc.set_road(road)
    D = int(round(v.wheelbase / (road.speed * dt)))
    nx = len(mpc.problem.plant.state_names)
    k = 300
    for j in range(k + 1):                          # the measured front road velocities up to sample k
        m = np.concatenate([mpc.problem.plant.reference.x, road.velocity[j, :2]])
        mpc._front[j] = m[nx:]
    mpc._k = k + 1
    w = mpc.known_road(k)
    e, moves = mpc.every, mpc.problem.moves
    rear = np.array([road.velocity[k + i - D, :2] if k + i - D <= k + (int(0.05 / dt) if kind == "sensor" else 0)
                     else np.zeros(2) for i in range(moves * e)]).reshape(moves, e, 2).mean(axis=1)
    assert np.allclose(w[:, 2:], rear)
    ahead = 50 if kind == "sensor" else 0
    front = np.array([road.velocity[k + i, :2] if i <= ahead else np.zeros(2)
                      for i in range(moves * e)]).reshape(moves, e, 2).mean(axis=1)
    assert np.allclose(w[:, :2], front)


def test_the_travel_budget_holds_over_a_large_bump(v):
    """A 12 cm bump under both tracks at 30 km/h: the LQR of the same weights runs past the budget (and its
    preview twin too), the MPC holds it with no fallback, and its own unconstrained twin does not."""
    road = parse_vehicle_road("bump:0.12:1.0", speed=30 / 3.6, duration=2.0, track=v.track_front,
                              wheelbase=v.wheelbase)
    budget = 0.8 * 0.5 * v.corner.stroke
    lqr = evaluate(vehicle_design("lqr-vehicle", v), road)
    d = vehicle_design("mpc-wheelbase-preview", v)
    mpc = evaluate(d, road)
    w = vehicle_choices()["sets"][v.name]["lqr-vehicle"]
    free = evaluate(vehicle_mpc(v, limits=w["limits"], command_limit=w["command_limit"],
                                settings=VehicleMPCSettings(travel_budget=10.0), name="free"), road)
    info = d.controller.info
    assert info["fallbacks"] == 0 and info["active"] > 0 and info["kkt_max"] < 1e-6
    assert lqr.metrics["susp_travel_peak"] > budget + 0.01
    assert free.metrics["susp_travel_peak"] > budget + 0.002
    assert mpc.metrics["susp_travel_peak"] < budget + 0.001
    assert not any("stop" in x or "cavitation" in x for x in mpc.warnings)


def test_preview_calms_the_car_on_an_iso_road(v):
    road = two_track("C", speed=60 / 3.6, duration=3.0, seed=2, track=v.track_front, wheelbase=v.wheelbase)
    ev = {n: evaluate(vehicle_design(n, v), road) for n in ("lqr-vehicle", "mpc-wheelbase-preview", "mpc-lookahead")}
    r = {n: e.ratios["seat_acc_rms"] for n, e in ev.items()}
    assert r["mpc-wheelbase-preview"] < 0.95 * r["lqr-vehicle"]
    assert r["mpc-lookahead"] < 0.85 * r["mpc-wheelbase-preview"]
    for n in ("mpc-wheelbase-preview", "mpc-lookahead"):
        assert ev[n].design.controller.info["fallbacks"] == 0


def test_bad_settings_and_roads_get_one_line_errors(v, capsys):
    with pytest.raises(ValueError, match="preview: 'front'; allowed: none, wheelbase, sensor"):
        VehicleMPCSettings(preview="front")
    with pytest.raises(ValueError, match="horizon"):
        VehicleMPCSettings(horizon=0)
    mpc = VehicleMPC(v, limits=LIM, settings=VehicleMPCSettings(preview="wheelbase"))
    other = two_track("C", speed=60 / 3.6, duration=0.5, seed=2, track=v.track_front, wheelbase=3.0)
    with pytest.raises(ValueError, match="wheelbase 3 m is not the car's 2.6 m"):
        mpc.set_road(other)
    with pytest.raises(ValueError, match=f"must be {mpc.problem.moves} x 4"):
        mpc.problem.qp(np.zeros(26), np.zeros((3, 4)))
    assert main(["simulate", "--vehicle", "full", "--design", "mpc-lookahead", "--road", "iso8608:C",
                 "--duration", "0.3", "--json"]) == 0
    assert '"seat_acc_rms"' in capsys.readouterr().out
