"""Metrics: ISO 2631-1 Wk at the standard's values, the digital filter, comfort, time metrics."""

import numpy as np
import pytest

from hasctl.simulation.metrics import comfort_label, time_metrics, wk_filter, wk_weighting


@pytest.mark.parametrize("f,value", [(0.5, 0.418), (1.0, 0.482), (4.0, 0.967), (6.3, 1.054), (12.5, 0.902)])
def test_wk_at_the_standards_values(f, value):
    """REFERENCES.md check values of |Wk|."""
    assert abs(wk_weighting()(2j * np.pi * f)) == pytest.approx(value, abs=5e-4)


@pytest.mark.parametrize("f", [0.5, 2.0, 5.0, 12.5])
def test_digital_wk_filter_matches_the_transfer_function(f):
    dt = 1e-3
    t = np.arange(0.0, 60.0, dt)
    y = wk_filter(np.sin(2 * np.pi * f * t), dt)
    amp = np.sqrt(2.0 * np.mean(y[len(t) // 2:] ** 2))
    assert amp == pytest.approx(abs(wk_weighting()(2j * np.pi * f)), rel=1e-3)


def test_comfort_labels_follow_iso2631_bands():
    assert comfort_label(0.2) == "not uncomfortable"
    assert comfort_label(0.55) == "a little uncomfortable / fairly uncomfortable"
    assert comfort_label(3.0) == "extremely uncomfortable"


def test_time_metrics_closed_forms():
    dt = 1e-3
    t = np.arange(0.0, 20.0 + dt / 2, dt)
    a = 2.0 * np.sin(2 * np.pi * 4.0 * t)
    travel = 0.05 * np.sin(2 * np.pi * 1.0 * t)
    tyre = np.where(np.sin(2 * np.pi * 0.5 * t) > 0.9, -4000.0, 100.0)       # below -static: lifted off
    m = time_metrics(t=t, signals={"body_acc": a, "susp_travel": travel, "tyre_force_dyn": tyre},
                     static_tyre_load=3000.0, travel_limit=0.04, commands=np.clip(2 * np.sin(t), -1, 1))
    assert m["body_acc_rms"] == pytest.approx(2.0 / np.sqrt(2), rel=1e-3)
    assert m["body_acc_peak"] == pytest.approx(2.0, rel=1e-4)      # sampled at 1 kHz: >= 2 cos(4 pi 5e-4)
    assert m["body_acc_wk_rms"] == pytest.approx(abs(wk_weighting()(8j * np.pi)) * 2 / np.sqrt(2), rel=5e-3)
    assert m["susp_travel_peak"] == pytest.approx(0.05, rel=1e-5)
    # |0.05 sin| > 0.04 for the fraction 1 - (2/pi) asin(0.8) of the time
    assert m["time_above_travel_limit"] == pytest.approx(20 * (1 - 2 / np.pi * np.arcsin(0.8)), rel=2e-3)
    # sin(pi t) > 0.9 for the fraction 1/2 - asin(0.9)/pi of the time
    assert m["tyre_liftoff_fraction"] == pytest.approx(0.5 - np.arcsin(0.9) / np.pi, abs=1e-3)
    assert m["spool_saturation_fraction"] == pytest.approx(np.mean(np.abs(2 * np.sin(t)) >= 1), rel=1e-12)
    assert m["actuator_force_rms"] == 0.0 and np.isnan(m["min_chamber_pressure"])
    # VDV of the weighted sine: (integral a_w^4)^(1/4) = A_w (3 T / 8)^(1/4)
    aw = abs(wk_weighting()(8j * np.pi)) * 2.0
    assert m["body_acc_vdv"] == pytest.approx(aw * (3 * 20.0 / 8) ** 0.25, rel=5e-3)
