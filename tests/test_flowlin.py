"""The flow-linearised valve: its map against the orifice law, and the preview MPC that uses it."""

import numpy as np
import pytest

import hasctl
from hasctl import evaluate, registry
from hasctl.model.circuit import _orifice
from hasctl.model.elements import metering_edges
from hasctl.model.parameters import upgraded
from hasctl.model.roads import iso8608
from hasctl.synthesis import designs as syn
from hasctl.synthesis.flowlin import MAX_GAIN, FlowLinearisation

P = upgraded()
PLANT = hasctl.HydraulicSuspension(P)
W = registry.choices()["sets"]["upgraded"]["mpc-preview"]
MPC = {"limits": W["limits"], "command_limit": W["command_limit"], "preview": 0.5,
       "travel_budget": registry.PREVIEW_TRAVEL_BUDGET}


def _load_flow(spool, m, *, leakage=False):
    """The valve's load flow (the mean of the flow into port A and out of port B) by the plant's own edge law
    at the supply and port pressures of the state ``m``; its turbulent orifices alone unless ``leakage``."""
    i = {k: PLANT.state_names.index(k) for k in ("p_supply", "p_port_a", "p_port_b")}
    w_pa, w_at, w_pb, w_bt = metering_edges(spool, p_supply=m[i["p_supply"]], p_a=m[i["p_port_a"]],
                                            p_b=m[i["p_port_b"]],
                                            p_tank=P.return_pressure, full_area=P.valve_full_area,
                                            edge_smoothing=P.spool_edge_smoothing,
                                            null_conductance=P.null_leakage_conductance if leakage else 0.0,
                                            **_orifice(P))
    return float(((w_pa - w_at) + (w_bt - w_pb)) / 2)


def test_the_map_makes_the_load_flow_linear_in_the_flow_command():
    """At pressures far from the reference (the supply 1.5 MPa down, a port 2 MPa up or down), the spool
    the map commands passes through the turbulent edges the load flow the reference's valve passes for the
    flow command, to 0.1 % (the edges' smoothing at null is outside the map), where the map's factor stays
    below its cap.  The lapped spool's laminar null leakage, which the map leaves to the feedback, moves it by
    about 1 %."""
    lin = FlowLinearisation(PLANT)
    ref = PLANT.reference.x
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(200):
        m = ref.copy()
        m[lin.index["p_supply"]] -= rng.uniform(0, 1.5e6)
        m[lin.index["a"]] += rng.uniform(-2e6, 2e6)
        m[lin.index["b"]] += rng.uniform(-2e6, 2e6)
        v = rng.choice([-1, 1]) * rng.uniform(0.05, 0.3)
        x = lin.spool_command(v, m)
        if abs(x) >= MAX_GAIN * abs(v) * 0.999:
            continue
        assert _load_flow(x, m) == pytest.approx(_load_flow(v, ref), rel=1e-3)
        assert _load_flow(x, m, leakage=True) == pytest.approx(_load_flow(v, ref, leakage=True), rel=0.03)
        assert lin.flow_spool(np.r_[m[:lin.index["spool"]], x, m[lin.index["spool"] + 1:]]) == pytest.approx(v, rel=1e-9)
        checked += 1
    assert checked > 150
    unmapped = _load_flow(0.2, ref)
    m = ref.copy()
    m[lin.index["a"]] += 2e6
    # without the map the flow follows the pressures: the feeding edge's drop falls by 2 MPa, the draining one's stays
    drop = PLANT.reference.state("p_supply") - PLANT.reference.state("p_port_a")
    assert _load_flow(0.2, m) / unmapped == pytest.approx((np.sqrt((drop - 2e6) / drop) + 1) / 2, rel=1e-3)


def test_the_map_reads_the_pressures_the_edges_see():
    """The metering edges sit at the valve's ports, the lines between them and the chambers: the map follows the
    port pressures and ignores the chambers'."""
    lin = FlowLinearisation(PLANT)
    names = PLANT.state_names
    ref = PLANT.reference.x
    base = lin.spool_command(0.2, ref)
    chamber, port = ref.copy(), ref.copy()
    chamber[names.index("p_a")] += 2e6
    port[names.index("p_port_a")] += 2e6
    assert lin.spool_command(0.2, chamber) == pytest.approx(base, rel=1e-12)
    assert lin.spool_command(0.2, port) > 1.02 * base


