"""Roads: ISO 8608 spectra by Welch against the standard, consistency, spellings."""

import numpy as np
import pytest
import scipy.signal

from hasctl.model.roads import (
    BAND,
    ISO8608_GD0,
    N0,
    bump,
    flat,
    iso8608,
    parse_road,
    pothole,
    step,
    sweep,
    velocity_psd,
)

V = 60 / 3.6


@pytest.fixture(scope="module")
def road_c():
    return iso8608("C", speed=V, duration=300.0, seed=3)


def test_iso8608_psd_matches_the_standard_by_welch(road_c):
    """Welch PSD of the height, in spatial frequency, against G_d(n) = G_d(n0) (n/n0)^-2, octave bands."""
    fs = 1.0 / road_c.dt
    f, S = scipy.signal.welch(road_c.height, fs=fs, nperseg=2 ** 15)
    f, S = f[1:], S[1:]
    n, Gd = f / V, S * V                               # temporal -> spatial PSD
    ref = ISO8608_GD0["C"] * (n / N0) ** -2.0
    edges = 0.04 * 2.0 ** np.arange(0, 8)                # 0.04 ... 5.1 cycles/m, inside the band
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (n >= lo) & (n < hi)
        ratio = np.mean(Gd[sel] / ref[sel])
        assert ratio == pytest.approx(1.0, abs=0.15), (lo, hi, ratio)


def test_iso8608_velocity_is_white_at_the_stated_level(road_c):
    f, S = scipy.signal.welch(road_c.velocity[:-1], fs=1.0 / road_c.dt, nperseg=2 ** 14)
    sel = (f > 2 * BAND[0] * V) & (f < 0.5 * BAND[1] * V)
    assert np.mean(S[sel]) == pytest.approx(velocity_psd("C", speed=V), rel=0.05)
    above = f > 1.2 * BAND[1] * V
    assert np.mean(S[above]) < 1e-3 * velocity_psd("C", speed=V)     # band-limited at 10 cycles/m


def test_iso8608_classes_scale_by_four():
    a = iso8608("B", speed=V, duration=20.0, seed=1)
    b = iso8608("D", speed=V, duration=20.0, seed=1)
    assert np.allclose(b.height, 4.0 * a.height)      # same phases, G_d x16 -> amplitude x4
    assert [round(ISO8608_GD0[c] * 1e6) for c in "ABCDEFGH"] == [16, 64, 256, 1024, 4096, 16384, 65536, 262144]


def test_height_and_velocity_are_consistent(road_c):
    for r in (road_c, bump(0.05, speed=V, duration=2.0), step(0.05, speed=V, duration=1.0),
              sweep(0.01, speed=V, duration=5.0), pothole(0.05, speed=V, duration=2.0)):
        assert np.allclose(r.height[0] + np.cumsum(r.velocity[:-1]) * r.dt, r.height[1:], atol=1e-12)
        assert len(r.t) == len(r.height) == len(r.velocity)


def test_iso8608_is_seeded_and_speed_dependent():
    a, b = (iso8608("C", speed=V, duration=10.0, seed=s) for s in (1, 1))
    assert np.array_equal(a.height, b.height)
    assert not np.array_equal(a.height, iso8608("C", speed=V, duration=10.0, seed=2).height)
    slow = iso8608("C", speed=V / 2, duration=200.0, seed=4)
    fast = iso8608("C", speed=V, duration=200.0, seed=4)
    # velocity variance ~ V (white level (2 pi n0)^2 G_d V, band 0.01-10 cycles/m -> bandwidth ~ V)
    assert np.var(fast.velocity) / np.var(slow.velocity) == pytest.approx(4.0, rel=0.1)


def test_alleyne_bump():
    """REFERENCES.md: r(t) = 0.025 (1 - cos 8 pi t), 0 <= t < 0.25 s."""
    r = bump(0.05, speed=V, duration=1.0, start=0.0)
    t = r.t[r.t < 0.25]
    assert np.allclose(r.height[: len(t)], 0.025 * (1 - np.cos(8 * np.pi * t)), atol=1e-12)
    assert np.all(np.abs(r.height[r.t >= 0.25]) < 1e-15)      # rebuilt from the velocity: round-off
    long = bump(0.08, speed=30 / 3.6, length=2.0, duration=2.0)
    assert np.sum(long.height > 1e-12) * long.dt == pytest.approx(2.0 / (30 / 3.6), abs=2 * long.dt)


def test_parse_road_spellings():
    assert parse_road("iso8608:C", speed=V, duration=1.0, seed=1).name == "iso8608:C"
    assert parse_road("bump:0.08:2", speed=V, duration=1.0).info["length"] == 2.0
    assert parse_road("bump:0.05", speed=V, duration=1.0).info["length"] == pytest.approx(0.25 * V)
    assert parse_road("step:0.05", speed=V, duration=1.0).height[-1] == pytest.approx(0.05)
    assert parse_road("pothole:0.05:0.4", speed=V, duration=1.0).height.min() == pytest.approx(-0.05, abs=1e-4)
    assert parse_road("sweep:0.01:1:10", speed=V, duration=2.0).info["f1"] == 10.0
    assert np.all(parse_road("flat", speed=V, duration=1.0).height == 0.0)


@pytest.mark.parametrize("spec", ["", "iso8608", "iso8608:Z", "bump", "bump:x", "bump:0.1:-2", "bump:0.1:1:2",
                                  "step:nan", "wave:1", "flat:1", "sweep:0.01:30:10", "pothole:-1"])
def test_parse_road_rejects_with_one_line(spec):
    with pytest.raises(ValueError) as exc:
        parse_road(spec, speed=V, duration=1.0)
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("kw", [{"speed": 0.0}, {"duration": -1.0}, {"duration": float("nan")}])
def test_bad_speed_or_duration(kw):
    args = {"speed": V, "duration": 1.0, **kw}
    with pytest.raises(ValueError):
        flat(**args)
