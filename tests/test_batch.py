"""simulate_many: each run of the mapped batch is the single-run fused engine's, to the last digit."""

import numpy as np
import pytest

import hasctl
from hasctl import registry
from hasctl.model.parameters import upgraded
from hasctl.roads import bump, iso8608


@pytest.fixture(scope="module")
def lqr():
    return registry.design("lqr", upgraded())


def test_each_batch_run_is_the_single_run(lqr):
    roads = [iso8608("C", speed=60 / 3.6, duration=1.0, seed=s) for s in (3, 4, 5)] + \
            [bump(0.05, speed=40 / 3.6, duration=1.0)]
    noise = {next(iter(lqr.controller.measurements)): 0.01}
    runs = hasctl.simulate_many(lqr, roads, noise=noise, seed=7, threads=2)
    for i, (road, r) in enumerate(zip(roads, runs)):
        one = hasctl.simulate(lqr.build_plant(), lqr.controller, road, noise=noise, seed=7 + i)
        assert r.info["engine"] == "fused-batch" and one.info["engine"] == "fused"
        assert np.array_equal(r.x, one.x) and np.array_equal(r.u, one.u)
        assert r.metrics == one.metrics and r.warnings == one.warnings
    assert runs[0].metrics != runs[1].metrics                         # different roads, different runs


def test_batch_of_the_passive_car_and_a_perturbed_car():
    from dataclasses import replace

    d = registry.design("passive", upgraded())
    car = replace(upgraded(), sprung_mass=1.2 * upgraded().sprung_mass)
    roads = [iso8608("C", speed=60 / 3.6, duration=0.5, seed=s) for s in range(2)]
    runs = hasctl.simulate_many(d, roads, params=car, threads=1)
    one = hasctl.simulate(d.build_plant(car), None, roads[1])
    assert np.array_equal(runs[1].x, one.x)


def test_bad_batches_are_refused(lqr):
    roads = [iso8608("C", speed=60 / 3.6, duration=0.5, seed=0), iso8608("C", speed=60 / 3.6, duration=0.6, seed=0)]
    with pytest.raises(ValueError, match="another time grid"):
        hasctl.simulate_many(lqr, roads)
    with pytest.raises(ValueError, match="non-empty sequence"):
        hasctl.simulate_many(lqr, [])
    with pytest.raises(ValueError, match="runs LTI designs"):
        hasctl.simulate_many(registry.design("mpc", upgraded()), roads[:1])
    with pytest.raises(ValueError, match="threads"):
        hasctl.simulate_many(lqr, roads[:1], threads=0)
    with pytest.raises(ValueError, match="takes a hasctl.Design"):
        hasctl.simulate_many("lqr", roads[:1])
