"""Robustness sweeps: cases, local pool, resume, failures recorded, Dask, report page, CLI."""

import csv

import numpy as np
import pytest

import hasctl
from hasctl import registry
from hasctl.cli import main
from hasctl.model.parameters import upgraded
from hasctl.report.sweep_page import write_report
from hasctl.studies.sweep import SweepSpec, cases, parse_vary, run_sweep, summarise

LQR = registry.design("lqr", upgraded())
SPEC = SweepSpec(designs=(LQR, registry.design("skyhook", upgraded())),
                 vary={"sprung_mass": (0.8, 1.2), "oil_bulk_modulus": (0.5, 1.0)},
                 samples=2, duration=1.0)


def test_cases_are_deterministic_and_cross_designs():
    a, b = cases(SPEC), cases(SPEC)
    assert a == b and len(a) == 4
    assert {c["design"] for c in a} == {"lqr", "skyhook"}
    assert all(0.8 <= c["sprung_mass"] <= 1.2 and 0.5 <= c["oil_bulk_modulus"] <= 1.0 for c in a)
    grid = SweepSpec(designs=(LQR,), vary={"sprung_mass": [0.9, 1.1]}, road_classes=("B", "C"), duration=1.0)
    assert len(cases(grid)) == 4 and not grid.monte_carlo


def test_parse_vary_and_bad_specs():
    assert parse_vary(["sprung_mass=0.7:1.3", "piston_clearance=1,2"]) == {"sprung_mass": (0.7, 1.3),
                                                                         "piston_clearance": [1.0, 2.0]}
    for bad in ("sprung_mass", "sprung_mass=2:1", "sprung_mass=a,b"):
        with pytest.raises(ValueError, match="--vary"):
            parse_vary([bad])
    with pytest.raises(ValueError, match="not a Parameters field"):
        SweepSpec(designs=(LQR,), vary={"wheel_colour": (1, 2)})
    with pytest.raises(ValueError, match="positive"):
        SweepSpec(designs=(LQR,), vary={"sprung_mass": (-1.0, 2.0)})


@pytest.mark.slow
def test_local_pool_equals_in_process_and_resumes(tmp_path):
    one = run_sweep(SPEC, out=tmp_path / "a", workers=1)
    two = run_sweep(SPEC, out=tmp_path / "b", workers=2)
    assert one["ran"] == two["ran"] == 4 and one["failed"] == 0
    key = lambda rows: {r["case"]: r["body_acc_rms_ratio"] for r in rows}
    assert key(one["rows"]) == key(two["rows"])                              # same numbers either way
    again = run_sweep(SPEC, out=tmp_path / "a", workers=1, resume=True)
    assert again["ran"] == 0 and again["skipped"] == 4 and len(again["rows"]) == 4
    npz = np.load(tmp_path / "a" / "results.npz")
    assert npz["body_acc_rms_ratio"].shape == (4,)


def test_an_interrupted_sweep_resumes(tmp_path):
    out = tmp_path / "c"
    run_sweep(SPEC, out=out, workers=1)
    with (out / "results.csv").open() as f:                 # keep the header and the first row only
        lines = f.readlines()
    (out / "results.csv").write_text("".join(lines[:2]))
    res = run_sweep(SPEC, out=out, workers=1, resume=True)
    assert res["skipped"] == 1 and res["ran"] == 3 and len(res["rows"]) == 4


class _Unstable:
    """A controller that fails on the heavier cars (a numerical failure at run time, not bad input)."""

    name, dt, measurements, commands = "unstable", 1e-3, ("susp_vel",), ("valve_command",)

    def reset(self):
        self.k = 0

    def step(self, t, m):
        return np.array([np.nan if abs(m[0]) > 0.02 and t > 0.2 else 0.0])


def test_failed_runs_are_recorded_not_lost(tmp_path):
    """A run that fails numerically: the row carries the error; the sweep completes."""
    bad_design = hasctl.Design.custom("unstable", _Unstable(), params=upgraded())
    spec = SweepSpec(designs=(bad_design,), vary={"sprung_mass": [1.0, 1.05]}, duration=1.0)
    res = run_sweep(spec, out=tmp_path, workers=1)
    assert res["ran"] == 2 and res["failed"] >= 1
    bad = [r for r in res["rows"] if r["error"]]
    assert "non-finite command" in bad[0]["error"]
    assert summarise(res["rows"], spec)["unstable"]["failed"] == res["failed"]
    page = write_report(res["rows"], spec, tmp_path)
    assert "Failed runs" in open(page).read()


@pytest.mark.slow
def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        res = run_sweep(SPEC, out=tmp_path, dask_client=client)
    assert res["ran"] == 4 and res["failed"] == 0
    local = run_sweep(SPEC, out=tmp_path / "local", workers=1)
    assert {r["case"]: r["body_acc_rms_ratio"] for r in res["rows"]} == \
        {r["case"]: r["body_acc_rms_ratio"] for r in local["rows"]}


