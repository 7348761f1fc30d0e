"""benchmarks/mpc_speed.py at a tiny size: its QP is LinearMPC's, the peers' problem is the same QP,
solvers are checked, and a plugin or peer that cannot run is reported rather than fatal."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "mpc_speed.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("mpc_speed", PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def seq(bench):
    s = bench.record_sequence(quick=True)          # 20 solves from the bump's constrained phase
    qp = bench.CondensedQP(s["mpc"])
    return s, qp, np.array([qp.x0(m) for m in s["M"]])


@pytest.fixture(scope="module")
def ref(bench, seq):
    _, qp, X = seq
    make = bench.casadi_adapter(qp, "qpoases", {"printLevel": "none"}, "dense")
    return bench.run_solver(qp, X, make, budget=10.0, fixed_stride=1)


def test_benchmark_qp_is_linear_mpcs(bench, seq, ref):
    """The QP the benchmark times gives LinearMPC.step's moves, KKT-clean, and constraints are active."""
    s, qp, X = seq
    ctl = bench.replay_controller(s["mpc"], s["M"], repeats=1)
    assert ref["status"] == "ran" and ref["steps"] == len(X)
    assert np.abs(ctl["u"] - np.clip(ref["Z"][:, 0] * qp.su, -1, 1)).max() < 1e-9
    assert ref["fails"] == 0 and ref["kkt_max"] < 1e-9
    assert sum(qp.constrained(z, lx, la) for z, lx, la in zip(ref["Z"], ref["LX"], ref["LA"])) > 0


def test_peer_problem_is_the_same_qp(bench, seq):
    """Model, cost, slacks and constraint rows handed to the peers reproduce hasctl's condensed QP."""
    s, qp, X = seq
    chk = bench.check_peer_problem(bench.peer_problem(s["mpc"]), qp, X)
    assert chk["objective_rel"] < 1e-9 and chk["constraints_abs"] < 1e-9


def test_standalone_daqp_agrees_with_qpoases(bench, seq, ref):
    pytest.importorskip("daqp")
    _, qp, X = seq
    r = bench.run_solver(qp, X, lambda: bench._standalone_daqp(qp), budget=10.0, ref=ref["Z"])
    assert r["steps"] == len(X) and r["fails"] == 0 and r["kkt_max"] < 1e-8 and r["max_dev"] < 1e-8


def test_full_model_qp(bench, seq):
    """The full linear model (12 states) gives a QP of the same size."""
    s, _, _ = seq
    full = bench.full_model_mpc(s["mpc"])
    qp = bench.CondensedQP(full)
    assert len(full.problem.design_states) == 12 and (qp.nz, qp.nc) == (80, 140)


def test_unusable_plugin_and_missing_peer_are_reported(bench, seq, tmp_path):
    _, qp, X = seq
    r = bench.run_solver(qp, X, bench.casadi_adapter(qp, "clp", {}, "dense"), budget=5.0)   # an LP solver
    assert r["status"] == "error" and "LP" in r["reason"]
    r = bench.run_do_mpc({}, X, np.arange(2), tmp_path / "no-such-python")
    assert "error" in r                      # no such interpreter (or no usable problem): a reason, no crash
