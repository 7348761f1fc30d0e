"""The quasi-linear prediction model: Jacobians averaged over the closed loop's states, the preview MPC
designed on it, and the NMPC's supply frozen where its closed loop holds it."""

import dataclasses
import json

import numpy as np
import pytest

import hasctl
from hasctl import evaluate, registry
from hasctl.model.operating import quasilinear_point
from hasctl.model.parameters import upgraded
from hasctl.model.roads import iso8608
from hasctl.studies.quasilinear import quasilinear_mpc
from hasctl.synthesis import designs as syn

P = upgraded()
W = registry.choices()["sets"]["upgraded"]["mpc-preview"]
MPC = {"limits": W["limits"], "command_limit": W["command_limit"], "preview": 0.5,
       "travel_budget": registry.PREVIEW_TRAVEL_BUDGET}
ROAD = iso8608("C", speed=60 / 3.6, duration=2.0, seed=7)


@pytest.fixture(scope="module")
def reference_run():
    """The preview MPC on the equilibrium's model, on class C."""
    return evaluate(syn.mpc(P, **MPC), ROAD).result


@pytest.fixture(scope="module")
def ql_design():
    """The preview MPC with the catalogue's weights on its quasi-linear model, averaged over one class C run."""
    d, op = quasilinear_mpc(P, roads=[ROAD], mpc=MPC, iterations=1, every=5)
    return d


def test_point_of_the_equilibrium_alone_is_the_exact_linearisation():
    plant = hasctl.HydraulicSuspension(P)
    ref = plant.reference
    q = quasilinear_point(plant, np.tile(ref.x, (4, 1)), np.tile(ref.u, (4, 1)))
    exact = plant.linearize(units="si", states="si")
    model = plant.linearize(q, units="si", states="si")
    for a, b in ((exact.A, model.A), (exact.B, model.B), (exact.C, model.C), (exact.D, model.D)):
        np.testing.assert_array_equal(a, b)
    assert q.samples == 4 and np.array_equal(q.x, ref.x)


def test_point_rejects_bad_samples():
    plant = hasctl.HydraulicSuspension(P)
    ref = plant.reference
    with pytest.raises(ValueError, match="x must be"):
        quasilinear_point(plant, np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="every"):
        quasilinear_point(plant, np.tile(ref.x, (2, 1)), np.tile(ref.u, (2, 1)), every=0)
    bad = np.tile(ref.x, (2, 1))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        quasilinear_point(plant, bad, np.tile(ref.u, (2, 1)))


def test_averaged_model_has_the_open_valves_damping_and_predicts_the_run_better(reference_run):
    """At the centred valve the orifices' flow does not depend on the port pressures, so the equilibrium's
    model damps a port node only by the valve's null leakage; over the run the valve is open and its edges
    damp the port pressures (dQ/dp = Cd w |x| / (2 sqrt(2 rho dp))) many times more.  On the run's own states
    the averaged model's rates of the chamber pressures are then closer to the plant's, and the mechanics,
    linear, agree exactly either way."""
    plant = hasctl.HydraulicSuspension(P)
    r = reference_run
    q = quasilinear_point(plant, r.x, r.u)
    A0, B0, _, _ = (np.asarray(M) for M in plant.jacobians(plant.reference.x, plant.reference.u))
    for s in ("p_port_a", "p_port_b"):
        i = plant.state_names.index(s)
        assert A0[i, i] < 0 and q.jacobians[0][i, i] < 10 * A0[i, i], s
    f = np.asarray(plant.rhs(r.x.T, r.u.T)).T
    f0 = np.asarray(plant.rhs(plant.reference.x, plant.reference.u)).ravel()

    def error(A, B):
        return f - (f0 + (r.x - plant.reference.x) @ np.asarray(A).T + (r.u - plant.reference.u) @ np.asarray(B).T)

    e_ref, e_avg = error(A0, B0), error(*q.jacobians[:2])
    for s in ("p_a", "p_b"):
        i = plant.state_names.index(s)
        assert np.std(e_avg[:, i]) < np.std(e_ref[:, i]), s
    for s in ("spring_ext", "tyre_ext", "v_body", "v_wheel"):
        i = plant.state_names.index(s)
        assert np.max(np.abs(e_avg[:, i])) < 1e-9 * max(1.0, np.max(np.abs(f[:, i]))), s


