"""The full vehicle against closed forms: static loads, the quarter car it decouples into, its ride frequencies,
the shared supply's droop, the power balance; its two-track roads; its CLI."""

import dataclasses
import json
import casadi as ca
import numpy as np
import pytest
import scipy.linalg
import scipy.signal

import hasctl
from hasctl.cli import main
from hasctl.model.parameters import CORNERS, decoupled, saloon
from hasctl.model.power import HYDRAULIC_LOSSES
from hasctl.model.vehicle import warp_free, warp_weights
from hasctl.roads import both_tracks, bump, isotropic_coherence, iso8608, parse_vehicle_road, two_track


@pytest.fixture(scope="module")
def car():
    return hasctl.FullVehicle(saloon())


def _resp(G, inputs, output, s):
    """``sum over inputs`` of G's response from each to ``output`` at the complex frequency ``s``."""
    A, B, C, D = (np.asarray(M) for M in (G.A, G.B, G.C, G.D))
    ii = [list(G.input_labels).index(n) for n in inputs]
    o = list(G.output_labels).index(output)
    return C[o] @ np.linalg.solve(s * np.eye(len(A)) - A, B[:, ii].sum(1)) + D[o, ii].sum()


@pytest.mark.parametrize("layout", ["shared", "per-corner"])
def test_static_loads_follow_the_centre_of_gravity(layout):
    v = dataclasses.replace(saloon(), supply_layout=layout)
    car = hasctl.FullVehicle(v)
    op = car.reference
    assert op.residual < 1e-9
    p = v.corner
    w = warp_weights(v)
    assert abs(sum(w[c] * (op.state(f"spring_ext_{c}") + op.state(f"tyre_ext_{c}")) for c in CORNERS)) < 1e-12
    for c in CORNERS:
        load = v.static_load(c)                       # M g b / (2 L) at the front, M g a / (2 L) at the rear
        assert op.state(f"spring_ext_{c}") == pytest.approx(-load / p.spring_stiffness, rel=1e-9, abs=1e-12)
        assert -p.tyre_stiffness * op.state(f"tyre_ext_{c}") == pytest.approx(load + p.unsprung_mass * p.gravity,
                                                                                rel=1e-9)
        # the cylinder sits mid-stroke at every corner, balanced chambers at null
        assert op.state(f"spring_ext_{c}") == pytest.approx(car.corner_params[c].cylinder_reference_extension,
                                                              abs=1e-9)
        assert abs(op.state(f"p_a_{c}") - op.state(f"p_b_{c}")) < 1.0
    assert v.static_load("fl") / v.static_load("rl") == pytest.approx(v.cg_to_rear_axle / v.cg_to_front_axle)
    assert np.allclose(op.y[[car.output_names.index(n) for n in ("heave_acc", "pitch_acc", "roll_acc")]], 0.0)


def test_decoupled_corners_are_their_quarter_cars():
    """Dynamic index 1 and roll inertia m (t/2)^2, a supply per corner: on a road the same under both
    tracks each corner's response is the quarter car's with that corner's body mass, to round-off."""
    v = decoupled()
    car = hasctl.FullVehicle(v)
    G = car.linearize()
    for front, rear in (("fl", "rl"), ("rl", "fl")):
        side = front[0]
        inputs = [f"road_velocity_{side}l", f"road_velocity_{side}r"]
        Q = hasctl.HydraulicSuspension(v.corner_params(front)).linearize()
        for s in 2j * np.pi * np.logspace(-0.5, 1.7, 9):
            for full, quarter in (("susp_travel", "susp_travel"), ("body_acc", "body_acc"),
                                  ("tyre_force_dyn", "tyre_force_dyn"), ("actuator_force", "actuator_force")):
                a = _resp(G, inputs, f"{full}_{front}", s)
                b = _resp(Q, ["road_velocity"], quarter, s)
                assert abs(a - b) <= 1e-6 * abs(b)
            # the other axle does not move
            assert abs(_resp(G, inputs, f"susp_travel_{rear}", s)) < 1e-9 * abs(_resp(Q, ["road_velocity"],
                                                                                      "susp_travel", s))
    # and the valve of one corner drives its quarter car (the other side's valve drives the other corner)
    Q = hasctl.HydraulicSuspension(v.corner_params("fl")).linearize()
    for s in 2j * np.pi * np.array([0.5, 3.0, 20.0]):
        a = _resp(G, ["valve_command_fl", "valve_command_fr"], "susp_travel_fl", s)
        b = _resp(Q, ["valve_command"], "susp_travel", s)
        assert abs(a - b) <= 1e-6 * abs(b)


