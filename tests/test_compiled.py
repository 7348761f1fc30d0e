"""The compiled engines against the Python loop they replace: the linear MPCs' whole closed loop in C,
and the Python loop's ctypes calls of the compiled plant step and measurements.

The Python loop with the Python MPC (qpOASES through CasADi) is the reference; the compiled loop runs
the exported C move (DAQP).  Same moves to 1e-7, same fallback counts, the same supply-monitor trip.
"""

import numpy as np
import pytest

import hasctl
from hasctl import registry
from hasctl.model.parameters import upgraded
from hasctl.roads import bump, iso8608
from hasctl.simulation.closedloop import native_measurement, native_step
from hasctl.simulation.compiled import native_controller
from hasctl.studies.evaluate import scenario_road


@pytest.fixture(scope="module")
def designs():
    out = {n: registry.design(n, upgraded()) for n in ("mpc", "mpc-preview", "nmpc", "nmpc-preview", "nmpc-scheduled")}
    if native_controller(out["mpc"].controller)[0] is None:
        pytest.skip("no C compiler: the compiled loop is not available")
    return out


def _both(design, road, **kw):
    plant = design.build_plant()
    a = hasctl.simulate(plant, design.controller, road, engine="python", **kw)
    info_py = dict(design.controller.info)
    b = hasctl.simulate(plant, design.controller, road, **kw)
    return a, b, info_py, dict(design.controller.info)


@pytest.mark.parametrize("name, road", [("mpc", scenario_road("bump15-30")),
                                        ("mpc-preview", iso8608("C", speed=60 / 3.6, duration=1.0, seed=3)),
                                        ("nmpc", scenario_road("bump15-30")),
                                        ("nmpc-preview", iso8608("C", speed=60 / 3.6, duration=1.0, seed=3)),
                                        ("nmpc-scheduled", iso8608("D", speed=60 / 3.6, duration=1.0, seed=3))])
def test_compiled_mpc_loop_reproduces_the_python_loop(designs, name, road):
    d = designs[name]
    a, b, ia, ib = _both(d, road, noise=d.sensor_noise, seed=4)
    assert a.info["engine"] == "python" and b.info["engine"] == "compiled"
    assert np.max(np.abs(a.u[:, 0] - b.u[:, 0])) <= 1e-7
    assert np.allclose(a.x, b.x, rtol=1e-7, atol=1e-9 * np.abs(a.x).max())
    assert ia["solves"] == ib["solves"] == -(-(len(road.t) - 1) // d.controller.inner.every)
    assert ia["fallbacks"] == ib["fallbacks"] and ia.get("active_travel") == ib.get("active_travel")
    assert b.info["mpc_solves"] == ib["solves"] and len(ib["solve_times"]) == ib["solves"]
    assert 0 < b.info["mpc_solve_median_s"] < 5e-3
    for k, v in a.metrics.items():
        if isinstance(v, float):
            assert b.metrics[k] == pytest.approx(v, rel=1e-6, abs=1e-9), k
    assert a.warnings == b.warnings


@pytest.mark.parametrize("fault", ["supply-leak@0.2", "valve-stuck@0.3", "sensor-dropout@0.3:v_body"])
def test_compiled_mpc_loop_under_faults_delay_and_noise(designs, fault):
    """A plant fault switches to the faulted plant's compiled step; a dropout freezes the measurement;
    the delay line and the noise are the Python loop's; the supply monitor trips at the same sample."""
    d = designs["mpc"]
    road = bump(0.05, speed=60 / 3.6, duration=1.2)
    a, b, ia, ib = _both(d, road, fault=fault, delay=2e-3, noise=d.sensor_noise, seed=1)
    assert b.info["engine"] == "compiled"
    assert np.max(np.abs(a.u[:, 0] - b.u[:, 0])) <= 1e-7
    assert ia["fallbacks"] == ib["fallbacks"]
    assert a.info.get("tripped_at") == b.info.get("tripped_at")
    if fault.startswith("supply-leak"):            # the supply falls (0.67 s after the leak): the monitor acts
        assert 0.2 < b.info["tripped_at"] < 1.2
    assert a.warnings == b.warnings


def test_compiled_engine_is_refused_clearly_where_it_does_not_apply(designs):
    lqr = registry.design("lqr", upgraded())
    road = bump(0.05, speed=60 / 3.6, duration=0.2)
    with pytest.raises(ValueError, match="the compiled engine needs a controller with generated C"):
        hasctl.simulate(lqr.build_plant(), lqr.controller, road, engine="compiled")

    class Hold:
        name, dt, measurements, commands = "hold", 1e-3, ("susp_vel",), ("valve_command",)

        def reset(self):
            pass

        def step(self, t, m):
            return np.zeros(1)

    with pytest.raises(ValueError, match="no generated C for a Hold"):
        hasctl.simulate(lqr.build_plant(), Hold(), road, engine="compiled")


def test_python_loop_calls_the_compiled_step_and_measurements_natively():
    """A controller written in Python runs around the ctypes-called plant step; it gives the fused
    engine's answer for the same static gain (the fused loop runs the gain as a LinearController)."""
    plant = hasctl.HydraulicSuspension(upgraded())
    assert native_step(plant, (1e-3, 8, None, False)) is not None
    meas = native_measurement(plant, ("susp_vel", "p_supply"))
    x, u = plant.reference.x, np.r_[0.0, 0.0]
    assert np.allclose(meas(x, u), [0.0, plant.reference.output("p_supply")], rtol=1e-12, atol=1e-12)

    class Gain:
        name, dt, measurements, commands = "gain", 1e-3, ("susp_vel",), ("valve_command",)

        def reset(self):
            pass

        def step(self, t, m):
            return np.array([min(1.0, max(-1.0, -2.0 * m[0]))])

    lin = hasctl.LinearController(A=np.zeros((0, 0)), B=np.zeros((0, 1)), C=np.zeros((1, 0)), D=np.array([[-2.0]]),
                                  dt=1e-3, measurements=("susp_vel",), commands=("valve_command",),
                                  m0=np.zeros(1), u0=np.zeros(1), name="gain")
    road = iso8608("C", speed=60 / 3.6, duration=1.0, seed=2)
    a = hasctl.simulate(plant, Gain(), road)
    b = hasctl.simulate(plant, lin, road)
    assert a.info["engine"] == "python" and b.info["engine"] == "fused"
    assert np.allclose(a.u, b.u, rtol=1e-9, atol=1e-12)
    assert np.allclose(a.x, b.x, rtol=1e-9, atol=1e-9 * np.abs(a.x).max())