def test_mpc_on_a_point_with_the_exact_jacobians_is_the_default_mpc():
    plant = hasctl.HydraulicSuspension(P)
    ref = plant.reference
    q = quasilinear_point(plant, ref.x[None, :], ref.u[None, :])
    a, b = syn.mpc(P, **MPC), syn.mpc(P, **MPC, op=q)
    ka, kb = (d.controller.inner.problem.lqr_gain for d in (a, b))
    np.testing.assert_allclose(kb, ka, rtol=1e-12, atol=1e-12)
    assert b.details["model"].startswith("quasi-linear") and a.details["model"] == "linearised at the equilibrium"


def test_mpc_predicts_with_the_points_model(reference_run):
    """The MPC's design model is the point's averaged Jacobians (in SI, through the design's scaling), and so
    its gain is not the equilibrium design's."""
    plant = hasctl.HydraulicSuspension(P)
    q = quasilinear_point(plant, reference_run.x, reference_run.u, every=4)
    a, b = syn.mpc(P, **MPC), syn.mpc(P, **MPC, op=q)
    pb = b.controller.inner.problem
    assert pb.op is q and b.controller.inner.op is q
    si = plant.linearize(q, units="si", states="si")
    np.testing.assert_array_equal(si.A, q.jacobians[0])
    phys = pb.design.scaled.physical                           # the model the design scales, back in SI
    np.testing.assert_allclose(phys.A, q.jacobians[0], rtol=1e-12, atol=1e-12 * np.abs(q.jacobians[0]).max())
    assert np.max(np.abs(pb.lqr_gain - a.controller.inner.problem.lqr_gain)) > 1e-3 * np.max(np.abs(pb.lqr_gain))
    with pytest.raises(ValueError, match="reference equilibrium"):
        syn.mpc(P, **MPC, op=plant.equilibrium(valve_command=0.05))


def test_stored_models_fit_the_plant_and_the_chosen_weights():
    """Each stored model was computed for today's plant, settings and catalogue weights (else the catalogue
    refuses it, and this fails first)."""
    data = json.loads(registry.QUASILINEAR_DATA.read_text())
    assert data["sets"]["upgraded"].keys() == {"nmpc-preview"}
    for set_name, entries in data["sets"].items():
        p = hasctl.parameters.named(set_name)
        for name, entry in entries.items():
            w = registry.choices()["sets"][set_name][name]
            assert (entry["limits"], entry["command_limit"]) == (w["limits"], w["command_limit"]), (set_name, name)
            assert registry.frozen_supply(p, name, w) == entry["supply_pressure"], set_name


def test_unconstrained_move_is_the_qps_solution_when_nothing_binds(reference_run):
    """The move linear_prediction closes around the model is the MPC's own wherever no constraint is active:
    on the preview MPC, at states and previews of a class C run."""
    d = registry.design("mpc-preview", P)
    ctrl = d.controller.inner
    ctrl.set_road(ROAD)
    q = ctrl.problem
    for k in (200, 700, 1300, 1900):
        x0, v = q.x0(reference_run.x[k]), ctrl._preview(ROAD.t[k])
        z, st = ctrl.solve(x0, v)
        assert st["success"] and st["slack_travel"] < 1e-9
        assert abs(z[0] - q.unconstrained_move(x0, v)) <= 1e-7 * max(1.0, abs(z[0]))


def test_quasilinear_preview_mpc_rides_better_than_on_the_equilibrium_model(ql_design):
    """The closed-loop effect, on a road neither model was averaged on: ISO 8608 class C at 60 km/h, 5 s."""
    road = iso8608("C", speed=60 / 3.6, duration=5.0, seed=1)
    ref = evaluate(syn.mpc(P, **MPC), road).ratios
    ql = evaluate(ql_design, road).ratios
    assert ql["body_acc_rms"] < 0.9 * ref["body_acc_rms"]
    assert ql["susp_travel_rms"] <= 1.0 and ql["tyre_load_rms_rel"] <= 1.2