def test_ride_frequencies_match_the_closed_forms():
    """With tyres rigid against the springs the body's bounce and pitch frequencies are those of the 2-DOF
    body on its springs (Gillespie ch. 5), its roll frequency sqrt(k_phi / I_x); a pitch inertia away from
    m a b and anti-roll bars make it non-trivial."""
    base = saloon()
    corner = dataclasses.replace(base.corner, tyre_stiffness=1e10, damping=0.0)
    v = dataclasses.replace(base, corner=corner, pitch_inertia=1.3 * base.pitch_inertia, anti_roll_front=2.0e4,
                            anti_roll_rear=0.8e4, track_rear=1.45)
    plant = hasctl.PassiveVehicle(v)
    Gr, _, _ = warp_free(plant.linearize(), plant)
    f = np.sort(np.abs(np.linalg.eigvals(Gr.A))) / (2 * np.pi)
    body = f[f < 5.0][::2]              # the conjugate pairs' magnitudes
    m, a, b, k = v.body_mass, v.cg_to_front_axle, v.cg_to_rear_axle, corner.spring_stiffness
    kf = kr = 2 * k
    K = np.array([[kf + kr, kr * b - kf * a], [kr * b - kf * a, kf * a ** 2 + kr * b ** 2]])
    M = np.diag([m, v.pitch_inertia])
    bounce_pitch = np.sqrt(scipy.linalg.eigvalsh(K, M)) / (2 * np.pi)
    k_roll = k * (v.track_front ** 2 + v.track_rear ** 2) / 2 + v.anti_roll_front + v.anti_roll_rear
    roll = np.sqrt(k_roll / v.roll_inertia) / (2 * np.pi)
    expected = np.sort(np.r_[bounce_pitch, roll])
    assert np.allclose(body, expected, rtol=1e-4)
    # the warp-free model lost exactly the warp's zero eigenvalue
    ev = np.abs(np.linalg.eigvals(plant.linearize().A))
    assert np.sum(ev < 1e-6) == 1 and np.min(np.abs(np.linalg.eigvals(Gr.A))) > 1.0


def test_shared_supply_droops_at_every_corner(car):
    """One corner's extra flow lowers the shared supply at every valve by the relief valve's closed form
    dp = -dq / (factor x gradient); with a supply per corner the others do not move."""
    v = car.params
    sig = lambda op: dict(zip(car.signal_names, np.asarray(car.signals(op.x, op.u)).ravel()))  # noqa: E731
    s0, s1 = sig(car.reference), sig(car.equilibrium(valve_command_fl=0.05))
    dq = sum(s1[f"q_supply_{c}"] - s0[f"q_supply_{c}"] for c in CORNERS)
    assert dq > 5e-5                                       # the open valve draws 0.1 L/s more
    droop = -dq / (v.supply_flow_factor * v.corner.relief_flow_gradient)
    assert s1["p_supply"] - s0["p_supply"] == pytest.approx(droop, rel=1e-3)
    for c in ("fr", "rl", "rr"):
        assert s1[f"p_valve_{c}"] - s0[f"p_valve_{c}"] == pytest.approx(droop, rel=1e-3)
    own = hasctl.FullVehicle(dataclasses.replace(v, supply_layout="per-corner"))
    a, b = own.reference, own.equilibrium(valve_command_fl=0.05)
    assert b.state("p_supply_fl") - a.state("p_supply_fl") < -5e4
    for c in ("fr", "rl", "rr"):
        assert abs(b.state(f"p_supply_{c}") - a.state(f"p_supply_{c}")) < 1e-3


