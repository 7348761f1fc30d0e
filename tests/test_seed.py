"""The seed's transients: which quoted numbers each model reproduces, and why."""

import pytest

from hasctl.model.parameters import thesis
from hasctl.studies.seed import KEYS, SEED_QUOTES, infer_seed_force, reproduce_seed


@pytest.fixture(scope="module")
def seed():
    return reproduce_seed()


def test_passive_reproduces_every_quoted_number(seed):
    rows = [r for r in seed["comparison"] if r["case"] == "passive_drop"]
    assert len(rows) == len(SEED_QUOTES["passive_drop"])
    assert all(r["reproduced"] for r in rows), [r for r in rows if not r["reproduced"]]


def test_the_drift_is_the_static_deflection(seed):
    p = thesis()
    g = p.gravity
    z_u = -(p.sprung_mass + p.unsprung_mass) * g / p.tyre_stiffness
    z_s = z_u - p.sprung_mass * g / p.spring_stiffness
    assert seed["passive_drop"]["sprung_disp_final"] == pytest.approx(z_s, abs=1e-4)
    assert seed["passive_drop"]["unsprung_disp_final"] == pytest.approx(z_u, abs=1e-4)
    assert seed["static_deflection"]["sprung_disp"] == pytest.approx(z_s, rel=1e-12)
    # the release starts in free fall
    assert seed["passive_drop"]["sprung_acc_min"] == pytest.approx(-g, rel=1e-9)


def test_ideal_force_inferred_from_resting_position(seed):
    p = thesis()
    # k_s (0.045 - z_u) + m_s g with z_u = -(m_s + m_u) g / k_t
    expected = 16812 * (0.045 + 349 * 9.81 / 190000) + 290 * 9.81
    assert infer_seed_force(p) == pytest.approx(expected, rel=1e-12)
    assert seed["ideal_force"]["force"] == pytest.approx(3904.4, abs=0.1)
    rows = [r for r in seed["comparison"] if r["case"] == "ideal_force"]
    misses = [r["quantity"] for r in rows if not r["reproduced"]]
    assert misses == ["sprung_acc_min"]          # seed quotes -1 m/s^2, the model gives -1.5


def test_hydraulic_release_is_locked_by_the_oil(seed):
    """Valve at null: no passive overshoot; the car creeps to the same static deflection."""
    h, pas = seed["hydraulic_drop"], seed["passive_drop"]
    assert h["sprung_disp_final"] == pytest.approx(pas["sprung_disp_final"] - 2.5 * 9.81 / 16812, abs=2e-3)
    assert h["sprung_disp_min"] > h["sprung_disp_final"] - 2e-3        # no overshoot
    assert h["p_a_max"] > 6e6                                          # the lock carries load


def test_summary_has_the_contract_keys(seed):
    for case in ("passive_drop", "hydraulic_drop"):
        assert set(KEYS) <= set(seed[case])
