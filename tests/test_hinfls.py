"""The hinf-ls design: margin, sampled-data exactness, acceptance and robustness on the nonlinear plant."""

import control
import numpy as np
import pytest

from hasctl import HydraulicSuspension, registry
from hasctl.model.parameters import named
from hasctl.model.roads import iso8608
from hasctl.studies.evaluate import evaluate
from hasctl.studies.robustness import robustness
from hasctl.synthesis.analysis import closed_loop
from hasctl.synthesis.hinfls import HinfLSSettings, hinf_ls_controller, outer_loop_acts, to_w_plane
from hasctl.synthesis.loopshaping import ncfmargin


@pytest.fixture(scope="module")
def design():
    plant = HydraulicSuspension(named("upgraded"))
    return plant, hinf_ls_controller(plant, dt=1e-3)


#: the road the catalogue design is compared on below: ISO 8608 class C at 60 km/h, 20 s
CLASS_C = dict(speed=60 / 3.6, duration=20.0, seed=7)


@pytest.fixture(scope="module")
def catalogue_class_c():
    """The catalogue's hinf-ls on the upgraded car and its run on the class C road of ``CLASS_C``."""
    d = registry.design("hinf-ls", named("upgraded"))
    return d, evaluate(d, iso8608("C", **CLASS_C))


def test_margin_target_and_reduction(design):
    _, K = design
    i = K.info
    assert i["eps"] >= 0.25                                     # the design target
    assert i["eps"] >= 0.95 * i["eps_full"] and i["order"] < i["order_full"]
    assert i["gamma"] <= 1.1 * i["gamma_min"] * (1 + 1e-6)


def test_w_plane_round_trip_is_exact():
    G = control.ss([[-2.0, 1.0], [0.0, -30.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.1]])
    Gd = control.c2d(G, 1e-3, "zoh")
    W = to_w_plane(Gd.A, Gd.B, Gd.C, Gd.D, 1e-3)
    back = control.c2d(W, 1e-3, "tustin")
    for f in (0.1, 3.0, 60.0, 400.0):
        z = np.exp(2j * np.pi * f * 1e-3)
        assert abs(complex(np.squeeze(back(z))) - complex(np.squeeze(Gd(z)))) < 1e-10


def test_w_plane_margin_is_the_sampled_loops_margin(design):
    """The bilinear map keeps the H-infinity norm: the shaped loop mapped back to 1 kHz by Tustin has
    ||[I; Ks](I - Gs Ks)^-1 [I, Gs]||_inf = 1 / eps, as in the w-plane."""
    from hasctl.synthesis.loopshaping import loop_norm

    _, K = design
    Gs, Ks = K.info["Gs"], K.info["Ks"]
    Tc = loop_norm(Gs, Ks)
    Td = loop_norm(control.c2d(Gs, 1e-3, "tustin"), control.c2d(Ks, 1e-3, "tustin"))
    assert np.max(np.abs(Td.poles())) < 1.0
    f = np.logspace(-2, np.log10(499.0), 3000)
    peak = lambda T, pts: max(np.linalg.svd(np.atleast_2d(T(p)), compute_uv=False)[0] for p in pts)
    on_circle = peak(Td, np.exp(2j * np.pi * f * 1e-3))
    assert on_circle == pytest.approx(peak(Tc, 1j * 2e3 * np.tan(np.pi * f * 1e-3)), rel=1e-8)   # same map
    assert on_circle == pytest.approx(1.0 / K.info["eps"], rel=1e-3)                          # grid peak
    # (python-control's linfnorm returns 1.22 for this discrete loop, the grid and the w-plane say 2.00:
    # hasctl computes eps in the w-plane)


def test_stable_on_the_full_sampled_linear_plant(design):
    plant, K = design
    assert np.max(np.abs(closed_loop(plant, K).poles())) < 1.0


def test_settings_validation():
    with pytest.raises(ValueError, match="f_low"):
        HinfLSSettings(f_low=10.0, f_high=5.0)
    with pytest.raises(ValueError, match="factor"):
        HinfLSSettings(factor=1.0)
    with pytest.raises(ValueError, match="hydraulic"):
        hinf_ls_controller(registry.design("passive", named("thesis")).build_plant(), dt=1e-3)