@pytest.mark.parametrize("layout", ["shared", "per-corner"])
def test_power_balance_closes_at_every_state(layout):
    car = hasctl.FullVehicle(dataclasses.replace(saloon(), supply_layout=layout))
    rng = np.random.default_rng(3)
    x0 = car.reference.x
    scale = np.asarray(car.state_scale)
    for _ in range(10):
        x = x0 + 0.02 * scale * rng.standard_normal(len(x0))
        u = np.r_[rng.uniform(-0.5, 0.5, 4), rng.normal(0, 0.3, 4)]
        s = dict(zip(car.signal_names, np.asarray(car.signals(x, u)).ravel()))
        out = sum(s[k] for k in HYDRAULIC_LOSSES) + s["hydraulic_storage_rate"] + s["actuator_power"]
        assert out == pytest.approx(s["pump_power"], rel=1e-9, abs=1e-6)
        src, diss, stores = (np.asarray(v).ravel() for v in car.power(x, u))
        # the whole bond graph: sources = dissipation + dH/dt
        xs = ca.SX.sym("x", len(x))
        H = ca.Function("H", [xs], [ca.sum1(car.power(xs, u)[2])])
        dH = float(ca.Function("dH", [xs], [ca.jacobian(H(xs), xs)])(x) @ np.asarray(car.rhs(x, u)).ravel())
        assert src.sum() == pytest.approx(diss.sum() + dH, rel=1e-9, abs=1e-6)


def test_warp_free_model_keeps_warp_free_responses(car):
    """The same road under all four wheels has no warp: the warp-free model's responses equal the full model's."""
    G = car.linearize()
    Gr, T, Tp = warp_free(G, car)
    roads = [f"road_velocity_{c}" for c in CORNERS]
    for s in 2j * np.pi * np.array([0.7, 2.0, 11.0]):
        for out in ("heave_acc", "susp_travel_rr", "tyre_force_dyn_fl"):
            a, b = _resp(G, roads, out, s), _resp(Gr, roads, out, s)
            assert abs(a - b) <= 1e-9 * abs(a)
    # T^+ reads the warp-free states off any state: the identity through T, zero on a twist of the four tyres
    scale = np.asarray(car.state_scale)
    twist = np.zeros(len(car.state_names))
    for c, w in warp_weights(car.params).items():
        twist[car.state_index(f"tyre_ext_{c}")] = 1.0 / w / scale[car.state_index(f"tyre_ext_{c}")]
    assert np.linalg.norm(Tp @ twist) < 1e-9 * np.linalg.norm(twist)
    assert np.allclose(Tp @ T, np.eye(Gr.nstates), atol=1e-9)
    with pytest.raises(ValueError, match="not the"):
        warp_free(hasctl.PassiveVehicle(saloon()).linearize(), car)


def test_centralised_gain_leaves_the_road_twist_alone(car):
    """A road twist taken up by the four tyres alike leaves the LQR's commands as they were (it reads the state
    through T^+), and every corner is treated alike (no corner's tyre is special)."""
    from hasctl.synthesis.vehicle import centralised_lqr

    lim = {**{f"body_acc_{c}": 1.0 for c in CORNERS}, **{f"susp_travel_{c}": 0.01 for c in CORNERS}}
    K = centralised_lqr(car.params, limits=lim)
    twist = np.zeros(len(car.state_names))
    for c, w in warp_weights(car.params).items():
        twist[car.state_index(f"tyre_ext_{c}")] = 1e-3 / w        # 1 mm of tyre deflection per unit weight
    D = np.abs(K.D)
    assert np.linalg.norm(K.D @ twist) < 1e-9 * np.linalg.norm(K.D) * np.linalg.norm(twist)
    # the front left and front right valves' gains on their own tyre are mirror images
    fl, fr = (car.state_index(f"tyre_ext_{c}") for c in ("fl", "fr"))
    assert D[0, fl] == pytest.approx(D[1, fr], rel=1e-3) and D[0, fl] > 0