def test_cli_sweep_and_report(tmp_path, capsys):
    assert main(["sweep", "--designs", "lqr", "--vary", "sprung_mass=0.9:1.1", "--samples", "2", "--duration", "1",
                 "--workers", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "2 runs (0 resumed, 0 failed)" in out and "sweep.html" in out
    html = (tmp_path / "sweep.html").read_text()
    assert "<svg" in html and "Worst cases" in html and "meets the limits" in html
    with (tmp_path / "results.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 2


@pytest.mark.parametrize("argv", [["--vary", "foo=1:2"], ["--vary", "sprung_mass=3:1"], ["--road-class", "Z"],
                                  ["--speed-kmh", "-5"], ["--designs", "nope"]])
def test_cli_bad_input_exit_2(argv, tmp_path, capsys):
    assert main(["sweep", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1


def test_batched_cases_are_the_case_by_case_rows():
    """A worker's batch (one simulate_many for the design, one for the passive cars) gives each case's
    row as run_case does, for perturbed cars on different roads."""
    from hasctl.studies.sweep import run_case, run_cases

    spec = SweepSpec(designs=(LQR,), vary={"sprung_mass": (0.8, 1.2), "oil_bulk_modulus": (0.6, 1.0)}, samples=3,
                     duration=0.5, road_seeds=(1, 2, 3))
    group = cases(spec)
    batched = run_cases(group, spec, designs=spec.designs)
    for c, row in zip(group, batched):
        one = run_case(c, spec, designs=spec.designs)
        assert row["error"] == one["error"] == "" and row["warnings"] == one["warnings"]
        for k, v in one.items():
            if k.endswith("_ratio") or k in ("body_acc_rms", "susp_travel_peak"):
                assert row[k] == pytest.approx(v, rel=1e-10), k
    assert len({round(r["body_acc_rms"], 9) for r in batched}) == 3          # three different cars and roads


def _spec(**kw):
    base = dict(designs=(LQR,), vary={"sprung_mass": (0.9, 1.1)}, samples=3, duration=0.3)
    base.update(kw)
    return SweepSpec(**base)


def test_resume_drops_a_torn_last_line_and_reruns_its_case(tmp_path):
    spec = _spec()
    first = run_sweep(spec, out=tmp_path, workers=1)
    path = tmp_path / "results.csv"
    text = path.read_text()
    path.write_text(text[: text.rstrip("\n").rfind("\n") + 1] + text.rstrip("\n").splitlines()[-1][:25])  # torn
    again = run_sweep(spec, out=tmp_path, workers=1, resume=True)
    assert again["ran"] == 1 and again["skipped"] == 2
    with path.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3 and all(None not in r for r in rows)
    assert sorted(r["case"] for r in rows) == sorted(r["case"] for r in first["rows"])


def test_resume_with_another_spec_is_refused_and_a_failed_start_keeps_the_results(tmp_path, capsys):
    run_sweep(_spec(), out=tmp_path, workers=1)
    before = (tmp_path / "results.csv").read_text()
    with pytest.raises(ValueError, match="holds a sweep with another spec .*duration"):
        run_sweep(_spec(duration=0.4), out=tmp_path, workers=1, resume=True)
    assert main(["sweep", "--designs", "lqr", "--vary", "sprung_mass=0.9:1.1", "--samples", "3", "--duration", "0.4",
                 "--resume", "--out", str(tmp_path)]) == 2
    assert "another spec" in capsys.readouterr().err
    assert (tmp_path / "results.csv").read_text() == before


@pytest.mark.parametrize("argv, message", [
    (["--vary", "name=1,2"], "'name' is not a Parameters field"),
    (["--vary", "sprung_mass=0.9:1.1", "--road-seeds", "-1"], "road seeds"),
    (["--vary", "sprung_mass=0.9:1.1", "--speed-kmh", "1e9"], "km/h must be in"),
    (["--vary", "piston_clearance=1:1e6"], "is not a valid car"),
    (["--vary", "sprung_mass=0.9:1.1", "--samples", "100000000"], "samples"),
])
def test_deterministic_bad_sweep_input_exits_2_before_running(argv, message, tmp_path, capsys):
    assert main(["sweep", "--designs", "lqr", *argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "results.csv").exists()


def test_workers_end_with_a_killed_sweep(tmp_path):
    """SIGKILL of the sweep's process (what a batch scheduler may send): its workers end too."""
    import os
    import signal
    import subprocess
    import sys
    import time

    marker = f"hasctl-sweep-test-{os.getpid()}"
    env = dict(os.environ, HASCTL_SWEEP_TEST=marker)
    cmd = [sys.executable, "-m", "hasctl.cli", "sweep", "--designs", "mpc", "--vary", "sprung_mass=0.9:1.1",
           "--samples", "400", "--duration", "5", "--workers", "2", "--out", str(tmp_path)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def workers():
        found = []
        for pid in os.listdir("/proc"):
            if pid.isdigit() and int(pid) != proc.pid:
                try:
                    if marker.encode() in open(f"/proc/{pid}/environ", "rb").read():
                        found.append(int(pid))
                except OSError:
                    pass
        return found

    deadline = time.time() + 60
    while len(workers()) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert len(workers()) >= 2, "the sweep started no workers"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.time() + 10
    while workers() and time.time() < deadline:
        time.sleep(0.2)
    assert not workers()
