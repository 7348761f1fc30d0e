"""python-control's own tools on the models linearize() hands out (by default SI at the ports with states in
engineering units, or engineering units throughout), each against an independent computation on the same
matrices; and the hazards of the raw SI realisation (``states="si"``), pinned.

The independent computations: G(jw) = C (jwI - A)^-1 B + D by a dense LU solve per frequency; the CARE by
scipy; step responses by the matrix exponential; Hankel singular values by the square-root method.
"""

import warnings

import control
import matplotlib
import numpy as np
import pytest
import scipy.linalg

import hasctl
from hasctl.linear.reduction import hankel_singular_values
from hasctl.model.units import to_engineering, to_si, units_of

matplotlib.use("Agg")

F_BODY = 3.7                      # Hz, the body-and-wheel mode on the tyre with the cylinder locked (thesis set)


@pytest.fixture(scope="module")
def models():
    plant = hasctl.HydraulicSuspension(hasctl.parameters.thesis())
    return plant.linearize(states="si"), plant.linearize(units="engineering")


@pytest.fixture(scope="module")
def default():
    """What ``linearize()`` hands out: SI at the inputs and outputs, states in mm, MPa, L/s."""
    return hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize()


def _direct(G, out, inp, w):
    i, j = list(G.output_labels).index(out), list(G.input_labels).index(inp)
    n = G.nstates
    return np.array([(G.C[i] @ np.linalg.solve(1j * wk * np.eye(n) - G.A, G.B[:, j]) + G.D[i, j]) for wk in w])


def test_engineering_model_is_the_si_model_rescaled(models):
    G, Ge = models
    assert Ge.units["outputs"]["susp_travel"] == "mm" and Ge.units["inputs"]["road_velocity"] == "m/s"
    assert G.units["states"]["p_a"] == "Pa" and Ge.units["states"]["p_a"] == "MPa"
    back = to_si(Ge)
    for M, M0 in ((back.A, G.A), (back.B, G.B), (back.C, G.C), (back.D, G.D)):
        assert np.allclose(M, M0, rtol=1e-12, atol=0)
    assert np.linalg.cond(Ge.A) < 1e-12 * np.linalg.cond(G.A)
    with pytest.raises(ValueError, match="already in engineering units"):
        to_engineering(Ge)
    with pytest.raises(ValueError, match="units 'mks' is not one of"):
        hasctl.PassiveSuspension(hasctl.parameters.thesis()).linearize(units="mks")
    assert units_of(Ge[0, 0], system="engineering")["outputs"] == {"body_acc": "m/s^2"}   # from the names


def test_bode_on_the_engineering_model_is_right_and_on_si_is_wrong(models):
    G, Ge = models
    w = 2 * np.pi * np.logspace(-1, 2, 300)
    ref = _direct(Ge, "body_acc", "road_velocity", w)
    ref_si = _direct(G, "body_acc", "road_velocity", w)              # the same physics, solved directly in SI
    assert np.allclose(ref, ref_si, rtol=1e-6)
    cplt = control.bode_plot(Ge["body_acc", "road_velocity"], omega=w, dB=False, deg=True)
    mag = cplt.lines[0, 0][0].get_ydata()
    phase = cplt.lines[1, 0][0].get_ydata()
    matplotlib.pyplot.close("all")
    assert np.allclose(mag, np.abs(ref), rtol=1e-8)
    assert np.allclose(np.exp(1j * np.deg2rad(phase)), np.exp(1j * np.angle(ref)), atol=1e-8)   # modulo 360°
    k = np.argmin(np.abs(w - 2 * np.pi * F_BODY))
    assert 100 < abs(ref[k]) < 140                                      # about 121 at the body resonance
    # python-control on the SI realisation (SLICOT TB05AD without balancing, cond(A) about 7e20): off by a
    # percent or more, how far depending on the machine's BLAS kernels, where the engineering model is exact
    si = np.abs(control.frequency_response(G["body_acc", "road_velocity"], w).magnitude).ravel()
    assert np.max(np.abs(si - np.abs(ref)) / np.abs(ref)) > 1e-2


def test_nyquist_on_the_engineering_model(models):
    _, Ge = models
    w = 2 * np.pi * np.logspace(-1, 2, 200)
    sub = Ge["susp_travel", "valve_command"]
    with warnings.catch_warnings():      # it counts encirclements, which a partial frequency range cannot close
        warnings.simplefilter("ignore", UserWarning)
        resp = control.nyquist_response(sub, omega=w)
    ref = _direct(Ge, "susp_travel", "valve_command", resp.contour.imag)
    assert np.allclose(resp.response, ref, rtol=1e-8, atol=1e-12 * np.abs(ref).max())