def test_vehicle_parameters_reject_bad_values():
    with pytest.raises(ValueError, match="VehicleParameters.cg_to_front_axle"):
        dataclasses.replace(saloon(), cg_to_front_axle=3.0)
    with pytest.raises(ValueError, match="VehicleParameters.supply_layout"):
        dataclasses.replace(saloon(), supply_layout="two")
    with pytest.raises(ValueError, match="VehicleParameters.roll_inertia"):
        dataclasses.replace(saloon(), roll_inertia=-1.0)
    ls = dataclasses.replace(saloon().corner, supply="load-sensing")
    with pytest.raises(ValueError, match="load-sensing"):
        dataclasses.replace(saloon(), corner=ls)
    with pytest.raises(TypeError, match="VehicleParameters"):
        hasctl.FullVehicle(hasctl.parameters.upgraded())


# --- roads ----------------------------------------------------------------------------------------------------

def test_two_track_road_has_the_isotropic_coherence_and_the_wheelbase_delay():
    speed, track = 20.0, 1.5
    r = two_track("C", speed=speed, duration=200.0, seed=4, track=track, wheelbase=2.6, dt=2e-3)
    left = iso8608("C", speed=speed, duration=200.0, seed=4, dt=2e-3)
    assert np.allclose(r.height[:, 0], left.height, atol=1e-12)
    assert np.allclose(np.cumsum(r.velocity[:-1], axis=0) * r.dt, r.height[1:] - r.height[0], atol=1e-12)
    # each track has the ISO PSD line by line: the same amplitude on every line, so the same variance
    spec = [np.abs(np.fft.rfft(r.height[:-1, i])) for i in (0, 1)]
    assert np.allclose(spec[1], spec[0], rtol=1e-9, atol=1e-12 * spec[0].max())
    f, coh = scipy.signal.coherence(r.height[:, 0], r.height[:, 1], fs=1 / r.dt, nperseg=4096)
    expected = isotropic_coherence(f / speed, track) ** 2
    band = (f / speed > 0.02) & (f / speed < 0.5)
    assert np.mean(np.abs(coh[band] - expected[band])) < 0.06
    low, high = ((f / speed > lo) & (f / speed < hi) for lo, hi in ((0.03, 0.05), (0.4, 0.6)))
    assert coh[low].mean() == pytest.approx(expected[low].mean(), abs=0.05)       # about 0.78: long waves in common
    assert coh[high].mean() < 0.05                                                  # short waves independent
    # the rear wheels meet the front wheels' road 0.13 s later (an exact phase shift of the periodic record)
    k = int(round(2.6 / speed / r.dt))
    assert np.allclose(r.height[k:, 2], r.height[:-k, 0], atol=1e-12)
    assert np.allclose(r.height[k:, 3], r.height[:-k, 1], atol=1e-12)


def test_one_sided_bump_and_parse_errors():
    r = parse_vehicle_road("bump-left:0.05", speed=10.0, duration=1.5, track=1.5, wheelbase=2.6)
    assert r.height[:, 0].max() == pytest.approx(0.05) and np.all(r.height[:, 1] == 0) and np.all(r.height[:, 3] == 0)
    assert r.height[:, 2].max() == pytest.approx(0.05, rel=1e-3)
    assert np.argmax(r.height[:, 2]) - np.argmax(r.height[:, 0]) == pytest.approx(260, abs=1)
    both = both_tracks(bump(0.05, speed=10.0, duration=1.5), wheelbase=2.6)
    assert np.allclose(both.height[:, 0], both.height[:, 1])
    for bad in ("bump-left", "hill:3", "iso8608:Z", ""):
        with pytest.raises(ValueError, match="road spec|road class"):
            parse_vehicle_road(bad, speed=10.0, duration=1.5, track=1.5, wheelbase=2.6)


