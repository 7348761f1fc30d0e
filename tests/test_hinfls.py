"""The hinf-ls design: margin, sampled-data exactness, acceptance and robustness on the nonlinear plant."""

import control
import numpy as np
import pytest

from hasctl import HydraulicSuspension, registry
from hasctl.model.parameters import named
from hasctl.studies.evaluate import evaluate
from hasctl.studies.robustness import robustness
from hasctl.synthesis.analysis import closed_loop
from hasctl.synthesis.hinfls import HinfLSSettings, hinf_ls_controller, to_w_plane
from hasctl.synthesis.loopshaping import ncfmargin


@pytest.fixture(scope="module")
def design():
    plant = HydraulicSuspension(named("upgraded"))
    return plant, hinf_ls_controller(plant, dt=1e-3)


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


def test_acceptance_iso_class_c_nonlinear():
    """ISO 8608 class C at 60 km/h, 60 s: acc <= 0.85, travel <= 1.0, tyre <= 1.2 x passive."""
    r = evaluate(registry.design("hinf-ls", named("upgraded")), "iso-c-60").ratios
    assert r["body_acc_rms"] <= 0.85 and r["susp_travel_rms"] <= 1.0 and r["tyre_load_rms_rel"] <= 1.2, r


@pytest.mark.slow
def test_robust_to_mass_and_entrained_air():
    """Sprung mass +-30 % and bulk modulus / 2 with the nominal controller: stable, every ratio to the
    equally perturbed passive car within 10 % of the nominal ratio."""
    rob = robustness(registry.design("hinf-ls", named("upgraded")), scenario="iso-c-60")
    nominal = rob["nominal"]
    for case, v in rob.items():
        assert v["stable"], (case, v["warnings"])
        for k in ("body_acc_rms", "susp_travel_dyn", "tyre_load_rms_rel"):
            assert abs(v[k] / nominal[k] - 1) <= 0.10, (case, k, v[k], nominal[k])


def test_ncfmargin_of_the_shaped_loop_matches(design):
    """eps reported is ncfmargin(Gs, Ks) of the reduced controller, recomputed here from the pieces."""
    _, K = design
    assert ncfmargin(K.info["Gs"], K.info["Ks"]) == pytest.approx(K.info["eps"], rel=1e-9)
    assert K.info["Ks"].nstates + 4 == K.info["order"]     # K_ls = W1 Ks W2: W1 order 1, W2 order 2 + 1