def test_bold_preview_mpc_follows_its_model_when_the_map_reads_the_ports():
    """A firm cost makes the valve pass large, fast-changing flows on class C; the lines' pressure drop then
    separates the ports from the chambers.  Fed the chamber pressures, the map leaves the plant more than 20 %
    worse than the design predicts for itself; fed the ports', within 10 %."""
    from hasctl.studies.evaluate import passive_run
    from hasctl.studies.quasilinear import linear_prediction

    road = iso8608("C", speed=60 / 3.6, duration=5.0, seed=1)
    pas = passive_run(P, road)
    ratio = {}
    for at in ("p_port_a", "p_port_b"), ("p_a", "p_b"):
        bold = syn.mpc(P, limits={"body_acc": 1.0, "susp_travel": 0.1, "tyre_force_dyn": 1e4}, command_limit=1.0,
                       preview=0.5, travel_budget=registry.PREVIEW_TRAVEL_BUDGET, flow_linearised=True)
        q = bold.controller.inner.problem
        q.flow = FlowLinearisation(PLANT, pressures=at)
        got = evaluate(bold, road, passive=pas, engine="python").ratios["body_acc_rms"]
        ratio[at[0]] = got / linear_prediction(bold, road, passive=pas)["body_acc_rms"]
    assert ratio["p_port_a"] < 1.1 and ratio["p_a"] > 1.2


def test_the_map_needs_the_valve_and_a_sane_cap():
    with pytest.raises(ValueError, match="no spool"):
        FlowLinearisation(hasctl.IdealForceSuspension(P))
    with pytest.raises(ValueError, match="max_gain"):
        FlowLinearisation(PLANT, max_gain=0.5)
    with pytest.raises(ValueError, match="has no p_x"):
        FlowLinearisation(PLANT, pressures=("p_a", "p_x"))
    with pytest.raises(ValueError, match="give no op"):
        syn.mpc(P, **MPC, flow_linearised=True, op=PLANT.reference)


def test_catalogue_preview_mpc_is_flow_linearised_with_the_plain_mpcs_small_signal_law():
    """At the reference the map is the identity to first order (its pressure terms multiply a zero move), so
    the design's linear law is the plain MPC's on the equilibrium's model."""
    d, plain = registry.design("mpc-preview", P), syn.mpc(P, **MPC)
    q = d.controller.inner.problem
    assert q.flow is not None and d.details["model"].endswith("flow-linearised through the measured supply and port pressures")
    np.testing.assert_allclose(q.lqr_gain, plain.controller.inner.problem.lqr_gain, rtol=1e-12)
    assert q.valve_command(0.1, PLANT.reference.x) == pytest.approx(0.1 * q.command_scale, rel=1e-12)


def test_flow_linearised_preview_mpc_rides_as_its_model_predicts():
    """On a class C road the equilibrium's model mispredicts the open valve, and the plain preview MPC rides
    far worse on the plant than it predicts; with the valve flow-linearised the plant follows that model, and
    the design rides much better than the plain one, within the limits."""
    from hasctl.studies.evaluate import passive_run
    from hasctl.studies.quasilinear import linear_prediction

    road = iso8608("C", speed=60 / 3.6, duration=5.0, seed=1)
    pas = passive_run(P, road)
    plain, fl = syn.mpc(P, **MPC), registry.design("mpc-preview", P)
    got = {n: evaluate(d, road, passive=pas).ratios for n, d in (("plain", plain), ("fl", fl))}
    pred = linear_prediction(fl, road, passive=pas)
    assert got["fl"]["body_acc_rms"] < 0.85 * got["plain"]["body_acc_rms"]
    assert got["fl"]["body_acc_rms"] < 1.1 * pred["body_acc_rms"]
    assert got["plain"]["body_acc_rms"] > 1.2 * pred["body_acc_rms"]       # the same prediction: same law
    assert got["fl"]["susp_travel_rms"] <= 1.0 and got["fl"]["tyre_load_rms_rel"] <= 1.2


def test_compiled_loop_and_python_agree_with_the_map():
    road = iso8608("C", speed=60 / 3.6, duration=0.5, seed=4)
    d = registry.design("mpc-preview", P)
    a, b = (evaluate(d, road, engine=e).result for e in ("auto", "python"))
    assert a.info["engine"] == "compiled"
    np.testing.assert_allclose(a.u[:, 0], b.u[:, 0], atol=1e-9)