# --- CLI --------------------------------------------------------------------------------------------------------

def test_cli_linearize_full_vehicle(capsys):
    assert main(["linearize", "--vehicle", "full", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["vehicle"] == "full" and obj["params"] == "saloon" and obj["supply_layout"] == "shared"
    assert len(obj["A"]) == len(obj["state_names"]) == 52 and "heave_acc" in obj["output_names"]
    assert abs(obj["warp_eigenvalue"]) < 1e-8
    assert any(3.0 < m["frequency_hz"] < 5.0 for m in obj["modes"])
    for args, msg in ((("--vehicle", "full", "--params", "upgraded"), "quarter-car set"),
                      (("--params", "saloon"), "full-vehicle set"),
                      (("--supply-layout", "shared"), "needs --vehicle full"),
                      (("--vehicle", "full", "--reduce", "4"), "quarter car")):
        assert main(["linearize", *args]) == 2
        out, err = capsys.readouterr()
        assert msg in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err and out == ""


# --- closed loops on the nonlinear full vehicle -------------------------------------------------------------------

LQR = {"body_acc": 1.0, "susp_travel": 0.01, "tyre_force_dyn": 3162.278}


def test_decoupled_car_runs_as_its_quarter_cars():
    """The nonlinear decoupled car on a road the same under both tracks, each corner with its quarter car's LQR:
    every corner's run is its quarter car's (the same ROS2 step, to round-off)."""
    from hasctl.synthesis.lq import bryson_lqr
    from hasctl.synthesis.vehicle import decentralised_lqr

    v = decoupled()
    road = both_tracks(iso8608("C", speed=60 / 3.6, duration=2.0, seed=5), wheelbase=v.wheelbase)
    res = hasctl.simulate(hasctl.FullVehicle(v), decentralised_lqr(v, limits=LQR, command_limit=10.0), road)
    assert res.info["engine"] == "fused" and not res.warnings
    for c in ("fl", "rl"):
        q = hasctl.HydraulicSuspension(v.corner_params(c))
        rq = hasctl.simulate(q, bryson_lqr(q, dt=1e-3, limits=LQR, command_limit=10.0), road.track(c))
        for full, quarter in (("susp_travel", "susp_travel"), ("tyre_force_dyn", "tyre_force_dyn"),
                              ("p_a", "p_a")):
            a, b = res.output(f"{full}_{c}"), rq.output(quarter)
            assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b))
        assert res.metrics[f"body_acc_rms_{c}"] == pytest.approx(rq.metrics["body_acc_rms"], rel=1e-9)
        assert res.metrics[f"tyre_load_rms_rel_{c}"] == pytest.approx(rq.metrics["tyre_load_rms_rel"], rel=1e-9)


def test_centralised_lqr_is_the_quarter_cars_lqr_on_the_decoupled_car():
    """With the quarter car's weights at every corner the centralised LQR's cost is the four quarter cars'
    costs: on the decoupled car and a road the same under both tracks it rides as the decentralised one."""
    from hasctl.synthesis.vehicle import centralised_lqr, decentralised_lqr

    v = decoupled()
    per_corner = {f"{k}_{c}": val for k, val in LQR.items() for c in CORNERS}
    road = both_tracks(iso8608("C", speed=60 / 3.6, duration=2.0, seed=5), wheelbase=v.wheelbase)
    car = hasctl.FullVehicle(v)
    a = hasctl.simulate(car, decentralised_lqr(v, limits=LQR, command_limit=10.0), road).metrics
    b = hasctl.simulate(car, centralised_lqr(v, limits=per_corner, command_limit=10.0), road).metrics
    for k in ("body_acc_rms_fl", "body_acc_rms_rl", "susp_travel_rms_fl", "tyre_load_rms_rel_rr"):
        assert b[k] == pytest.approx(a[k], rel=2e-3)


