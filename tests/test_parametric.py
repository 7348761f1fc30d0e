"""The plant's equations with its parameters as run-time inputs, against the plant's own Functions, and
one compiled plant step shared by every car of a model."""

from dataclasses import replace

import numpy as np
import pytest

import hasctl
from hasctl.model.faults import parse_fault
from hasctl.model.parametric import THETA_NAMES, output_offsets, parametric_model, theta_of
from hasctl.model.parameters import thesis, upgraded
from hasctl.simulation.cache import CACHE
from hasctl.simulation.closedloop import parametric_step, plant_step

CARS = [thesis(), upgraded(), replace(upgraded(), sprung_mass=300.0, oil_bulk_modulus=9e8, pump_speed=200.0),
        replace(upgraded(), name="pc", supply="pressure-compensated"),
        replace(upgraded(), name="ls", supply="load-sensing", bypass_pilot_pressure=1.0e6)]


def _plants(params):
    h = hasctl.HydraulicSuspension(params)
    return [h, hasctl.PassiveSuspension(params), hasctl.IdealForceSuspension(params),
            hasctl.HydraulicSuspension(params, tyre_contact="bilateral")] + \
        [h.faulted(parse_fault(f)) for f in ("pump-loss@0", "supply-leak@0", "valve-stuck@0")]


@pytest.mark.parametrize("params", CARS, ids=lambda p: p.name)
def test_parametric_equations_are_the_plants(params):
    rng = np.random.default_rng(1)
    for plant in _plants(params):
        pm, th = parametric_model(plant), theta_of(plant.params)
        for _ in range(3):
            x = plant.reference.x * (1 + 0.02 * rng.standard_normal(len(plant.state_names)))
            u = np.r_[rng.uniform(-1, 1, len(plant.input_names) - 1), rng.normal()]
            f, f0 = np.asarray(pm.rhs(x, u, th)).ravel(), np.asarray(plant.rhs(x, u)).ravel()
            assert np.allclose(f, f0, rtol=1e-12, atol=1e-12 * np.abs(f0).max()), plant
            ys = np.asarray(pm.outputs(x, u, th)).ravel()
            ny = len(plant.output_names)
            assert np.allclose(ys[:ny] - output_offsets(plant), np.asarray(plant.output(x, u)).ravel(),
                               rtol=1e-12, atol=1e-9)
            assert np.allclose(ys[ny:], np.asarray(plant.signals(x, u)).ravel(), rtol=1e-12, atol=1e-9)
    assert len(THETA_NAMES) == 46 and "sprung_mass" in THETA_NAMES and "name" not in THETA_NAMES


def test_one_compiled_step_serves_every_car():
    a, b = (hasctl.HydraulicSuspension(p) for p in CARS[1:3])
    fa, ia = parametric_step(a, dt=1e-3, substeps=8, jacobian_every=8)
    fb, ib = parametric_step(b, dt=1e-3, substeps=8, jacobian_every=8)
    assert fa is fb and CACHE.model(a) is CACHE.model(b)
    assert CACHE.entry(a) is not CACHE.entry(b)
    # each car's step puts its own parameters in: different cars move differently from the same state
    sa, sb = plant_step(a, dt=1e-3)[0], plant_step(b, dt=1e-3)[0]
    z = a.reference.x / np.asarray(a.state_scale)
    assert not np.allclose(np.asarray(sa(z, [0.5, 0.0])), np.asarray(sb(z * np.asarray(a.state_scale)
                                                                          / np.asarray(b.state_scale), [0.5, 0.0])))
    # at its own equilibrium each car stays put
    for p, s in ((a, sa), (b, sb)):
        z0 = p.reference.x / np.asarray(p.state_scale)
        assert np.allclose(np.asarray(s(z0, [0.0, 0.0])).ravel(), z0, rtol=1e-9, atol=1e-9)