def test_the_catalogue_loop_reports_its_crossover(design):
    """crossover_hz is where the achieved loop falls through 1 above f_low (None when it never does), and the
    catalogue design carries it in its details."""
    from hasctl.linear.frequency import crossovers

    d = registry.design("hinf-ls", named("upgraded"))
    for K in (design[1], d.controller):
        L, s = K.info["loop"], K.info["settings"]
        for key, curve in (("crossover_hz", "L"), ("shaped_crossover_hz", "Gs")):
            above = [f for f in crossovers(L["f"], L[curve], falling=True) if f >= s.f_low]
            assert K.info[key] == (above[0] if above else None)
    assert d.details["crossover_hz"] == d.controller.info["crossover_hz"] and d.details["eps"] >= 0.25
    # a crossover is claimed exactly when the loop reaches 1 above f_low
    above = np.asarray(d.controller.info["loop"]["L"])[np.asarray(d.controller.info["loop"]["f"]) >= s.f_low]
    assert (d.details["crossover_hz"] is None) == bool(np.all(above < 1.0))


def test_the_catalogue_outer_loop_acts_below_the_wheel_hop():
    """The catalogue's outer loop does the work it is shaped for: its gain crosses 1 within an octave of where
    the shaped plant does and of the accelerometer band (outer_loop_acts), with eps >= 0.25, and the crossover
    lies well below the wheel-hop invariant frequency sqrt(k_t / m_u), the outer plant's zero."""
    p = named("upgraded")
    d = registry.design("hinf-ls", p)
    s = d.controller.info["settings"]
    assert outer_loop_acts(d.details, s) and d.details["eps"] >= 0.25
    f_inv = np.sqrt(p.tyre_stiffness / p.unsprung_mass) / (2 * np.pi)
    assert d.details["crossover_hz"] < 0.5 * f_inv


def test_the_outer_loop_shapes_the_sensitivity_on_the_nonlinear_plant(catalogue_class_c):
    """What the acting loop does, on the nonlinear plant (ISO 8608 class C at 60 km/h, 20 s): against its own
    inner loop alone (the accelerometer weight all but off) it cuts the body acceleration's power in the body
    band (0.5-2 Hz, where its loop gain is near or above 1) by more than half, and gives some back at 4-8 Hz (Bode's sensitivity
    integral): more power there.  The unweighted RMS falls; the ISO 2631-1 W_k-weighted RMS, which weighs 4-8 Hz
    most, rises."""
    import dataclasses

    from scipy.signal import welch

    from hasctl.synthesis import hinf_ls

    d, mine = catalogue_class_c
    s = d.controller.info["settings"]
    idle = hinf_ls(named("upgraded"), settings=dataclasses.replace(s, k_acc=1e-3), robustness=False)
    assert not outer_loop_acts(idle.details, s)
    alone = evaluate(idle, iso8608("C", **CLASS_C))
    fs = 1.0 / float(np.median(np.diff(mine.result.t)))
    (f, pm), (_, pa) = (welch(ev.result.output("body_acc"), fs=fs, nperseg=int(4 * fs)) for ev in (mine, alone))
    band = lambda lo, hi: pm[(f >= lo) & (f < hi)].sum() / pa[(f >= lo) & (f < hi)].sum()  # noqa: E731
    assert band(0.5, 2.0) < 0.5 and band(4.0, 8.0) > 1.1, (band(0.5, 2.0), band(4.0, 8.0))
    r, r0 = mine.ratios, alone.ratios
    assert r["body_acc_rms"] < r0["body_acc_rms"] and r["body_acc_wk_rms"] > r0["body_acc_wk_rms"], (r, r0)
    assert r["susp_travel_rms"] <= 1.0 and r["tyre_load_rms_rel"] <= 1.2, r


@pytest.mark.slow
def test_an_acting_loop_costs_comfort_against_the_best_idle_one(catalogue_class_c):
    """The price of preferring a loop that acts, as tools/hinf_ls.py stored it: the best feasible candidate whose
    loop does not act (``best_not_acting``) rides better than the catalogue's acting loop, unweighted and
    ISO 2631-1 W_k-weighted, on fresh runs (ISO 8608 class C at 60 km/h, 20 s); and its loop indeed does not act."""
    from hasctl.synthesis import hinf_ls

    p = named("upgraded")
    c = registry.hinf_choice()
    s = HinfLSSettings(**c["best_not_acting"]["settings"])
    idle = hinf_ls(p, settings=s, robustness=False)
    assert not outer_loop_acts(idle.details, s)
    mine, other = catalogue_class_c[1].ratios, evaluate(idle, iso8608("C", **CLASS_C)).ratios
    assert mine["body_acc_rms"] > other["body_acc_rms"] and mine["body_acc_wk_rms"] > other["body_acc_wk_rms"], (mine, other)


