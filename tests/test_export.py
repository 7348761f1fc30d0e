"""C export (LTI designs and the linear MPCs): gcc compiles it, and it reproduces the Python controller."""

import shutil
import subprocess

import numpy as np
import pytest

from hasctl import registry
from hasctl.cli import main
from hasctl.export import export
from hasctl.export.mpc import daqp_build_flags
from hasctl.model.faults import Fault
from hasctl.model.parameters import upgraded
from hasctl.model.roads import iso8608
from hasctl.simulation.closedloop import simulate
from hasctl.studies.evaluate import scenario_road
from hasctl.synthesis.linear_mpc import previewed_road

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc not installed")


def _measurements(res, names):
    cols = []
    for n in names:
        cols.append(res.x[:, res.state_names.index(n)] if n in res.state_names else res.output(n))
    return np.column_stack(cols)[:-1]


def _build(tmp_path, design):
    files = export(registry.design(design, upgraded()), out=tmp_path)
    exe = tmp_path / "harness"
    c_files = [f for f in files if f.endswith(".c")]
    subprocess.run([GCC, "-std=c99", "-O2", "-Wall", "-Werror", "-pedantic", *c_files, "-o", str(exe), "-lm"], check=True)
    return exe


@pytest.mark.parametrize("design, fault", [("lqr", None), ("lqg", None), ("skyhook", None), ("hinf-ls", None),
                                           ("lqr", "supply-leak@0.2")])
def test_c_controller_reproduces_python(tmp_path, design, fault):
    """Recorded closed-loop measurements (with a fault: the monitor trips) fed to both: <= 1e-9."""
    d = registry.design(design, upgraded())
    plant, ctrl = d.build_plant(), d.controller
    road = iso8608("C", speed=60 / 3.6, duration=2.0, seed=3)
    res = simulate(plant, ctrl, road, fault=Fault("supply-leak", 0.2) if fault else None)
    M = _measurements(res, ctrl.measurements)
    ctrl.reset()
    u_py = np.array([ctrl.step(float(t), m)[0] for t, m in zip(road.t[:-1], M)])
    exe = _build(tmp_path, design)
    out = subprocess.run([str(exe)], input=M.astype("<f8").tobytes(), capture_output=True, check=True).stdout
    u_c = np.frombuffer(out, dtype="<f8")
    assert u_c.shape == u_py.shape
    assert np.max(np.abs(u_c - u_py)) <= 1e-9
    if fault:
        assert np.all(u_c[-100:] == 0.0)            # the monitor's safe state, in C too


def test_bench_and_cli(tmp_path, capsys):
    exe = _build(tmp_path, "lqr")
    txt = subprocess.run([str(exe), "--bench", "100000"], capture_output=True, text=True, check=True).stdout
    for bad in ("0", "-5", "ten"):
        run = subprocess.run([str(exe), "--bench", bad], capture_output=True, text=True)
        assert run.returncode == 2 and "positive number of steps" in run.stderr and not run.stdout
    assert "ns per step" in txt
    assert main(["export", "--design", "lqr", "--params", "upgraded", "--out", str(tmp_path / "cli")]) == 0
    assert (tmp_path / "cli" / "lqr.h").exists()


def _mpc_records(design, road):
    """Closed-loop measurements of the Python MPC on ``road``, with the road preview the C step is given."""
    d = registry.design(design, upgraded())
    plant, ctrl = d.build_plant(), d.controller
    res = simulate(plant, ctrl, road)
    M = _measurements(res, ctrl.measurements)
    mpc = ctrl.inner
    nv = mpc.problem.move_function().size1_in(1)
    V = np.array([previewed_road(road if mpc.preview else None, float(t), mpc.dt, nv, mpc.every)
                  for t in road.t[:-1]])
    ctrl.reset()
    if mpc.preview:
        mpc.set_road(road)
    u_py = np.array([ctrl.step(float(t), m)[0] for t, m in zip(road.t[:-1], M)])
    q = mpc.problem
    nm = len(mpc.measurements)               # the rest are the supervisor's
    u_lqr = np.array([np.clip(q.lqr_move(q.x0(m[:nm])) * q.command_scale, -1, 1) for m in M[::mpc.every]])
    return np.hstack([M, V]), u_py, float(np.max(np.abs(u_py[::mpc.every] - u_lqr))), mpc


def _build_mpc(tmp_path, design):
    files = export(registry.design(design, upgraded()), out=tmp_path)
    exe = tmp_path / "harness"
    c_files = [f for f in files if f.endswith(".c")]
    subprocess.run([GCC, "-std=c99", "-O2", "-Wall", *c_files, "-o", str(exe), *daqp_build_flags()], check=True)
    return exe