def test_sparse_lu_matches_a_dense_solve_on_the_vehicle_step_matrix(car):
    from hasctl.simulation.integrators import GAMMA, sparse_lu_solver

    n = len(car.state_names)
    scale = ca.DM(car.state_scale)
    z, u = ca.SX.sym("z", n), ca.SX.sym("u", 8)
    M = ca.SX.eye(n) - GAMMA * 1.25e-4 * ca.jacobian(car.rhs(scale * z, u) / scale, z)
    b = ca.SX.sym("b", n)
    F = ca.Function("F", [z, u, b], [sparse_lu_solver(M)(b), M])
    rng = np.random.default_rng(1)
    for _ in range(5):
        zz = car.reference.x / np.asarray(car.state_scale) + 0.05 * rng.standard_normal(n)
        bb = rng.standard_normal(n)
        x, Mv = (np.asarray(v) for v in F(zz, 0.3 * rng.standard_normal(8), bb))
        assert np.linalg.norm(x.ravel() - np.linalg.solve(Mv, bb)) <= 1e-12 * np.linalg.norm(x)
    assert F.n_instructions() < 12000         # a dense solve of the same matrix takes about 1e5


def test_vehicle_metrics_and_evaluation():
    from hasctl.simulation.metrics import METRIC_UNITS, VEHICLE_METRICS
    from hasctl.studies.evaluate import evaluate
    from hasctl.synthesis.vehicle import vehicle_passive

    v = saloon()
    road = parse_vehicle_road("bump-left:0.04", speed=10.0, duration=1.5, track=v.track_front, wheelbase=v.wheelbase)
    ev = evaluate(vehicle_passive(v, name="passive-again"), road)
    m = ev.metrics
    assert set(VEHICLE_METRICS) <= set(m) and all(k in METRIC_UNITS for k in m)
    assert all(r == pytest.approx(1.0) for k, r in ev.ratios.items() if ev.passive[k])      # the same car twice
    # a bump under the left wheels only rolls the car, and the left corners travel more than the right
    assert m["roll_acc_rms"] > 0.1 and m["susp_travel_rms_fl"] > 3 * m["susp_travel_rms_fr"]
    assert m["susp_travel_rms"] == max(m[f"susp_travel_rms_{c}"] for c in CORNERS)
    with pytest.raises(ValueError, match="VehicleRoad"):
        evaluate(vehicle_passive(v), bump(0.04, speed=10.0, duration=1.0))
    with pytest.raises(ValueError, match="VehicleParameters"):
        hasctl.Design(name="x", controller=None, params=hasctl.parameters.upgraded(), plant="passive-vehicle")


def test_cli_lists_the_vehicle_designs(capsys):
    assert main(["designs", "--vehicle", "full", "--json"]) == 0
    names = [d["name"] for d in json.loads(capsys.readouterr().out)["designs"]]
    assert names == ["passive", "valve-closed", "lqr-decentralised", "lqr-vehicle", "lqr-wheelbase-preview",
                     "mpc-wheelbase-preview", "mpc-lookahead", "hinf-ls-modal"]


def test_cli_simulate_full_vehicle(capsys):
    argv = ["simulate", "--vehicle", "full", "--design", "lqr-decentralised", "--road", "iso8608:C", "--duration", "2",
            "--seed", "3", "--json"]
    assert main(argv) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["vehicle"] == "full" and obj["params"] == "saloon"
    for k in ("heave_acc_rms", "pitch_acc_rms", "roll_acc_rms", *(f"susp_travel_rms_{c}" for c in CORNERS),
              *(f"tyre_load_rms_rel_{c}" for c in CORNERS), "pump_power_mean"):
        assert k in obj["metrics"] and k in obj["units"]
    assert 0.3 < obj["ratios"]["heave_acc_rms"] < 1.0          # the corners' LQRs calm the body's heave
    assert obj["metrics"]["pump_power_mean"] > 4 * 10e3          # four corners' worth of fixed pump at the relief
    for args, msg in ((("--design", "lqr"), "no full-vehicle design"),
                      (("--design", "passive", "--fault", "pump-loss@1"), "--fault"),
                      (("--design", "passive", "--road", "hill:3"), "road spec")):
        assert main(["simulate", "--vehicle", "full", "--duration", "1", *args]) == 2
        out, err = capsys.readouterr()
        assert msg in err and len(err.strip().splitlines()) == 1 and out == ""