def test_lqr_on_the_engineering_model_matches_scipy(models):
    G, Ge = models
    sub = Ge[:, "valve_command"]
    Q, R = np.eye(sub.nstates), np.eye(1)
    K, S, _ = control.lqr(sub, Q, R)
    P = scipy.linalg.solve_continuous_are(sub.A, sub.B, Q, R)
    assert np.allclose(S, P, rtol=1e-6, atol=1e-9 * np.abs(P).max())
    assert np.allclose(K, np.linalg.solve(R, sub.B.T @ P), rtol=1e-6, atol=1e-9 * np.abs(K).max())
    with pytest.raises(Exception):           # the SI realisation: SLICOT's Riccati solver gives up
        control.lqr(G[:, "valve_command"], np.eye(G.nstates), np.eye(1))


def test_balred_and_hsv_on_the_engineering_model(models):
    G, Ge = models
    sub = Ge[:, "road_velocity"]
    Wc, Wo = control.gram(sub, "c"), control.gram(sub, "o")
    def root(W):
        e, V = np.linalg.eigh(0.5 * (W + W.T))
        return V * np.sqrt(np.clip(e, 0.0, None))
    ref = np.linalg.svd(root(Wo).T @ root(Wc), compute_uv=False)       # square-root method
    hsv = hankel_singular_values(sub)
    assert np.all(np.isfinite(hsv)) and np.all(np.diff(hsv) <= 0)
    assert np.allclose(hsv[:8], ref[:8], rtol=1e-6)
    Gr = control.balred(sub, 8)
    red = hasctl.reduce_model(sub, order=8)
    err = hasctl.linear.reduction.hinf_error(sub, Gr)
    assert err <= 2 * hsv[8:].sum() * (1 + 1e-6) and red.bound == pytest.approx(2 * hsv[8:].sum())
    with pytest.raises(Exception, match="not stable"):     # python-control on the SI model (all poles are stable)
        control.balred(G[:, "road_velocity"], 8)
    assert np.max(np.linalg.eigvals(G.A).real) < 0


def test_hankel_singular_values_guard_python_control_hsvd(models):
    """Upstream (python-control 0.10, control.hsvd) takes the sqrt of the eigenvalues of Wo Wc, which
    round-off can make negative on this model's smallest ones (NaN, which np.sort puts first; whether it
    happens depends on the machine's BLAS kernels).  hasctl's hankel_singular_values clips them: always
    finite, descending, and python-control's values wherever those are finite."""
    from hasctl.linear.reduction import hankel_singular_values

    _, Ge = models
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        h = np.sort(np.asarray(control.hsvd(Ge)))[::-1]
    g = np.asarray(hankel_singular_values(Ge))
    assert np.all(np.isfinite(g)) and np.all(np.diff(g) <= 0) and g.min() >= 0
    ok = np.isfinite(h)
    assert ok.sum() >= len(h) - 1 and np.allclose(g[:ok.sum()], h[ok][:ok.sum()], rtol=1e-9, atol=1e-12 * g[0])


def test_reduce_model_leaks_no_warning_and_bounds_right(models):
    _, Ge = models
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        red = hasctl.reduce_model(Ge, order=8)
    assert np.all(np.isfinite(red.hsv)) and red.hsv[0] == red.hsv.max()
    assert red.error <= red.bound < 1.0                     # 0.75 bound, 0.35 achieved on the thesis set


def test_step_response_on_the_engineering_model(models):
    _, Ge = models
    sub = Ge["susp_travel", "road_velocity"]
    t = np.linspace(0, 0.5, 51)
    resp = control.step_response(sub, T=t)
    n = sub.nstates
    M = scipy.linalg.expm(np.block([[sub.A, sub.B], [np.zeros((1, n + 1))]]) * (t[1] - t[0]))
    Phi, Gam = M[:n, :n], M[:n, n:]
    x, y = np.zeros(n), []
    for _ in t:
        y.append((sub.C @ x).item() + sub.D[0, 0])
        x = Phi @ x + Gam[:, 0]
    assert np.allclose(resp.outputs, y, rtol=1e-6, atol=1e-9 * np.abs(y).max())


def test_every_lti_design_is_a_state_space_that_feedback_closes(models):
    d = hasctl.registry.design("lqr", hasctl.parameters.upgraded())
    K = d.linear_equivalent
    assert isinstance(K, control.StateSpace) and K.dt == d.controller.dt
    assert tuple(K.input_labels) == tuple(d.controller.measurements)
    plant = d.build_plant()
    Gd = hasctl.synthesis.discretize(plant, dt=K.dt)
    # the plant with its states as outputs, closed with the design by python-control's interconnect
    names = list(Gd.state_labels)
    # the supervisor's extra measurement (the pump speed) is an output; its p_supply and spool are states
    extra = [m for m in K.input_labels if m not in names]
    assert extra == ["pump_speed"]
    rows = [list(Gd.output_labels).index(n) for n in ["body_acc"] + extra]
    P = control.ss(Gd.A, Gd.B, np.vstack([Gd.C[rows[:1]], np.eye(Gd.nstates), Gd.C[rows[1:]]]),
                   np.vstack([Gd.D[rows[:1]], np.zeros((Gd.nstates, 2)), Gd.D[rows[1:]]]),
                   K.dt, inputs=list(Gd.input_labels), outputs=["body_acc"] + names + extra, states=names)
    cl = control.interconnect([P, K], inplist=["road_velocity"], outlist=["body_acc"])
    ref = hasctl.synthesis.closed_loop(plant, d.controller)["body_acc", "road_velocity"]
    # compared as matrices: frequency responses of the SI realisation are themselves ill-conditioned
    # (entries up to 1e10), which is the hazard the engineering units avoid
    for M, R in ((cl.A, ref.A), (cl.B, ref.B), (cl.C, ref.C), (cl.D, ref.D)):
        assert np.allclose(M, R, rtol=1e-9, atol=1e-15 * max(1.0, np.abs(R).max()))


