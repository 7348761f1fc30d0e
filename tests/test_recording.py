"""Metrics accumulated as the run goes against time_metrics on the whole run; a decimated record."""

import math

import numpy as np
import pytest

import hasctl
from hasctl import registry
from hasctl.model.parameters import upgraded
from hasctl.roads import bump, iso8608
from hasctl.simulation.metrics import time_metrics


def _whole_run_metrics(res, plant):
    p = plant.params
    static = float(plant.reference.x[plant.state_index("tyre_ext")]) * -p.tyre_stiffness
    cmd = res.u[:-1, 0] if plant.input_names[0] == "valve_command" else None
    return time_metrics(t=res.t, signals=res.signals, static_tyre_load=static, travel_limit=res.info["travel_limit"],
                        commands=cmd)


@pytest.mark.parametrize("name, engine, fault", [("lqr", "fused", None), ("lqr", "fused", "supply-leak@0.3"),
                                                 ("skyhook", "python", None), ("mpc", "compiled", None),
                                                 ("passive", "fused", None)])
def test_streamed_metrics_are_the_whole_runs(name, engine, fault):
    d = registry.design(name, upgraded())
    plant = d.build_plant()
    road = iso8608("C", speed=60 / 3.6, duration=1.5, seed=2)
    res = hasctl.simulate(plant, d.controller, road, engine=engine, fault=fault, noise=d.sensor_noise)
    assert res.info["engine"] == engine and len(res.t) == len(road.t)
    ref = _whole_run_metrics(res, plant)
    for k, v in ref.items():
        if isinstance(v, str):
            assert res.metrics[k] == v
        elif math.isnan(v):
            assert math.isnan(res.metrics[k]), k
        else:
            assert res.metrics[k] == pytest.approx(v, rel=1e-11, abs=1e-14), k


def test_decimated_record_keeps_the_full_rate_metrics_and_warnings():
    d = registry.design("lqr", upgraded())
    plant = d.build_plant()
    road = bump(0.1, speed=40 / 3.6, duration=2.5)             # a hard bump: stops and warnings
    full = hasctl.simulate(plant, d.controller, road)
    dec = hasctl.simulate(plant, d.controller, road, record=50)
    assert dec.metrics == full.metrics and dec.warnings == full.warnings and full.warnings
    assert np.array_equal(dec.t, road.t[::50]) and np.array_equal(dec.x, full.x[::50])
    assert np.array_equal(dec.output("susp_travel"), full.output("susp_travel")[::50])
    assert dec.info["record"] == 50
    with pytest.raises(ValueError, match="record 0 must be a positive integer"):
        hasctl.simulate(plant, d.controller, road, record=0)
