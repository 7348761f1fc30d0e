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


def test_the_preview_tail_holds_the_roads_direct_cost_terms(v, monkeypatch):
    """The saloon's design model has no direct terms, so give its weighted outputs random ones (``Dz`` on the
    valves, ``Dw`` on the roads) and hold the unconstrained move to the DARE on the model augmented with a
    register per road: the tail's ``direct`` term is what makes them agree."""
    import hasctl.synthesis.vehicle as hv
    import hasctl.synthesis.vehicle_mpc as vm
    from hasctl.synthesis.lq import dlqr

    rng = np.random.default_rng(0)
    orig, store = hv.bryson_cost, {}

    def with_direct_terms(Gd, limits, cl):
        lq = orig(Gd, limits, cl)
        Cz, W = lq["Cz"], lq["W"]
        sc = np.sqrt(1 / np.diag(W))[:, None]
        Dz, Dw = (0.3 * rng.standard_normal((Cz.shape[0], 4)) * sc for _ in range(2))
        A, B = np.asarray(Gd.A), np.asarray(Gd.B)
        Q = Cz.T @ W @ Cz
        Q = 0.5 * (Q + Q.T) + 1e-12 * np.trace(Q) * np.eye(A.shape[0])
        R = np.eye(4) / cl ** 2 + Dz.T @ W @ Dz
        K, P, _ = dlqr(A, B[:, :4], Q, R, Cz.T @ W @ Dz)
        store.update(lq, Dz=Dz, Dw=Dw, A=A, B=B, cl=cl)
        return dict(lq, Dz=Dz, Dw=Dw, R=R, N=Cz.T @ W @ Dz, K=np.asarray(K), P=np.asarray(P))

    monkeypatch.setattr(hv, "bryson_cost", with_direct_terms)
    s = VehicleMPCSettings(ts=5e-3, preview="wheelbase", min_speed=60 / 3.6)
    q = vm.VehicleMPCProblem(v, limits=LIM, command_limit=3.16, settings=s)
    A, B, Cz, Dz, Dw, W = (store[k] for k in ("A", "B", "Cz", "Dz", "Dw", "W"))
    n, d = A.shape[0], 31
    na = n + 4 * d
    Aa, Cza = np.zeros((na, na)), np.zeros((Cz.shape[0], na))
    Aa[:n, :n], Cza[:, :n] = A, Cz
    e0 = np.eye(1, d)
    for j in range(4):                                # w_j(k) is register j's oldest entry
        r = slice(n + j * d, n + (j + 1) * d)
        Aa[:n, r], Aa[r, r], Cza[:, r] = B[:, [4 + j]] @ e0, np.eye(d, k=1), Dw[:, [j]] @ e0
    Ba = np.vstack([B[:, :4], np.zeros((4 * d, 4))])
    Q = Cza.T @ W @ Cza
    Q = 0.5 * (Q + Q.T) + 1e-12 * np.trace(Q) * np.eye(na)
    Ka = np.asarray(dlqr(Aa, Ba, Q, np.eye(4) / store["cl"] ** 2 + Dz.T @ W @ Dz, Cza.T @ W @ Dz)[0])
    x0, reg = 1e-3 * rng.standard_normal(n), 0.1 * rng.standard_normal((4, d))
    w = np.zeros((q.moves, 4))
    w[:d] = reg.T
    u_aug = -Ka @ np.r_[x0, reg.ravel()]
    err = np.abs(q.unconstrained_move(x0, w) - u_aug).max()
    assert err < 1e-6 * np.abs(u_aug).max()
    tail = vm.preview_tail
    monkeypatch.setattr(vm, "preview_tail", lambda *a, direct=None: tail(*a))      # without the direct term
    err0 = np.abs(vm.VehicleMPCProblem(v, limits=LIM, command_limit=3.16, settings=s).unconstrained_move(x0, w)
                  - u_aug).max()
    assert err0 > 100 * err


@pytest.mark.parametrize("kind", ["wheelbase", "sensor"])
def test_the_controller_knows_what_the_car_would(v, kind):
    """Run sample by sample as the loop does: the rear wheels' road the controller knows is the road under them
    (the front wheels' measured road, the wheelbase delay earlier); the front wheels' own road ahead only a
    look-ahead sensor sees, and only within its range."""
    mpc = VehicleMPC(v, limits=LIM, command_limit=3.16, dt=1e-3,
                     settings=VehicleMPCSettings(ts=1e-3, horizon=5, preview=kind, sensor_range=0.05))
    road = two_track("C", speed=40 / 3.6, duration=2.0, seed=5, track=v.track_front, wheelbase=v.wheelbase)
    mpc.reset()
    mpc.set_road(road)
    seen, known = {}, mpc.known_road
    mpc.known_road = lambda k: seen.setdefault(k, known(k))
    x = mpc.problem.plant.reference.x
    for j in range(401):
        mpc.step(road.t[j], np.concatenate([x, road.velocity[j, :2]]))
    k, D = 400, mpc._delay
    assert D == 234                                   # 2.6 m at 40 km/h, 1 ms samples
    w, truth = seen[k], road.velocity[k:k + len(seen[k])]
    ahead = 50 if kind == "sensor" else 0
    rear = D + ahead + 1                              # samples of the rear wheels' road it knows
    assert np.allclose(w[:rear, 2:], truth[:rear, 2:], rtol=0, atol=1e-12) and not np.any(w[rear:, 2:])
    assert np.allclose(w[:ahead + 1, :2], truth[:ahead + 1, :2], rtol=0, atol=1e-12) and not np.any(w[ahead + 1:, :2])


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
