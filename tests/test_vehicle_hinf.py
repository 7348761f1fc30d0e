"""H-infinity loop shaping of the full vehicle's heave, pitch and roll around its LQR."""

import numpy as np
import pytest
import scipy.signal

import hasctl
from hasctl.model.parameters import CORNERS, saloon
from hasctl.registry import vehicle_choices, vehicle_design
from hasctl.synthesis.vehicle import centralised_lqr
from hasctl.synthesis.vehicle_hinf import ModalLSSettings, hinf_ls_modal, modal_input_map

LIM = {"seat_acc": 1.0, "heave_acc": 1.0, "pitch_acc": 0.77, "roll_acc": 1.33,
       **{f"susp_travel_{c}": 0.0178 for c in CORNERS}, **{f"tyre_force_dyn_{c}": 3162.0 for c in CORNERS}}


def test_modal_map_and_the_inner_loop():
    T = modal_input_map()
    assert np.allclose(T.T @ T, np.eye(3))                       # unit, orthogonal heave / pitch / roll
    assert np.allclose(T[:, 1], 0.5 * np.array([1, 1, -1, -1]))  # pitch: the front against the rear
    v = saloon()
    K = hinf_ls_modal(v, limits=LIM, command_limit=3.16)
    nS = len(hasctl.FullVehicle(v).state_names)
    L = centralised_lqr(v, limits=LIM, command_limit=3.16)
    assert np.allclose(K.D[:, :nS], L.D, rtol=1e-9, atol=1e-12 * np.abs(L.D).max())   # the same inner LQR
    assert K.info["eps"] >= 0.25 and K.info["gamma"] <= 1.1 * K.info["gamma_min"] * (1 + 1e-6)
    assert K.measurements[-3:] == ("heave_acc", "pitch_acc", "roll_acc")
    with pytest.raises(ValueError, match="f_low 3 Hz must be below f_high 1 Hz"):
        ModalLSSettings(f_low=3.0, f_high=1.0)


def test_an_acting_modal_loop_calms_its_band_and_costs_the_wheel_hop():
    """The shaping does what it says: with the comfort loop crossing over, the heave and pitch accelerations fall
    in the 1.5-3 Hz band, and the waterbed lifts them above 6 Hz (why the catalogue's choice keeps it small)."""
    v = saloon()
    w = vehicle_choices()["sets"][v.name]["lqr-vehicle"]
    K = hinf_ls_modal(v, limits=w["limits"], command_limit=w["command_limit"],
                      settings=ModalLSSettings(k_acc=3.0, f_low=0.5, f_high=3.0))
    assert all(K.info["crossover_hz"][m] is not None for m in ("heave", "pitch", "roll"))
    car = hasctl.FullVehicle(v)
    road = hasctl.roads.two_track("C", speed=60 / 3.6, duration=8.0, seed=1, track=v.track_front,
                                  wheelbase=v.wheelbase)
    lqr, ls = (hasctl.simulate(car, k, road) for k in (vehicle_design("lqr-vehicle", v).controller, K))
    for o in ("heave_acc", "pitch_acc"):
        f, p0 = scipy.signal.welch(lqr.output(o), fs=1000, nperseg=4096)
        _, p1 = scipy.signal.welch(ls.output(o), fs=1000, nperseg=4096)
        band = lambda lo, hi: np.sqrt(p1[(f >= lo) & (f < hi)].sum() / p0[(f >= lo) & (f < hi)].sum())  # noqa: E731
        assert band(1.5, 3.0) < 0.7
        assert band(6.0, 30.0) > 1.1


def test_catalogue_choice_is_the_stored_one():
    v = saloon()
    d = vehicle_design("hinf-ls-modal", v)
    stored = vehicle_choices()["sets"][v.name]["hinf-ls-modal"]
    assert d.details["eps"] == pytest.approx(stored["eps"], rel=1e-6)
    assert stored["feasible"] and all(stored["worst"][k] <= 0.98 * lim
                                      for k, lim in (("susp_travel_rms", 1.0), ("tyre_load_rms_rel", 1.2)))
