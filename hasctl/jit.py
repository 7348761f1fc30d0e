"""Compile CasADi Functions to shared libraries with gcc, cached on disk.

CasADi generates C for a Function; gcc turns it into a shared library that ``casadi.external``
loads.  The library is cached under ``$HASCTL_CACHE`` (default ``~/.cache/hasctl``) keyed by the
SHA-256 of the generated source, the compiler flags and the CasADi version, so a second run (or a
second process) loads it without recompiling.  Without gcc, or with ``HASCTL_JIT=off`` (a sweep over
many parameter sets, where each set would compile once), the Function runs in CasADi's virtual
machine (slower) and :func:`compile_info` says so.

Examples
--------
>>> import casadi as ca
>>> x = ca.SX.sym("x")
>>> f = compiled(ca.Function("sq", [x], [x * x]))
>>> float(f(3.0))
9.0
>>> f, info = compile_info(ca.Function("sq", [x], [x * x]))
>>> sorted(info)[:3]
['cache_hit', 'compile_s', 'name']
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca

__all__ = ["compiled", "compile_info", "cache_dir", "FLAGS"]

FLAGS = ("-O2", "-fPIC", "-shared")


def cache_dir() -> Path:
    """Where compiled libraries are kept."""
    return Path(os.environ.get("HASCTL_CACHE", Path.home() / ".cache" / "hasctl")) / "jit"


def compiled(fun: ca.Function, *, compiler: str = "gcc") -> ca.Function:
    """``fun`` as a compiled, cached ``casadi.external`` (or ``fun`` itself without a compiler)."""
    return compile_info(fun, compiler=compiler)[0]


def compile_info(fun: ca.Function, *, compiler: str = "gcc") -> tuple[ca.Function, dict]:
    """:func:`compiled` and what it did: ``{"name", "cache_hit", "compile_s", "path" or "reason"}``."""
    name = fun.name()
    if os.environ.get("HASCTL_JIT", "").lower() in ("0", "off", "no"):
        return fun, dict(name=name, cache_hit=False, compile_s=0.0, reason="HASCTL_JIT off: CasADi VM")
    cc = shutil.which(compiler)
    if cc is None:
        return fun, dict(name=name, cache_hit=False, compile_s=0.0, reason=f"{compiler} not found: CasADi VM")
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / f"{name}.c"
        cg = ca.CodeGenerator(src.name, {"with_header": False})
        cg.add(fun)
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            cg.generate()
        finally:
            os.chdir(cwd)
        code = src.read_text()
        key = hashlib.sha256("\0".join([code, " ".join(FLAGS), ca.__version__]).encode()).hexdigest()[:24]
        target = cache_dir() / f"{name}-{key}.so"
        hit = target.exists()
        t0 = time.perf_counter()
        if not hit:
            target.parent.mkdir(parents=True, exist_ok=True)
            out = Path(tmp) / f"{name}.so"
            res = subprocess.run([cc, *FLAGS, str(src), "-o", str(out), "-lm"], capture_output=True, text=True)
            if res.returncode != 0:
                return fun, dict(name=name, cache_hit=False, compile_s=0.0,
                                 reason=f"{compiler} failed: {res.stderr.strip()[:200]}")
            fd, part = tempfile.mkstemp(dir=target.parent, suffix=".part")
            os.close(fd)
            shutil.copyfile(out, part)
            os.replace(part, target)
    info = dict(name=name, cache_hit=hit, compile_s=time.perf_counter() - t0, path=str(target))
    return ca.external(name, str(target)), info
