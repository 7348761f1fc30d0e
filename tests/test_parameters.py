"""Parameters: Table 10 verbatim, metadata on every field, validation naming the field."""

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hasctl import Parameters
from hasctl.model.parameters import changed_fields, field_info, thesis

NUMERIC = [f.name for f in dataclasses.fields(Parameters) if f.type in ("float", float)]

# Table 10 of the seed, in its own units, converted here independently of parameters.py.
TABLE10 = {
    "pump_speed": 1470 * 2 * math.pi / 60, "pump_displacement": 3.8038e-6, "oil_density": 850.0,
    "discharge_coefficient": 0.61, "oil_bulk_modulus": 1.6e9, "spring_stiffness": 16812.0,
    "tyre_stiffness": 190000.0, "damping": 1000.0, "sprung_mass": 290.0, "unsprung_mass": 59.0,
    "piston_mass": 2.5, "gravity": 9.81, "accumulator_bulk_modulus": 1.2e9,
    "accumulator_volume": 1.13e-4, "chamber_volume_a": 5.30e-4, "chamber_volume_b": 5.85e-4,
    "piston_diameter": 0.0517, "piston_length": 0.050, "oil_viscosity": 1e-3,
    "piston_clearance": 8.3e-5, "stroke": 0.35, "vehicle_speed": 60 / 3.6,
}


def test_thesis_holds_table10_verbatim():
    p = thesis()
    for name, value in TABLE10.items():
        assert getattr(p, name) == pytest.approx(value, rel=1e-15), name
        assert "Table 10" in field_info(name)["source"], name


@pytest.mark.parametrize("name", NUMERIC)
def test_every_field_has_unit_and_source(name):
    info = field_info(name)
    assert info["unit"] and info["source"]


@pytest.mark.parametrize("name", ["accumulator_bulk_modulus", "oil_viscosity", "piston_clearance"])
def test_implausible_seed_values_carry_a_note(name):
    assert "Implausible" in field_info(name)["note"]


def test_completions_cite_a_source():
    for name in ("relief_cracking_pressure", "relief_flow_gradient", "valve_area_gradient",
                 "valve_null_leakage", "spool_stroke", "spool_time_constant", "line_length",
                 "line_diameter", "port_volume", "return_pressure"):
        assert name not in TABLE10
        assert len(field_info(name)["source"]) > 20, name


def test_valve_area_gradient_passes_pump_flow_at_rated_drop():
    """ISO 10770-1 rating: full stroke, 3.5 MPa per edge -> the pump flow."""
    p = thesis()
    q = p.discharge_coefficient * p.valve_full_area * math.sqrt(2 * 3.5e6 / p.oil_density)
    assert q == pytest.approx(p.pump_flow, rel=1e-12)


def test_leakage_conductance_is_the_laminar_annulus_formula():
    p = thesis()
    # R17 = 12 mu L / (pi D c^3)  (seed 6.5)
    r17 = 12 * 1e-3 * 0.050 / (math.pi * 0.0517 * 8.3e-5 ** 3)
    assert 1.0 / p.leakage_conductance == pytest.approx(r17, rel=1e-12)
    assert r17 == pytest.approx(6.4607e9, rel=1e-4)


@pytest.mark.parametrize("name", NUMERIC)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_rejected_naming_the_field(name, bad):
    with pytest.raises(ValueError, match=f"Parameters.{name}: "):
        dataclasses.replace(thesis(), **{name: bad})


POSITIVE = [n for n in NUMERIC if field_info(n)["bounds"][0] == 0.0]


@pytest.mark.parametrize("name", POSITIVE)
def test_negative_values_rejected(name):
    with pytest.raises(ValueError, match=rf"Parameters\.{name}: -1\.0 .* allowed range"):
        dataclasses.replace(thesis(), **{name: -1.0})


@pytest.mark.parametrize("name", [n for n in POSITIVE if field_info(n)["bounds"][2]])
def test_zero_rejected_where_physics_forbids(name):
    with pytest.raises(ValueError, match=f"Parameters.{name}: 0"):
        dataclasses.replace(thesis(), **{name: 0.0})


def test_zero_allowed_where_physical():
    for name in ("damping", "piston_mass", "bypass_area"):
        dataclasses.replace(thesis(), **{name: 0.0})
    with pytest.raises(ValueError, match="pump_speed"):      # a stopped pump is the pump-loss fault
        dataclasses.replace(thesis(), pump_speed=0.0)


def test_cross_field_checks():
    with pytest.raises(ValueError, match="chamber_volume_a"):
        dataclasses.replace(thesis(), chamber_volume_a=1e-4)
    with pytest.raises(ValueError, match="discharge_coefficient"):
        dataclasses.replace(thesis(), discharge_coefficient=1.5)
    with pytest.raises(ValueError, match="relief_smoothing_pressure.*a tenth"):
        dataclasses.replace(thesis(), relief_smoothing_pressure=2e7)
    with pytest.raises(ValueError, match="piston_clearance"):
        dataclasses.replace(thesis(), piston_clearance=0.03)


def test_non_numbers_rejected():
    with pytest.raises(ValueError, match="sprung_mass"):
        dataclasses.replace(thesis(), sprung_mass="290")


def test_changed_fields():
    p = dataclasses.replace(thesis(), pump_speed=100.0, name="slow pump")
    assert changed_fields(p) == {"pump_speed": (thesis().pump_speed, 100.0)}


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(POSITIVE), value=st.floats(max_value=0.0, allow_nan=False))
def test_property_nonpositive_rejected_or_allowed_by_bounds(name, value):
    lo, hi, strict = field_info(name)["bounds"]
    if value == 0.0 and not strict:
        dataclasses.replace(thesis(), **{name: value})
    else:
        with pytest.raises(ValueError, match=name):
            dataclasses.replace(thesis(), **{name: value})
