"""Inputs that used to give silent nonsense or unbounded cost: refused with the numbers, or routed."""

import time

import numpy as np
import pytest

import hasctl
from hasctl import registry
from hasctl.cli import main
from hasctl.model.parameters import upgraded
from hasctl.roads import iso8608


@pytest.mark.parametrize("argv, message", [(["--dt", "0.5"], "too coarse"), (["--speed-kmh", "1e9"], "ISO band"),
                                           (["--duration", "0.05", "--speed-kmh", "5"], "ISO band")])
def test_a_road_that_cannot_hold_the_iso_band_is_refused(argv, message, capsys):
    assert main(["simulate", "--design", "lqr", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_iso8608_arguments_are_checked():
    with pytest.raises(ValueError, match="waviness -50 must be in"):
        iso8608("C", speed=10.0, duration=1.0, seed=0, waviness=-50)
    with pytest.raises(ValueError, match="holds only 0 % of the ISO band"):
        iso8608("C", speed=1e9, duration=1.0, seed=0)
    with pytest.raises(ValueError, match="of the ISO band"):
        iso8608("C", speed=16.7, duration=20.0, seed=0, dt=0.1)
    road = iso8608("C", speed=300 / 3.6, duration=1.0, seed=0)          # the fastest a sweep takes: accepted
    assert np.std(road.velocity) > 0


def test_a_long_delay_runs_the_python_loop_at_its_normal_cost():
    d = registry.design("lqr", upgraded())
    road = iso8608("C", speed=60 / 3.6, duration=1.0, seed=1)
    t0 = time.perf_counter()
    res = hasctl.simulate(d.build_plant(), d.controller, road, delay=0.5)
    assert res.info["engine"] == "python" and res.info["delay_samples"] == 500
    assert time.perf_counter() - t0 < 20.0                          # the fused loop took 80 s here
    short = hasctl.simulate(d.build_plant(), d.controller, road, delay=2e-3)
    assert short.info["engine"] == "fused"


def test_the_python_mpc_is_repeatable_run_after_run():
    m = registry.design("mpc", upgraded())
    road = iso8608("C", speed=60 / 3.6, duration=0.5, seed=2)
    a = hasctl.simulate(m.build_plant(), m.controller, road, engine="python")
    b = hasctl.simulate(m.build_plant(), m.controller, road, engine="python")
    assert np.array_equal(a.u, b.u)


def _api_calls():
    from hasctl.roads import bump

    P = upgraded()
    d = registry.design("lqr", P)
    road = iso8608("C", speed=10.0, duration=0.2, seed=0)
    plant = d.build_plant()
    return {
        "seed": lambda: iso8608("C", speed=10, duration=1, seed=1.5),
        "height": lambda: bump("a", speed=10, duration=1),
        "road": lambda: hasctl.simulate(plant, d.controller, "iso8608:C"),
        "plant": lambda: hasctl.simulate(None, d.controller, road),
        "controller": lambda: hasctl.simulate(plant, "lqr", road),
        "noise": lambda: hasctl.simulate(plant, d.controller, road, noise=[1]),
        "seed ": lambda: hasctl.simulate(plant, d.controller, road, seed="a"),
        "delay": lambda: hasctl.simulate(plant, d.controller, road, delay="a"),
        "op": lambda: plant.linearize("op"),
        "record": lambda: hasctl.simulate(plant, d.controller, road, record=2.5),
    }


@pytest.mark.parametrize("argument", list(_api_calls()))
def test_api_arguments_of_the_wrong_kind_raise_a_value_error_naming_them(argument):
    with pytest.raises(ValueError) as info:
        _api_calls()[argument]()
    assert argument.strip() in str(info.value)
