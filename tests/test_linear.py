"""Exact linear models: Jacobians, textbook hydraulic coefficients, invariant point, modes, scaling,
reduction, operating-point families."""

import math

import control
import numpy as np
import pytest

from hasctl.linear.family import linear_family
from hasctl.linear.frequency import frequency_responses, invariant_point
from hasctl.linear.modes import modal_analysis
from hasctl.linear.reduction import reduce_model
from hasctl.linear.scaling import scale_model
from hasctl.model.elements import orifice_flow


def central_differences(plant, x, u):
    """Jacobians by central differences, each state stepped by 1e-6 of its scale."""
    n, m = len(x), len(u)
    f = lambda xx, uu: np.asarray(plant.rhs(xx, uu)).ravel()
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    for k in range(n):
        h = 1e-6 * plant.state_scale[k]
        e = np.zeros(n)
        e[k] = h
        A[:, k] = (f(x + e, u) - f(x - e, u)) / (2 * h)
    for k in range(m):
        e = np.zeros(m)
        e[k] = 1e-6
        B[:, k] = (f(x, u + e) - f(x, u - e)) / 2e-6
    return A, B


def assert_jacobian_exact(plant, op):
    """The linearisation at ``op`` against central differences, column-scaled (d(xdot)/d(x_k / scale_k))
    and relative to each row's largest entry, to 1e-5; returns the model."""
    G = plant.linearize(op, states="si")
    A, B = central_differences(plant, op.x, op.u)
    s = np.asarray(plant.state_scale)
    for exact, approx, col in ((G.A, A, s), (G.B, B, np.ones(2))):
        Ex, Ap = exact * col[None, :], approx * col[None, :]
        rowmax = np.maximum(np.abs(Ex).max(axis=1, keepdims=True), 1e-300)
        assert np.max(np.abs(Ex - Ap) / rowmax) < 1e-5
    return G


@pytest.mark.parametrize("cmd", [0.0, 0.3])
def test_jacobian_matches_central_differences(hydraulic, cmd):
    assert_jacobian_exact(hydraulic, hydraulic.equilibrium(valve_command=cmd))


def test_passive_jacobian_matches_central_differences(passive):
    op = passive.equilibrium()
    A, B = central_differences(passive, op.x, op.u)
    G = passive.linearize(op, states="si")
    assert np.allclose(G.A, A, rtol=1e-7, atol=1e-7) and np.allclose(G.B, B, rtol=1e-7, atol=1e-9)


def test_textbook_valve_coefficients_at_null(hydraulic, params):
    """Flow gain K_q = Cd w x_max sqrt((p_s - p_T)/rho) and flow-pressure coefficient K_c at null
    (Merritt, Hydraulic Control Systems, 1967, ch. 5), read off the linear model's port-A row."""
    p = params
    op = hydraulic.reference
    G = hydraulic.linearize(op, states="si")
    i = hydraulic.state_index("p_port_a")
    pva = op.state("p_port_a")
    rho_ratio = math.exp((pva - p.return_pressure) / p.oil_bulk_modulus)
    v_port = p.port_volume + 0.5 * p.line_volume
    to_flow = v_port / p.oil_bulk_modulus * rho_ratio          # dp/dt -> volume flow
    ps = op.state("p_supply")
    # the regularised orifice's slope factor at the half-supply drop, (1 + (dp_t/dp)^2)^(-1/4) ~ 1
    dp = ps - pva
    reg = (1 + (p.orifice_transition_pressure / dp) ** 2) ** -0.25
    kq = p.discharge_coefficient * p.valve_full_area * math.sqrt((ps - p.return_pressure) / p.oil_density)
    assert G.A[i, hydraulic.state_index("spool")] * to_flow == pytest.approx(kq * reg, rel=1e-6)
    # K_c at null: laminar null leakage on two edges plus the slope of the 1e-4 edge opening
    q_eps = float(orifice_flow(p.valve_full_area * p.spool_edge_smoothing / 2, dp, cd=p.discharge_coefficient,
                               rho=p.oil_density, dp_t=p.orifice_transition_pressure))
    r2 = (p.orifice_transition_pressure / dp) ** 2
    dq_eps = q_eps / (2 * dp) * (1 + r2 / (1 + r2))      # d/d(dp) of k dp (dp^2 + dp_t^2)^(-1/4)
    kc = 2 * p.null_leakage_conductance + 2 * dq_eps
    assert -G.A[i, i] * to_flow == pytest.approx(kc, rel=1e-3)
    assert 2 * dq_eps < 0.02 * kc          # the smoothing adds under 2 % to the null leakage