def test_vehicle_report_page(tmp_path, capsys):
    assert main(["report", "--vehicle", "full", "--designs", "lqr-decentralised", "--out", str(tmp_path)]) == 0
    assert "vehicle.html" in capsys.readouterr().out
    html = (tmp_path / "vehicle.html").read_text()
    assert html.count("<svg") == 4                       # corners, PSDs, the bump, the supply
    for text in ("lqr-decentralised", "heave", "demand over the pump", "travel rr", "shared supply"):
        assert text in html
    assert main(["report", "--vehicle", "full", "--designs", "lqr", "--out", str(tmp_path / "x")]) == 2
    assert "unknown full-vehicle design" in capsys.readouterr().err and not (tmp_path / "x" / "vehicle.html").exists()


def test_wheelbase_preview_helps_the_rear_wheels():
    """The preview LQR's state feedback is the LQR's own (the registers are exogenous: Tomizuka's separation),
    and feeding the rear wheels the road the front wheels met calms the rear corners."""
    from hasctl.synthesis.vehicle import centralised_lqr, preview_lqr

    v = saloon()
    lim = {"heave_acc": 1.0, "pitch_acc": 0.77, "roll_acc": 1.33, **{f"susp_travel_{c}": 0.0178 for c in CORNERS},
           **{f"tyre_force_dyn_{c}": 1e4 for c in CORNERS}}
    K0, K = centralised_lqr(v, limits=lim), preview_lqr(v, limits=lim, speed=60 / 3.6)
    assert K.info["preview_samples"] == 156
    assert np.allclose(K.Kx, -K0.D, rtol=1e-6, atol=1e-9 * np.abs(K0.D).max())
    road = two_track("C", speed=60 / 3.6, duration=4.0, seed=3, track=v.track_front, wheelbase=v.wheelbase)
    car = hasctl.FullVehicle(v)
    a, b = (hasctl.simulate(car, k, road).metrics for k in (K0, K))
    for c in ("rl", "rr"):
        assert b[f"body_acc_rms_{c}"] < 0.92 * a[f"body_acc_rms_{c}"]
        assert b[f"susp_travel_rms_{c}"] < 0.92 * a[f"susp_travel_rms_{c}"]
    # the car's travel and tyre-load ratios are the worst corner's ratio, each corner against passive's same corner
    from hasctl.studies.evaluate import evaluate
    from hasctl.synthesis.vehicle import vehicle_lqr_preview

    ev = evaluate(vehicle_lqr_preview(v, limits=lim), road)
    for k in ("susp_travel_rms", "tyre_load_rms_rel"):
        assert ev.ratios[k] == max(ev.ratios[f"{k}_{c}"] for c in CORNERS)
    # the front corners have no preview: within a few per cent of the LQR's
    assert b["susp_travel_rms_fl"] == pytest.approx(a["susp_travel_rms_fl"], rel=0.1)


def test_vehicle_saturation_is_the_worst_corners_fraction():
    from hasctl.simulation.metrics import VehicleMetricsAccumulator

    acc = VehicleMetricsAccumulator(dt=1e-3, static_tyre_load=dict.fromkeys(CORNERS, 3000.0), travel_limit=0.1,
                                    commands=True)
    z = np.zeros(1000)
    sig = {"seat_acc": z, "heave_acc": z, "pitch_acc": z, "roll_acc": z,
           **{f"{k}_{c}": z for k in ("body_acc", "susp_travel", "tyre_force_dyn") for c in CORNERS}}
    U = np.zeros((1000, 4))
    U[:100, 2] = 1.0                       # the rear left valve saturated 10 % of the time, the others never
    U[:50, 0] = -1.0
    acc.add(sig, U)
    assert acc.metrics()["spool_saturation_fraction"] == pytest.approx(0.1)