def test_quasilinear_mpc_iterates_from_the_closed_loop_and_rejects_bad_input():
    d, op = quasilinear_mpc(P, roads=[ROAD], mpc=MPC, iterations=1, every=10)
    assert op.samples == len(ROAD.t[::10]) and op.source == f"closed loop on {ROAD.name}"
    assert d.controller.inner.op is op
    with pytest.raises(ValueError, match="iterations"):
        quasilinear_mpc(P, roads=[ROAD], mpc=MPC, iterations=0)
    with pytest.raises(ValueError, match="at least one road"):
        quasilinear_mpc(P, roads=[], mpc=MPC)
    with pytest.raises(ValueError, match="start="):
        quasilinear_mpc(P, roads=[ROAD], mpc={**MPC, "op": op})
    with pytest.raises(ValueError, match="op must be"):
        syn.mpc(P, **MPC, op="reference")


def test_linear_prediction_of_an_mpc_without_preview_is_its_lqr_on_its_own_model():
    """Without preview and constraints the MPC's move is the LQR's at its sample time, so what it predicts
    for itself is that LQR closed around the same discrete model (the road held over each move)."""
    d = syn.mpc(P, limits=W["limits"], command_limit=W["command_limit"])
    q = d.controller.inner.problem
    road = iso8608("C", speed=60 / 3.6, duration=1.0, seed=3)
    from hasctl.studies.evaluate import passive_run
    from hasctl.studies.quasilinear import linear_prediction

    pas = passive_run(P, road)
    got = linear_prediction(d, road, passive=pas)
    G, sm = q.design.model, q.design.scaled
    keys = ("body_acc", "susp_travel", "tyre_force_dyn")
    rows = [list(G.output_labels).index(k) for k in keys]
    sy = np.array([sm.sy[list(sm.physical.output_labels).index(k)] for k in keys])
    x, ys = np.zeros(G.nstates), []
    for k in range((len(road.t) - 1) // q.every):
        v = road.velocity[k * q.every:(k + 1) * q.every].mean() / q.road_scale
        w = np.array([q.lqr_move(x), v])
        ys.append((G.C[rows] @ x + G.D[rows] @ w) * sy)
        x = G.A @ x + G.B @ w
    rms = np.sqrt(np.mean(np.array(ys) ** 2, axis=0))
    pm = pas.metrics
    want = (rms[0] / pm["body_acc_rms"], rms[1] / pm["susp_travel_rms"],
            rms[2] / hasctl.HydraulicSuspension(P).static_tyre_load / pm["tyre_load_rms_rel"])
    np.testing.assert_allclose([got[k] for k in ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")], want,
                               rtol=1e-9)
    with pytest.raises(ValueError, match="not a linear MPC"):
        linear_prediction(registry.design("lqr", P), road)


def test_cli_linearize_about_a_design_gives_its_quasilinear_model(capsys):
    import json

    from hasctl.cli import main

    assert main(["linearize", "--params", "upgraded", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main(["linearize", "--params", "upgraded", "--about", "mpc-preview", "--duration", "1", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    op = obj["operating_point"]
    assert op["quasilinear"] and op["samples"] == 1001 and op["source"].startswith("mpc-preview on iso8608:C")
    i = obj["state_names"].index("p_port_a")
    assert obj["A"][i][i] < 10 * plain["A"][i][i] < 0           # the open valve's damping (see above)
    assert main(["linearize", "--about", "mpc-preview", "--valve-command", "0.1"]) == 2
    assert "takes --plant hydraulic" in capsys.readouterr().err
    assert main(["linearize", "--about", "no-such-design"]) == 2


def test_quasilinear_design_stays_stable_where_the_valve_hardly_opens(ql_design):
    """Closed around the equilibrium's model (no valve damping: a road so smooth the valve stays shut) the
    quasi-linear design is stable, its wheel hop less damped there than on the model it was made for."""
    from hasctl.studies.quasilinear import least_damped_mode

    d = ql_design
    rest, own = least_damped_mode(d), least_damped_mode(d, d.controller.inner.op)
    assert rest["spectral_radius"] < 1 and rest["damping"] > 0
    assert own["damping"] > rest["damping"] and 5 < rest["hz"] < 15
    with pytest.raises(ValueError, match="not a linear MPC"):
        least_damped_mode(registry.design("lqr", P))


def test_quasilinear_model_foresees_the_actuator_force_better(reference_run, ql_design):
    """From states of a class C run, the force 40 ms ahead (the MPC's horizon) under the run's own commands:
    the quasi-linear model's error is well below the equilibrium model's (``tools/prediction_fidelity.py``)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "prediction_fidelity", Path(__file__).resolve().parents[1] / "tools" / "prediction_fidelity.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    r = reference_run
    names = r.state_names
    force = P.piston_area * (r.x[:, names.index("p_a")] - r.x[:, names.index("p_b")])
    eq, ql = syn.mpc(P, **MPC).controller.inner.problem, ql_design.controller.inner.problem
    every, moves = eq.every, 20
    errs = {"eq": [], "ql": []}
    for k in range(100, len(r.x) - every * moves - 1, 50):
        ks = range(k, k + every * moves, every)
        cmds, rds = [r.u[j, 0] for j in ks], [r.u[j:j + every, 1].mean() for j in ks]
        for key, q in (("eq", eq), ("ql", ql)):
            errs[key].append(tool.linear_force(q, r.x[k], cmds, rds) - force[k + every * moves])
    e_eq, e_ql = (np.sqrt(np.mean(np.square(errs[k]))) for k in ("eq", "ql"))
    assert e_ql < 0.8 * e_eq and e_eq < 0.5 * force.std()


def test_nmpc_freezes_its_supply_where_its_closed_loop_holds_it():
    """At rest the whole pump flow passes the relief; on a road the valve draws flow and the supply sits
    lower.  The reduced model's flow through an open edge goes as sqrt(p_supply - p_a); the catalogue's
    nmpc-preview freezes the supply at the mean its own closed loop holds, below the reference."""
    from hasctl.synthesis.nonlinear_mpc import REDUCED_STATES, reduced_model
    from hasctl.studies.quasilinear import frozen_supply_nmpc

    plant = hasctl.HydraulicSuspension(P)
    ref = plant.reference
    x0 = [ref.state(n) for n in REDUCED_STATES]
    i_spool, i_pa = REDUCED_STATES.index("spool"), REDUCED_STATES.index("p_a")
    x0[i_spool] = 0.5                                         # P->A open, the chamber at its reference pressure
    ps0 = ref.state("p_supply")
    rate = lambda ps: float(reduced_model(plant, supply_pressure=ps)(x0, 0.5, 0.0)[0][i_pa])  # noqa: E731
    ratio = rate(ps0 - 1e6) / rate(ps0)
    want = np.sqrt((ps0 - 1e6 - ref.state("p_a")) / (ps0 - ref.state("p_a")))
    assert abs(ratio - want) < 0.02 * want
    d = registry.design("nmpc-preview", P)
    ps = d.controller.inner.settings.supply_pressure
    assert ps is not None and 0.9 * ps0 < ps < ps0 and "frozen at" in d.controller.inner.info["model"]
    w = registry.choices()["sets"]["upgraded"]["nmpc-preview"]
    assert registry.with_weights("nmpc-preview", P, limits=w["limits"],
                                 command_limit=w["command_limit"]).controller.inner.settings.supply_pressure is None
    with pytest.raises(ValueError, match="iterations"):
        frozen_supply_nmpc(P, roads=[ROAD], nmpc={"limits": w["limits"]}, iterations=0)
    with pytest.raises(ValueError, match="what it computes"):
        frozen_supply_nmpc(P, roads=[ROAD], nmpc={"limits": w["limits"], "supply_pressure": 1e7})
    with pytest.raises(ValueError, match="supply_pressure"):
        syn.nmpc(P, limits=w["limits"], supply_pressure=-1.0)


def test_a_stored_model_is_read_only_for_its_own_car_weights_and_plant(monkeypatch):
    w = registry.choices()["sets"]["upgraded"]["nmpc-preview"]
    assert registry.frozen_supply(P, "nmpc-preview", {**w, "command_limit": 2.0}) is None
    assert registry.frozen_supply(dataclasses.replace(P, damping=1100.0), "nmpc-preview", w) is None
    # a model computed for another plant or setting is refused, not used
    monkeypatch.setattr(registry, "quasilinear_fingerprint", lambda *a, **k: {"states": ["other"]})
    with pytest.raises(registry.StaleModel, match="tools/quasilinear.py"):
        registry.frozen_supply(P, "nmpc-preview", w)
