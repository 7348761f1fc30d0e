"""CLI: JSON on stdout, one-line errors with exit code 2, files under --out."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hasctl.cli import main

BAD = [
    ["bogus"],
    ["reproduce-seed", "--duration", "x"],
    ["reproduce-seed", "--duration", "-1"],
    ["reproduce-seed", "--duration", "nan"],
    ["reproduce-seed", "--unknown"],
    ["linearize", "--plant", "foo"],
    ["linearize", "--valve-command", "2"],
    ["linearize", "--plant", "passive", "--valve-command", "0.1"],
    ["linearize", "--reduce", "40"],
    ["linearize", "--sprung-mass", "-3"],
    ["params", "extra"],
]


@pytest.mark.parametrize("argv", BAD)
def test_bad_input_is_one_line_exit_2(argv, capsys):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_out_must_be_a_directory(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["reproduce-seed", "--out", str(f)]) == 2
    assert "not a directory" in capsys.readouterr().err


def test_reproduce_seed_json_is_one_object(capsys):
    assert main(["reproduce-seed", "--json", "--duration", "6"]) == 0
    out = capsys.readouterr().out
    assert len(out.strip().splitlines()) == 1
    obj = json.loads(out)
    assert obj["passive_drop"]["sprung_disp_final"] == pytest.approx(-0.187, abs=1e-3)
    assert "hydraulic_drop" in obj and "comparison" in obj


def test_reproduce_seed_writes_files(tmp_path, capsys):
    assert main(["reproduce-seed", "--out", str(tmp_path / "seed"), "--duration", "4"]) == 0
    names = {p.name for p in (tmp_path / "seed").iterdir()}
    assert {"seed_release.png", "seed.json", "seed.txt"} <= names
    assert (tmp_path / "seed" / "seed_release.png").stat().st_size > 10_000
    assert "static deflection" in capsys.readouterr().out


def test_linearize_json(capsys):
    assert main(["linearize", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert len(obj["A"]) == len(obj["state_names"]) == 12
    assert obj["input_names"] == ["valve_command", "road_velocity"]
    assert all(m["real"] < 0 for m in obj["modes"])
    assert {m["name"] for m in obj["modes"]} >= {"body", "wheel", "spool", "lines", "supply", "hydraulic"}
    assert obj["condition"]["A_units"] < 1e-6 * obj["condition"]["A_si"]


def test_linearize_operating_point_and_reduction(capsys):
    assert main(["linearize", "--json", "--valve-command", "0.05", "--sprung-mass", "350", "--reduce", "8"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["operating_point"]["u"]["valve_command"] == 0.05
    assert obj["operating_point"]["y"]["susp_travel"] > 0
    assert obj["reduction"]["error"] <= obj["reduction"]["bound"]
    assert main(["linearize", "--plant", "passive"]) == 0
    out = capsys.readouterr().out
    assert "modes:" in out and "body" in out and "cond(A)" in out


def test_params_lists_sources(capsys):
    assert main(["params", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["fields"]
    assert {r["name"] for r in rows} >= {"sprung_mass", "relief_cracking_pressure"}
    assert all(r["source"] for r in rows)


@pytest.mark.parametrize("command", ["reproduce-seed", "linearize", "params"])
def test_help_has_an_example(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    assert "example:" in capsys.readouterr().out


def test_console_script_no_traceback():
    exe = Path(sys.executable).with_name("hasctl")
    if not exe.exists():
        pytest.skip("hasctl console script not installed in this environment")
    r = subprocess.run([str(exe), "reproduce-seed", "--duration", "abc"], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
