"""The compile cache: a damaged or swapped library is rebuilt, an unusable cache falls back to CasADi's
VM with one message, libraries get the user's umask."""

import os
import stat

import casadi as ca
import numpy as np
import pytest

from hasctl import jit


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HASCTL_CACHE", str(tmp_path))
    monkeypatch.delenv("HASCTL_JIT", raising=False)
    if not jit.shutil.which("gcc"):
        pytest.skip("no gcc")
    return tmp_path / "jit"


def _fun(name, k):
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [k * x])


def _replace(path, data):
    """Another process damaging the cached file (a new inode: this process keeps its loaded copy)."""
    data = bytes(data)
    path.unlink()
    path.write_bytes(data)


def test_truncated_and_swapped_libraries_are_rebuilt(cache, capsys):
    f, info = jit.compile_info(_fun("twice", 2.0))
    assert not info["cache_hit"] and float(f(3.0)) == 6.0
    so = next(cache.glob("twice-*.so"))
    assert jit.compile_info(_fun("twice", 2.0))[1]["cache_hit"]
    _replace(so, so.read_bytes()[:500])                           # truncated: loading it could kill the process
    f, info = jit.compile_info(_fun("twice", 2.0))
    assert not info["cache_hit"] and float(f(3.0)) == 6.0
    assert "fails its checksum" in capsys.readouterr().err
    _, other = jit.compile_info(_fun("twice", 5.0))              # same name, other code: another key
    _replace(so, open(other["path"], "rb").read())                # a valid library, the wrong one
    f, info = jit.compile_info(_fun("twice", 2.0))
    assert not info["cache_hit"] and float(f(3.0)) == 6.0       # rebuilt, not the wrong numbers


def test_unusable_cache_falls_back_with_one_message(tmp_path, monkeypatch, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("HASCTL_CACHE", str(blocker / "under"))
    monkeypatch.setattr(jit, "_WARNED", set())
    f, info = jit.compile_info(_fun("thrice", 3.0))
    assert "path" not in info and "not usable" in info["reason"] and float(f(2.0)) == 6.0   # CasADi's VM
    jit.compile_info(_fun("four", 4.0))
    err = capsys.readouterr().err
    assert err.count("is not usable") == 1 and "Traceback" not in err


def test_libraries_follow_the_umask(cache):
    old = os.umask(0o027)
    try:
        _, info = jit.compile_info(_fun("umasked", 7.0))
    finally:
        os.umask(old)
    mode = stat.S_IMODE(os.stat(info["path"]).st_mode)
    assert mode == 0o750
    assert np.isclose(float(jit.compiled(_fun("umasked", 7.0))(1.0)), 7.0)