def test_the_outer_plant_has_the_invariant_point_zero(design):
    """The inner closed loop from the outer command to the body acceleration has a zero at the wheel-hop
    invariant frequency sqrt(k_t / m_u) (no force between body and wheel moves the body there): the notch
    an acting outer loop would cross over next to."""
    plant, _ = design
    K = hinf_ls_controller(plant, dt=1e-3, settings=HinfLSSettings(k_travel=0.0))     # the accelerometer channel alone
    p = plant.params
    f_inv = np.sqrt(p.tyre_stiffness / p.unsprung_mass) / (2 * np.pi)
    f, G = np.asarray(K.info["loop"]["f"]), np.asarray(K.info["loop"]["G"])
    band = (f > 4.0) & (f < 20.0)
    f_min = f[band][np.argmin(G[band])]
    assert f_min == pytest.approx(f_inv, rel=0.03)
    assert G[band].min() < 0.05 * np.median(G[band])


@pytest.mark.slow
def test_an_outer_loop_crossing_near_the_wheel_hop_costs_comfort(catalogue_class_c):
    """What tools/hinf_ls.py found: around a road-holding inner LQR, an outer loop acts only with a gain that
    crosses 1 near the outer plant's wheel-hop zero (here at about 5 Hz), and it rides worse than the
    catalogue's loop, with more tyre load (ISO 8608 class C at 60 km/h, 20 s)."""
    p = named("upgraded")
    s = HinfLSSettings(inner_limits={"body_acc": 1.0, "susp_travel": 0.01, "tyre_force_dyn": 3162.0}, k_acc=1.0,
                       k_travel=0.0, f_low=1.0, f_high=3.0, f_roll=3.0)
    from hasctl.synthesis import hinf_ls

    d = hinf_ls(p, settings=s, robustness=False)
    assert outer_loop_acts(d.details, s)
    mine, cat = evaluate(d, iso8608("C", **CLASS_C)).ratios, catalogue_class_c[1].ratios
    assert mine["body_acc_rms"] > cat["body_acc_rms"] and mine["tyre_load_rms_rel"] > cat["tyre_load_rms_rel"]


def test_a_loop_below_one_does_not_count_as_acting(design):
    """Weights that leave |Gs Ks| below 1 everywhere: no crossover, and outer_loop_acts says so."""
    plant, _ = design
    s = HinfLSSettings(k_acc=0.05, k_travel=0.0)
    K = hinf_ls_controller(plant, dt=1e-3, settings=s)
    assert max(K.info["loop"]["L"]) < 1.0 and K.info["crossover_hz"] is None
    assert not outer_loop_acts(K.info, s)


def test_class_c_within_the_limits_nonlinear():
    """ISO 8608 class C at 60 km/h, 60 s: travel <= 1.0, tyre <= 1.2 x passive, better than passive."""
    r = evaluate(registry.design("hinf-ls", named("upgraded")), "iso-c-60").ratios
    assert r["body_acc_rms"] < 1.0 and r["susp_travel_rms"] <= 1.0 and r["tyre_load_rms_rel"] <= 1.2, r


@pytest.mark.slow
def test_robust_to_mass_and_entrained_air():
    """Sprung mass +-30 % and bulk modulus / 2 with the nominal controller (ISO 8608 class C at 60 km/h, 60 s):
    stable, off the stops, better comfort than the equally perturbed passive car, dynamic travel and tyre
    load within the limits against it (the weights' selection asked this of its own road)."""
    rob = robustness(registry.design("hinf-ls", named("upgraded")), scenario="iso-c-60")
    for case, v in rob.items():
        assert v["stable"], (case, v["warnings"])
        assert v["body_acc_rms"] < 1.0 and v["susp_travel_dyn"] <= 1.0 and v["tyre_load_rms_rel"] <= 1.2, (case, v)


def test_ncfmargin_of_the_shaped_loop_matches(design):
    """eps reported is ncfmargin(Gs, Ks) of the reduced controller, recomputed here from the pieces."""
    _, K = design
    assert ncfmargin(K.info["Gs"], K.info["Ks"]) == pytest.approx(K.info["eps"], rel=1e-9)
    assert K.info["Ks"].nstates + 4 == K.info["order"]     # K_ls = W1 Ks W2: W1 order 1, W2 order 2 + 1