@pytest.mark.parametrize("design, road", [("mpc", scenario_road("bump15-30")),
                                          ("mpc-preview", iso8608("C", speed=60 / 3.6, duration=1.0, seed=3))])
def test_c_mpc_reproduces_python(tmp_path, design, road):
    """The generated MPC (DAQP) against the Python one (qpOASES) on recorded closed-loop measurements:
    the same moves to the solvers' tolerance, with the travel constraint active on the bump."""
    R, u_py, constrained, mpc = _mpc_records(design, road)
    assert constrained > 0.05         # constraints (mpc) or the preview move it off the LQR's move
    exe = _build_mpc(tmp_path, design)
    run = subprocess.run([str(exe)], input=R.astype("<f8").tobytes(), capture_output=True, check=True)
    u_c = np.frombuffer(run.stdout, dtype="<f8")
    assert u_c.shape == u_py.shape
    assert np.max(np.abs(u_c - u_py)) <= 1e-7
    assert run.stderr.decode().strip() == f"fallbacks {mpc.info['fallbacks']}"
    bench = subprocess.run([str(exe), "--bench", "3"], input=R.astype("<f8").tobytes(), capture_output=True,
                           text=False, check=True).stdout.decode()
    assert "us per move" in bench
    bad = subprocess.run([str(exe), "--bench", "0"], input=R.astype("<f8").tobytes(), capture_output=True)
    assert bad.returncode == 2 and b"positive count" in bad.stderr


def test_mpc_export_cli(tmp_path, capsys):
    assert main(["export", "--design", "mpc", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "mpc_qp.c").exists() and (tmp_path / "Makefile").exists()
    assert "make -C" in capsys.readouterr().out


def test_nmpc_export_is_a_clear_error(tmp_path, capsys):
    assert main(["export", "--design", "nmpc", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot be exported" in err


@pytest.mark.parametrize("design, bad", [("lqr", np.nan), ("lqg", np.inf), ("hinf-ls", np.nan), ("skyhook", -np.inf)])
def test_a_failed_sensor_latches_the_safe_state_in_python_and_c(tmp_path, design, bad):
    """A NaN or infinite measurement (a failed sensor): the safe command from that sample on, in the
    Python controller and in its C export alike; never a NaN command, the state kept finite."""
    d = registry.design(design, upgraded())
    plant, ctrl = d.build_plant(), d.controller
    road = iso8608("C", speed=60 / 3.6, duration=1.0, seed=3)
    M = _measurements(simulate(plant, ctrl, road), ctrl.measurements)
    k = 400
    M[k, 0] = bad                          # one bad sample of the first sensor, good ones after it
    ctrl.reset()
    u_py = np.array([ctrl.step(float(t), m)[0] for t, m in zip(road.t[:-1], M)])
    assert np.all(np.isfinite(u_py)) and np.all(u_py[k:] == ctrl.safe_command) and np.any(u_py[:k] != 0.0)
    assert ctrl.info["tripped_at"] == pytest.approx(road.t[k]) and ctrl.info["trip_cause"] == "non-finite measurement"
    exe = _build(tmp_path, design)
    out = subprocess.run([str(exe)], input=M.astype("<f8").tobytes(), capture_output=True, check=True).stdout
    u_c = np.frombuffer(out, dtype="<f8")
    assert np.all(np.isfinite(u_c)) and np.max(np.abs(u_c - u_py)) <= 1e-9


def test_a_failed_sensor_latches_the_mpc_safe_state_in_python_and_c(tmp_path):
    R, _, _, mpc = _mpc_records("mpc", scenario_road("bump15-30"))
    d = registry.design("mpc", upgraded())
    ctrl = d.controller
    nm = len(ctrl.measurements)
    k = 300
    R[k, ctrl.measurements.index("p_supply")] = np.nan        # a failed supply transducer
    ctrl.reset()
    t = np.arange(len(R)) * mpc.dt
    u_py = np.array([ctrl.step(float(tk), r[:nm])[0] for tk, r in zip(t, R)])
    assert np.all(np.isfinite(u_py)) and np.all(u_py[k:] == ctrl.safe_command)
    exe = _build_mpc(tmp_path, "mpc")
    run = subprocess.run([str(exe)], input=R.astype("<f8").tobytes(), capture_output=True, check=True)
    u_c = np.frombuffer(run.stdout, dtype="<f8")
    assert np.all(np.isfinite(u_c)) and np.max(np.abs(u_c - u_py)) <= 1e-7
