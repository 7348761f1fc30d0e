"""Spectral RMS on ISO 8608 roads (Lyapunov) against a frequency integral and a long simulation."""

import control
import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from hasctl.linear.frequency import frequency_responses
from hasctl.linear.scaling import scale_model
from hasctl.model.roads import ISO8608_GD0, velocity_psd
from hasctl.simulation.metrics import spectral_rms

NAMES = ["body_acc", "susp_travel", "tyre_force_dyn"]
SPEED = 60 / 3.6


def test_iso8608_classes_are_geometric_means():
    """REFERENCES.md: A 16, B 64, C 256, ... H 262144 (1e-6 m^3)."""
    assert [round(ISO8608_GD0[c] * 1e6) for c in "ABCDEFGH"] == [16, 64, 256, 1024, 4096, 16384, 65536, 262144]
    with pytest.raises(ValueError, match="road class"):
        velocity_psd("Z", speed=10.0)
    with pytest.raises(ValueError, match="speed"):
        velocity_psd("C", speed=0.0)


@pytest.mark.parametrize("plant_name", ["passive", "hydraulic"])
def test_lyapunov_equals_frequency_integral(request, plant_name):
    """sigma^2 = integral_0^inf |H_v(j 2 pi f)|^2 S df with S the one-sided velocity PSD."""
    G = request.getfixturevalue(plant_name).linearize()
    rms = spectral_rms(G, road_class="C", speed=SPEED, outputs=NAMES)
    f = np.logspace(-3, 4.5, 40001)
    fr = frequency_responses(G, omega=2 * np.pi * f)
    S = velocity_psd("C", speed=SPEED)
    for n in NAMES:
        h_vel = fr[f"road->{n}"].complex / (1j * 2 * np.pi * f)     # per road velocity
        var = scipy.integrate.trapezoid(np.abs(h_vel) ** 2 * S, f)
        assert np.sqrt(var) == pytest.approx(rms[n], rel=2e-3), n


def _simulate_rms(G, *, dt, duration, seed):
    """Exact ZOH discretisation driven by held white noise of variance S/(2 dt), modal lfilter."""
    sm = scale_model(G)
    Gs = sm.sys
    j = list(Gs.input_labels).index("road_velocity")
    rows = [list(Gs.output_labels).index(n) for n in NAMES]
    Gd = control.c2d(control.ss(Gs.A, Gs.B[:, [j]], Gs.C[rows, :], Gs.D[rows][:, [j]]), dt, "zoh")
    S = velocity_psd("C", speed=SPEED)
    w = np.random.default_rng(seed).normal(0.0, np.sqrt(S / (2 * dt)), int(duration / dt)).astype(complex)
    lam, V = np.linalg.eig(Gd.A)
    b, c = np.linalg.solve(V, Gd.B[:, 0]), Gd.C @ V
    y = np.zeros((len(rows), len(w)))
    for k in range(len(lam)):
        y += np.real(np.outer(c[:, k], scipy.signal.lfilter([0, b[k]], [1, -lam[k]], w)))
    skip = int(10.0 / dt)
    return dict(zip(NAMES, np.sqrt(np.mean(y[:, skip:] ** 2, axis=1)) * sm.sy[rows]))


@pytest.mark.parametrize("plant_name,dt", [("passive", 2e-3),
                                           pytest.param("hydraulic", 5e-4, marks=pytest.mark.slow)])
def test_lyapunov_matches_long_simulation(request, plant_name, dt):
    """2000 s of class-C road at 60 km/h: the RMS estimate's spread is ~1 %, tolerance 3 sigma."""
    G = request.getfixturevalue(plant_name).linearize()
    rms = spectral_rms(G, road_class="C", speed=SPEED, outputs=NAMES)
    sim = _simulate_rms(G, dt=dt, duration=2000.0, seed=7)
    for n in NAMES:
        assert sim[n] == pytest.approx(rms[n], rel=0.03), n


def test_spectral_scales_with_road_class_and_speed(passive):
    G = passive.linearize()
    c = spectral_rms(G, road_class="C", speed=SPEED, outputs=["body_acc"])["body_acc"]
    d = spectral_rms(G, road_class="D", speed=SPEED, outputs=["body_acc"])["body_acc"]
    c2 = spectral_rms(G, road_class="C", speed=2 * SPEED, outputs=["body_acc"])["body_acc"]
    assert d == pytest.approx(2 * c, rel=1e-12)        # G_d x4 -> RMS x2
    assert c2 == pytest.approx(np.sqrt(2) * c, rel=1e-12)


def test_spectral_rejects_bad_requests(passive):
    G = passive.linearize()
    with pytest.raises(ValueError, match="unknown output"):
        spectral_rms(G, road_class="C", speed=SPEED, outputs=["colour"])
    Gd = control.ss(G.A, G.B, G.C, np.ones_like(G.D), inputs=list(G.input_labels),
                    outputs=list(G.output_labels), states=list(G.state_labels))
    with pytest.raises(ValueError, match="feedthrough"):
        spectral_rms(Gd, road_class="C", speed=SPEED, outputs=["body_acc"])