def test_hydraulic_stiffness(hydraulic, params):
    """dF/dt per piston velocity = -E A^2 (1/V_a + 1/V_b), V including half a line."""
    p = params
    G = hydraulic.linearize(states="si")
    a = p.piston_area
    va, vb = (float(v) for v in hydraulic.volumes(hydraulic.reference.state("spring_ext")))
    k_h = p.oil_bulk_modulus * a * a * (1 / va + 1 / vb)
    j = hydraulic.state_index("v_body")
    dF = a * (G.A[hydraulic.state_index("p_a"), j] - G.A[hydraulic.state_index("p_b"), j])
    assert -dF == pytest.approx(k_h, rel=1e-12)
    assert va == pytest.approx(p.chamber_volume_a + 0.5 * p.line_volume, rel=1e-12)


def _static_feedback(G, gains):
    """Close u_valve = -sum(g * y) around G, keeping the names."""
    K = np.zeros((G.ninputs, G.noutputs))
    for name, g in gains.items():
        K[list(G.input_labels).index("valve_command"), list(G.output_labels).index(name)] = g
    cl = control.feedback(G, K, sign=-1)
    return control.ss(cl.A, cl.B, cl.C, cl.D, states=list(G.state_labels), inputs=list(G.input_labels),
                      outputs=list(G.output_labels))


@pytest.mark.parametrize("gains", [{}, {"body_vel": 2.0}, {"body_vel": 1.0, "susp_travel": 5.0},
                                   {"p_a": 1e-7, "body_acc": 0.02}])
def test_invariant_point(hydraulic, params, gains):
    """|body_acc / road height| at sqrt(k_t/m_u) is k_t / m_body for any stabilising valve feedback."""
    G = _static_feedback(hydraulic.linearize(states="si"), gains) if gains else hydraulic.linearize(states="si")
    assert np.max(np.linalg.eigvals(G.A).real) < 0
    w1, level = invariant_point(tyre_stiffness=params.tyre_stiffness, unsprung_mass=params.unsprung_mass,
                                body_mass=params.body_mass)
    h = frequency_responses(G, omega=[w1, 0.5 * w1])["road->body_acc"].complex
    assert abs(h[0]) == pytest.approx(level, rel=1e-9)
    if gains:  # the feedback changes the response elsewhere
        h0 = frequency_responses(hydraulic.linearize(), omega=[0.5 * w1])["road->body_acc"].complex
        assert abs(abs(h[1]) - abs(h0[0])) > 1e-3 * abs(h0[0])


def test_invariant_point_passive(passive, params):
    w1, level = invariant_point(tyre_stiffness=params.tyre_stiffness, unsprung_mass=params.unsprung_mass,
                                body_mass=params.body_mass)
    h = frequency_responses(passive.linearize(), omega=[w1])["road->body_acc"].complex
    assert abs(h[0]) == pytest.approx(level, rel=1e-12)


def test_frequency_responses_limits(hydraulic, passive, params):
    w = np.array([1e-3, 1e4])
    fr = frequency_responses(passive.linearize(), omega=w)
    # low frequency: the car follows the road (travel -> 0, body acc -> -w^2 r)
    assert abs(fr["road->susp_travel"].complex[0]) < 1e-4
    assert abs(fr["road->body_acc"].complex[0]) == pytest.approx(w[0] ** 2, rel=1e-3)
    # tyre load per road height at high frequency -> k_t (the wheel cannot follow)
    assert abs(fr["road->tyre_force_dyn"].complex[1]) == pytest.approx(params.tyre_stiffness, rel=2e-2)
    frh = frequency_responses(hydraulic.linearize(), omega=[1.0])
    assert "valve->actuator_force" in frh and abs(frh["valve->actuator_force"].complex[0]) > 0


