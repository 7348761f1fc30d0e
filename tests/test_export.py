"""C export (issue 11, LTI designs): gcc compiles it, and it reproduces the Python controller to 1e-9."""

import shutil
import subprocess

import numpy as np
import pytest

from hasctl import registry
from hasctl.cli import main
from hasctl.closedloop import simulate
from hasctl.export import export_design
from hasctl.faults import Fault
from hasctl.parameters import upgraded
from hasctl.roads import iso8608

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc not installed")


def _measurements(res, names):
    cols = []
    for n in names:
        cols.append(res.x[:, res.state_names.index(n)] if n in res.state_names else res.output(n))
    return np.column_stack(cols)[:-1]


def _build(tmp_path, design):
    files = export_design(design, upgraded(), out=tmp_path)
    exe = tmp_path / "harness"
    c_files = [f for f in files if f.endswith(".c")]
    subprocess.run([GCC, "-std=c99", "-O2", "-Wall", "-Werror", "-pedantic", *c_files, "-o", str(exe)], check=True)
    return exe


@pytest.mark.parametrize("design, fault", [("lqr", None), ("lqg", None), ("skyhook", None), ("hinf-ls", None),
                                           ("lqr", "supply-leak@0.2")])
def test_c_controller_reproduces_python(tmp_path, design, fault):
    """Recorded closed-loop measurements (with a fault: the monitor trips) fed to both: <= 1e-9."""
    plant, ctrl = registry.build(design, upgraded())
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
    assert "ns per step" in txt
    assert main(["export", "--design", "lqr", "--params", "upgraded", "--out", str(tmp_path / "cli")]) == 0
    assert (tmp_path / "cli" / "lqr.h").exists()


def test_mpc_export_is_a_clear_error(tmp_path, capsys):
    assert main(["export", "--design", "mpc", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "not a linear controller" in err