def test_disk_margin_of_a_design_at_the_valve():
    """python-control's disk_margins on the design's own StateSpace around the plant (engineering units),
    against the balanced-skew definition DM = 1 / max |(1 - L) / (2 (1 + L))| evaluated directly."""
    d = hasctl.registry.design("lqr", hasctl.parameters.upgraded())
    plant = d.build_plant()
    dt = d.linear_equivalent.dt
    Gd = to_engineering(hasctl.synthesis.discretize(plant, dt=dt))
    names = list(Gd.state_labels)
    P = control.ss(Gd.A, Gd.B[:, [0]], np.eye(Gd.nstates), np.zeros((Gd.nstates, 1)), dt,
                   inputs=["valve_command"], outputs=names)
    K = to_engineering(d.linear_equivalent)                # acts on measurements in mm, MPa, ... now
    K = K[:, [list(K.input_labels).index(n) for n in names]]    # the states (the pump speed: a zero column)
    L = -(K * P)                                           # u = K m is positive feedback: open loop -K P
    w = np.logspace(-1, np.log10(0.999 * np.pi / dt), 800)
    dm, dgm, dpm = control.disk_margins(L, w, skew=0.0)
    z = np.exp(1j * w * dt)
    n = Gd.nstates
    Lz = np.array([-(K.D @ np.linalg.solve(zk * np.eye(n) - Gd.A, Gd.B[:, 0])).item() for zk in z])
    ref = 1.0 / np.max(np.abs((1 - Lz) / (2 * (1 + Lz))))
    assert dm == pytest.approx(ref, rel=1e-6)
    assert 0 < dm < 2 and dgm > 0 and dpm > 0


def test_default_model_has_si_ports_and_the_raw_si_transfer_functions(models, default):
    G, _ = models
    assert default.units["inputs"]["road_velocity"] == "m/s" and default.units["outputs"]["p_a"] == "Pa"
    assert default.units["outputs"]["susp_travel"] == "m" and default.units["states"]["p_a"] == "MPa"
    assert default.units["states"]["spring_ext"] == "mm"
    assert np.allclose(default.D, G.D, rtol=0, atol=0)
    assert np.linalg.cond(default.A) < 1e-12 * np.linalg.cond(G.A)
    raw = to_si(default)
    for M, M0 in ((raw.A, G.A), (raw.B, G.B), (raw.C, G.C)):
        assert np.allclose(M, M0, rtol=1e-12, atol=0)
    w = 2 * np.pi * np.logspace(-1, 2, 50)
    for out, inp in (("body_acc", "road_velocity"), ("p_a", "valve_command"), ("susp_travel", "road_velocity")):
        assert np.allclose(_direct(default, out, inp, w), _direct(G, out, inp, w), rtol=1e-7)
    with pytest.raises(ValueError, match="units='engineering' takes states='engineering'"):
        hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize(units="engineering", states="si")
    with pytest.raises(ValueError, match="states 'mm' is not one of"):
        hasctl.HydraulicSuspension(hasctl.parameters.thesis()).linearize(states="mm")


def test_python_control_tools_are_right_on_the_default_model(default):
    """bode, lqr, balred and hsvd as a user calls them on ``plant.linearize()``, without conversions."""
    w = 2 * np.pi * np.logspace(-1, 2, 300)
    ref = _direct(default, "body_acc", "road_velocity", w)
    mag = np.abs(control.frequency_response(default["body_acc", "road_velocity"], w).magnitude).ravel()
    assert np.allclose(mag, np.abs(ref), rtol=1e-8)
    k = np.argmin(np.abs(w - 2 * np.pi * F_BODY))
    assert 100 < abs(ref[k]) < 140
    sub = default[:, "valve_command"]
    Q, R = np.eye(sub.nstates), np.eye(1)
    _, S, _ = control.lqr(sub, Q, R)
    P = scipy.linalg.solve_continuous_are(sub.A, sub.B, Q, R)
    assert np.allclose(S, P, rtol=1e-6, atol=1e-9 * np.abs(P).max())
    road = default[:, "road_velocity"]
    Gr = control.balred(road, 8)
    hsv = hankel_singular_values(road)
    assert hasctl.linear.reduction.hinf_error(road, Gr) <= 2 * hsv[8:].sum() * (1 + 1e-6)
