"""CLI: JSON on stdout, one-line errors with exit code 2, files under --out."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hasctl
from hasctl.cli import EXPORT_LTI, EXPORT_MPC, EXPORT_NONE, _build_parser, main, si_unit
from hasctl.linear.family import PLANTS
from hasctl.linear.scaling import unit_of
from hasctl.model.parameters import LARGE_ACCUMULATOR, SETS, UPGRADE, VEHICLE_SETS, upgraded
from hasctl.simulation.metrics import METRIC_UNITS
from hasctl.synthesis.linear_mpc import LinearMPC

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
    ["params", "--params", "racing"],
    ["params", "--list", "--params", "x"],
    ["linearize", "--params", "racing"],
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
    assert main(["linearize", "--params", "thesis", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["params"] == "thesis"
    assert len(obj["A"]) == len(obj["state_names"]) == 12
    assert obj["input_names"] == ["valve_command", "road_velocity"]
    assert all(m["real"] < 0 for m in obj["modes"])
    assert {m["name"] for m in obj["modes"]} >= {"body", "wheel", "spool", "lines", "supply", "hydraulic"}
    assert obj["condition"]["A_units"] < 1e-6 * obj["condition"]["A_si"]


def test_linearize_operating_point_and_reduction(capsys):
    assert main(["linearize", "--params", "thesis", "--json", "--valve-command", "0.05", "--sprung-mass", "350",
                 "--reduce", "8"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["operating_point"]["u"]["valve_command"] == 0.05
    assert obj["operating_point"]["y"]["susp_travel"] > 0
    assert obj["reduction"]["error"] <= obj["reduction"]["bound"]
    assert main(["linearize", "--params", "thesis", "--plant", "passive"]) == 0
    out = capsys.readouterr().out
    assert "modes:" in out and "body" in out and "cond(A)" in out


def test_params_lists_sources(capsys):
    assert main(["params", "--params", "thesis", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["fields"]
    assert {r["name"] for r in rows} >= {"sprung_mass", "relief_cracking_pressure"}
    assert all(r["source"] for r in rows)


@pytest.mark.parametrize("command", ["reproduce-seed", "linearize", "designs", "simulate", "bench", "report", "sweep",
                                     "export", "params", "identify", "experiment"])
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


def _subparsers() -> dict:
    parser = _build_parser()
    return next(a for a in parser._actions if a.dest == "command").choices


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"hasctl {hasctl.__version__}" == "hasctl 0.1.0"


def test_every_command_defaults_to_upgraded_and_says_so(capsys):
    with_params = {name for name, sub in _subparsers().items()
                   if any("--params" in a.option_strings for a in sub._actions)}
    assert with_params == {"linearize", "simulate", "report", "sweep", "size", "export", "params", "bound", "grid",
                           "identify", "experiment"}
    for name in sorted(with_params):
        opt = next(a for a in _subparsers()[name]._actions if "--params" in a.option_strings)
        if any("--vehicle" in a.option_strings for a in _subparsers()[name]._actions):
            # the default follows --vehicle: upgraded for the quarter car, saloon for the full vehicle
            assert opt.default is None and tuple(opt.choices) == (*SETS, *VEHICLE_SETS), name
        else:
            assert opt.default == "upgraded" and tuple(opt.choices) == tuple(SETS), name
        with pytest.raises(SystemExit):
            main([name, "--help"])
        assert "default upgraded" in " ".join(capsys.readouterr().out.split()), name
    with pytest.raises(SystemExit):                 # the top-level help names the same commands
        main(["--help"])
    top = " ".join(capsys.readouterr().out.split())
    assert "(linearize, simulate, bound, grid, report, sweep, size, export, params) default to the 'upgraded' set" in top
    assert main(["linearize", "--plant", "passive", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["params"] == "upgraded"
    assert main(["params", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["set"] == "upgraded"


def test_params_marks_the_changed_fields_with_their_reasons(capsys):
    assert main(["params", "--params", "upgraded", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    changed = {r["name"]: r for r in obj["fields"] if r["changed"]}
    assert set(changed) == set(UPGRADE)
    assert all(r["reason"] == UPGRADE[n][1] and r["thesis_value"] != r["value"] for n, r in changed.items())
    assert all(r["unit"] and r["source"] for r in obj["fields"])
    assert main(["params", "--params", "large-accumulator"]) == 0
    out = capsys.readouterr().out
    marked = {ln.split()[0][1:] for ln in out.splitlines() if ln.startswith("*")}
    assert marked == set(UPGRADE) and LARGE_ACCUMULATOR[1] in out
    assert main(["params", "--params", "thesis", "--json"]) == 0
    assert not any(r["changed"] for r in json.loads(capsys.readouterr().out)["fields"])


def test_params_list_one_line_per_set(capsys):
    assert main(["params", "--list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split()[0] for ln in lines] == list(SETS)
    assert [ln.split()[1] == "(default)" for ln in lines] == [n == "upgraded" for n in SETS]
    assert "valve x3" in lines[1] and "16 L of gas instead of 1 L" in lines[2]
    assert main(["params", "--list", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["default"] == "upgraded" and [s["name"] for s in obj["sets"]] == list(SETS)
    sets = {s["name"]: s for s in obj["sets"]}
    assert sets["thesis"]["changes"] == {}
    assert {k: c["reason"] for k, c in sets["upgraded"]["changes"].items()} == {k: r for k, (_, r) in UPGRADE.items()}
    assert sets["large-accumulator"]["changes"]["accumulator_volume"]["value"] == LARGE_ACCUMULATOR[0]
    assert all(s["summary"] for s in obj["sets"])


def test_every_plant_signal_has_an_si_unit():
    """The CLI's units come from the model's one table (hasctl.model.units.SIGNALS), which knows every
    signal of the three plants; the scaling's engineering units are the same table's."""
    for plant in PLANTS.values():
        p = plant(upgraded())
        for name in (*p.state_names, *p.input_names, *p.output_names):
            assert si_unit(name) is not None, name
            assert unit_of(name)[1] != "SI", name


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_linearize_json_gives_units(plant, capsys):
    assert main(["linearize", "--plant", plant, "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert main(["linearize", "--plant", plant, "--states", "si", "--json"]) == 0
    raw = json.loads(capsys.readouterr().out)
    si = {"m", "m/s", "m/s^2", "N", "Pa", "m^3/s", "rad/s", "-"}
    for kind in ("states", "inputs", "outputs"):
        assert list(obj["units"][kind]) == obj[f"{kind[:-1]}_names"]
        assert all(u in si for u in raw["units"][kind].values()), raw["units"][kind]
    assert all(u in si for kind in ("inputs", "outputs") for u in obj["units"][kind].values())
    assert obj["units"]["states"]["spring_ext"] == "mm" and raw["units"]["states"]["spring_ext"] == "m"
    assert obj["units"]["states"]["v_body"] == "m/s" and obj["units"]["outputs"]["tyre_force_dyn"] == "N"
    assert obj["state_units_system"] == "engineering" and raw["state_units_system"] == "si"
    # the same transfer functions: C and B rescale by the state units, D not at all
    assert np.allclose(np.array(obj["D"]), np.array(raw["D"]))
    if plant == "hydraulic":
        assert obj["units"]["states"]["p_supply"] == "MPa" and raw["units"]["states"]["q_line_a"] == "m^3/s"
        assert obj["units"]["inputs"]["valve_command"] == "-"
        i = obj["state_names"].index("p_a")
        assert np.allclose(np.array(obj["C"])[:, i], np.array(raw["C"])[:, i] * 1e6)
    assert main(["linearize", "--plant", plant, "--units", "engineering", "--states", "si"]) == 2
    assert "--states si goes with --units si" in capsys.readouterr().err


def test_simulate_json_gives_units_of_every_metric(capsys):
    assert main(["simulate", "--design", "passive", "--road", "bump:0.05", "--duration", "0.5", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["params"] == "upgraded"
    assert set(obj["units"]) == set(obj["metrics"])
    assert all(obj["units"][k] == METRIC_UNITS[k] for k in obj["metrics"])
    assert obj["units"]["body_acc_rms"] == "m/s^2" and obj["units"]["min_chamber_pressure"] == "Pa"


def test_sweep_json_gives_units_of_its_columns(tmp_path, capsys):
    assert main(["sweep", "--designs", "lqr", "--vary", "sprung_mass=0.9:1.1", "--samples", "1", "--duration", "0.5",
                 "--workers", "1", "--out", str(tmp_path), "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    units = obj["units"]
    with open(obj["results"]) as f:
        header = f.readline().strip().split(",")
    numeric = [c for c in header if c not in ("case", "design", "road_class", "meets", "warnings", "error")]
    assert set(numeric) <= set(units), set(numeric) - set(units)
    for col in numeric:
        if col.endswith("_ratio"):
            assert units[col] == "-" and units[col.removesuffix("_ratio")] == METRIC_UNITS[col.removesuffix("_ratio")]
    assert units["sprung_mass"] == "-" and units["speed_kmh"] == "km/h"
    for worst in obj["summary"]["lqr"]["worst"].values():
        assert set(worst) - {"case", "road_class"} <= set(units)


def test_export_help_matches_what_export_does(tmp_path, capsys):
    """The help's three lists are the catalogue, split by what hasctl.export accepts."""
    from hasctl import registry
    from hasctl.export import exportable

    assert sorted(EXPORT_LTI + EXPORT_MPC + EXPORT_NONE) == sorted(registry.names())
    p = upgraded()
    for name in registry.names():
        d = registry.design(name, p)
        assert exportable(d) == (name not in EXPORT_NONE), name
        inner = getattr(d.controller, "inner", d.controller)       # a SupplyMonitor wraps it
        assert isinstance(inner, LinearMPC) == (name in EXPORT_MPC), name
    with pytest.raises(SystemExit):
        main(["export", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "linear MPCs (mpc, mpc-preview)" in text and "script.py:function" in text and "DAQP" in text
    assert main(["export", "--design", "passive", "--out", str(tmp_path / "x")]) == 2
    assert "cannot be exported" in capsys.readouterr().err


def test_sprung_mass_help_holds_for_every_named_set(capsys):
    from hasctl.model.parameters import named

    with pytest.raises(SystemExit):
        main(["linearize", "--help"])
    assert "290 kg in every named set" in " ".join(capsys.readouterr().out.split())
    assert {named(n).sprung_mass for n in SETS} == {290.0}


def test_linearize_in_engineering_units(capsys):
    assert main(["linearize", "--params", "thesis", "--units", "engineering", "--json"]) == 0
    eng = json.loads(capsys.readouterr().out)
    assert main(["linearize", "--params", "thesis", "--states", "si", "--json"]) == 0
    si = json.loads(capsys.readouterr().out)
    assert eng["units_system"] == "engineering" and si["units_system"] == "si"
    assert eng["units"]["outputs"]["susp_travel"] == "mm" and si["units"]["outputs"]["susp_travel"] == "m"
    i, j = si["output_names"].index("susp_travel"), si["input_names"].index("road_velocity")
    assert np.asarray(eng["D"])[i, j] == pytest.approx(np.asarray(si["D"])[i, j] * 1e3, abs=1e-12)
    k = si["state_names"].index("p_a")
    assert np.asarray(eng["A"])[k, k] == pytest.approx(np.asarray(si["A"])[k, k], rel=1e-12)   # same diagonal
    assert np.linalg.cond(np.asarray(eng["A"])) < 1e-12 * np.linalg.cond(np.asarray(si["A"]))


@pytest.mark.parametrize("command", [["simulate", "--design", "lqr", "--duration", "0.2"], ["report", "--designs", "lqr"],
                                     ["sweep", "--designs", "lqr", "--vary", "sprung_mass=0.9:1.1", "--samples", "1"],
                                     ["export", "--design", "lqr"], ["reproduce-seed", "--duration", "0.2"]])
def test_unwritable_out_is_refused_before_any_work(command, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main([*command, "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hasctl: --out: cannot write to") and len(err.splitlines()) == 1


def test_outputs_follow_the_umask(tmp_path, capsys):
    import os
    import stat

    old = os.umask(0o022)
    try:
        assert main(["simulate", "--design", "passive", "--duration", "0.2", "--out", str(tmp_path)]) == 0
    finally:
        os.umask(old)
    files = [p for p in tmp_path.iterdir() if p.is_file()]
    assert files and all(stat.S_IMODE(p.stat().st_mode) == 0o644 for p in files)
