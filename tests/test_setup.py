"""Set-up: what the README's test command installs is what the tests import, and the README says what a
fresh machine needs (Python, gcc, Chromium) where a reader starts."""

import ast
import importlib.metadata as md
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import casadi as ca
import pytest
from packaging.requirements import Requirement

import hasctl
from hasctl import jit

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
README = (ROOT / "README.md").read_text()
FIRST_SCREEN = "\n".join(README.splitlines()[:30])


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _installed_by_test_extra() -> set[str]:
    """Distributions the README's ``pip install -e '.[test]'`` asks for by name: the dependencies, the
    test extra, and what the extras named in them (``dask[distributed]``) require."""
    reqs = [Requirement(r) for r in PYPROJECT["project"]["dependencies"]
            + PYPROJECT["project"]["optional-dependencies"]["test"]]
    out = {_norm(r.name) for r in reqs}
    for r in reqs:
        for extra in r.extras:
            for sub in md.requires(r.name) or []:
                q = Requirement(sub)
                if q.marker is not None and q.marker.evaluate({"extra": extra}):
                    out.add(_norm(q.name))
    return out


def _skipped_imports() -> set[str]:
    """Top-level modules the tests import with ``pytest.importorskip``: a test skips without them."""
    mods = set()
    for path in (ROOT / "tests").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "importorskip"
                    and node.args and isinstance(node.args[0], ast.Constant)):
                mods.add(node.args[0].value.split(".")[0])
    return mods


def test_every_optional_import_of_the_tests_is_in_the_test_extra():
    mods = _skipped_imports()
    assert {"daqp", "playwright", "distributed"} <= mods
    dists = md.packages_distributions()
    wanted = _installed_by_test_extra()
    missing = {m: dists.get(m) for m in mods if not {_norm(d) for d in dists.get(m, [])} & wanted}
    assert not missing, f"tests skip without these, and '.[test]' does not install them: {missing}"


def test_daqp_is_the_test_extras_and_importable():
    assert "daqp" in {_norm(Requirement(r).name) for r in PYPROJECT["project"]["optional-dependencies"]["test"]}
    import daqp

    assert hasattr(daqp, "Model")             # what benchmarks/mpc_speed.py's standalone route uses


def test_version_is_the_projects():
    assert PYPROJECT["project"]["version"] == hasctl.__version__ == md.version("hasctl")
    r = subprocess.run([sys.executable, "-m", "hasctl.cli", "--version"], check=False, capture_output=True, text=True)
    assert (r.returncode, r.stdout.strip(), r.stderr) == (0, f"hasctl {hasctl.__version__}", "")


def test_readme_test_command_is_what_ci_runs():
    cmds = re.findall(r"```sh\n(.*?)\n```", README, re.DOTALL)
    test_cmd = next(c for c in cmds if "'.[test]'" in c)
    assert test_cmd.strip() in (ROOT / ".ci" / "run").read_text()
    assert "pytest" in test_cmd and "-m" not in test_cmd.split("pytest", 1)[1]     # the whole suite


def test_readme_first_screen_has_the_prerequisites():
    low = FIRST_SCREEN.lower()
    requires = PYPROJECT["project"]["requires-python"]
    assert f"Python ≥ {requires.removeprefix('>=')}" in FIRST_SCREEN
    assert "gcc" in low and "casadi's virtual machine" in low            # what happens without gcc
    assert "apt-get install chromium" in FIRST_SCREEN
    ci = (ROOT / ".ci" / "run").read_text()               # CI installs what the README asks for
    assert 'missing="$missing chromium"' in ci and 'missing="$missing gcc"' in ci
    assert "apt-get install -y -qq $missing" in ci


def test_without_gcc_the_plant_step_runs_in_casadis_vm():
    """What the README promises for a machine without gcc: the same function, evaluated by CasADi."""
    x = ca.SX.sym("x")
    f, info = jit.compile_info(ca.Function("sq_no_gcc", [x], [x * x]), compiler="no-such-compiler-here")
    assert "CasADi VM" in info["reason"] and float(f(3.0)) == 9.0


@pytest.mark.parametrize("command", ["--version", "params --list", "designs"])
def test_console_script_runs(command):
    exe = Path(sys.executable).with_name("hasctl")
    if not exe.exists():
        pytest.skip("hasctl console script not installed in this environment")
    r = subprocess.run([str(exe), *command.split()], check=False, capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout and not r.stderr