def test_modes_are_named(hydraulic, params):
    modes = modal_analysis(hydraulic.linearize())
    names = {m.name for m in modes}
    assert {"body", "wheel", "spool", "hydraulic", "lines", "supply"} <= names
    spool = [m for m in modes if m.name == "spool"]
    assert len(spool) == 1 and spool[0].real == pytest.approx(-1 / params.spool_time_constant, rel=1e-9)
    line = [m for m in modes if m.name == "lines" and m.imag > 0]
    # line mode ~ 1/sqrt(I C): port oil volume against the line inertance (chamber side much stiffer)
    c_port = (params.port_volume + 0.5 * params.line_volume) / params.oil_bulk_modulus
    c_ch = (params.chamber_volume_a + 0.5 * params.line_volume) / params.oil_bulk_modulus
    w_lc = 1 / math.sqrt(params.line_inertance * c_port * c_ch / (c_port + c_ch))
    assert all(abs(m.imag) == pytest.approx(w_lc, rel=0.05) for m in line)


def test_scaling_conditions_and_maps_back(hydraulic):
    G = hydraulic.linearize(states="si")
    for method in ("units", "balance"):
        sm = scale_model(G, method=method)
        assert sm.cond_after < 1e-6 * sm.cond_before
        # same poles, same physical response
        assert np.allclose(np.sort_complex(np.linalg.eigvals(sm.sys.A)),
                           np.sort_complex(np.linalg.eigvals(G.A)), rtol=1e-6)
        rng = np.random.default_rng(0)
        Ks = rng.normal(size=(1, G.nstates))
        x = rng.normal(size=G.nstates) * np.asarray(hydraulic.state_scale)
        u_scaled = -Ks @ (x / sm.sx)
        assert np.allclose(sm.su[0] * u_scaled, -sm.state_feedback_to_physical(Ks) @ x, rtol=1e-12)
    with pytest.raises(ValueError, match="method"):
        scale_model(G, method="magic")


def test_dynamic_controller_maps_back(hydraulic):
    sm = scale_model(hydraulic.linearize())
    Ks = control.ss([[-10.0]], [[1.0, 2.0]], [[3.0]], [[0.5, 0.1]])
    K = sm.controller_to_physical(Ks, inputs=["susp_travel", "p_a"], outputs=["valve_command"])
    y = np.array([2e-3, 5e6])     # 2 mm, 5 MPa
    y_scaled = np.array([2.0, 5.0])
    assert np.allclose(K.D @ y, Ks.D @ y_scaled) and np.allclose(K.B @ y, Ks.B @ y_scaled)


@pytest.mark.parametrize("method", ["truncate", "matchdc"])
def test_reduction_error_within_bound(hydraulic, method):
    G = scale_model(hydraulic.linearize()).sys
    for order in (6, 8, 10):
        red = reduce_model(G, order=order, method=method)
        assert red.sys.nstates == order
        assert red.error <= red.bound * (1 + 1e-6)
    if method == "matchdc":
        assert np.allclose(control.dcgain(red.sys), control.dcgain(G), rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="order"):
        reduce_model(G, order=0)


def test_family_over_loads_relief_and_spool(params):
    fam = linear_family(params, sprung_mass=[0.7 * 290, 290.0, 1.3 * 290],
                        relief_cracking_pressure=[8e6, 10.3425e6], valve_command=[-0.05, 0.0, 0.05])
    assert len(fam) == 18
    for m in fam:
        assert m.op.residual < 1e-10
        assert np.max(np.linalg.eigvals(m.model.A).real) < 0
        assert m.op.state("p_supply") - params.return_pressure > m.changes["relief_cracking_pressure"]
        assert np.sign(m.op.output("susp_travel")) == np.sign(m.inputs["valve_command"])
    with pytest.raises(ValueError, match="unknown parameter"):
        linear_family(params, colour=[1])
