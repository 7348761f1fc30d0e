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

import fcntl
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca

from .files import write_atomic

__all__ = ["compiled", "compile_info", "compile_sources", "jit_disabled", "announce", "cache_dir", "FLAGS"]

FLAGS = ("-O2", "-fPIC", "-shared")


def cache_dir() -> Path:
    """Where compiled libraries are kept."""
    return Path(os.environ.get("HASCTL_CACHE", Path.home() / ".cache" / "hasctl")) / "jit"


def jit_disabled() -> str | None:
    """Why nothing is compiled (``HASCTL_JIT`` off), or None."""
    if os.environ.get("HASCTL_JIT", "").lower() in ("0", "off", "no"):
        return "HASCTL_JIT off"
    return None


def compile_sources(name: str, files: dict, *, flags=(), compiler: str = "gcc") -> tuple[str | None, dict]:
    """Build C sources (``files``: file name -> text; every ``.c`` is compiled) into one cached shared
    library; ``(path or None, {"name", "cache_hit", "compile_s", "path" or "reason"})``.

    The cache key is the SHA-256 of the sources, the flags and the CasADi version.  A build says on
    stderr what it compiles and about how long it takes (it happens once per distinct function: the
    next run, in any process, loads the library); processes that need the same library at once wait
    for the first one's build (a lock file) instead of compiling it again.
    """
    off = jit_disabled()
    cc = shutil.which(compiler)
    if off or cc is None:
        reason = off or f"{compiler} not found"
        return None, dict(name=name, cache_hit=False, compile_s=0.0, reason=reason)
    flags = tuple(flags)
    key = hashlib.sha256("\0".join([*(f"{k}\0{v}" for k, v in sorted(files.items())), " ".join(FLAGS + flags),
                                    ca.__version__]).encode()).hexdigest()[:24]
    target = cache_dir() / f"{name}-{key}.so"
    t0 = time.perf_counter()
    if _intact(target):
        return str(target), dict(name=name, cache_hit=True, compile_s=0.0, path=str(target))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        lock = open(target.with_suffix(".lock"), "w")
    except OSError as exc:
        return None, _unusable(name, exc)
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)            # another process may be building the same library
        if _intact(target):
            return str(target), dict(name=name, cache_hit=True, compile_s=time.perf_counter() - t0, path=str(target))
        if target.exists():
            announce(f"cached {target.name} fails its checksum (truncated, replaced or from an older hasctl): rebuilding it")
        size = sum(len(v) for k, v in files.items() if k.endswith(".c"))
        announce(f"compiling {name} ({size / 1e3:.0f} kB of C, about {max(1.0, size / COMPILE_RATE):.0f} s; once: "
                 f"cached in {cache_dir()})")
        with tempfile.TemporaryDirectory() as tmp:
            for fname, text in files.items():
                (Path(tmp) / fname).write_text(text)
            srcs = [str(Path(tmp) / f) for f in files if f.endswith(".c")]
            out = Path(tmp) / f"{name}.so"
            res = subprocess.run([cc, *FLAGS, f"-I{tmp}", *srcs, "-o", str(out), *flags], capture_output=True,
                                 text=True)
            if res.returncode != 0:
                return None, dict(name=name, cache_hit=False, compile_s=0.0,
                                  reason=f"{compiler} failed: {res.stderr.strip()[:300]}")
            try:
                _install(out, target)
            except OSError as exc:
                return None, _unusable(name, exc)
    return str(target), dict(name=name, cache_hit=False, compile_s=time.perf_counter() - t0, path=str(target))


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _intact(target: Path) -> bool:
    """True when ``target`` exists and matches the checksum written beside it when it was built: a
    truncated or replaced library is never loaded (loading a truncated one can kill the process)."""
    try:
        return target.is_file() and target.with_suffix(".sha256").read_text().strip() == _digest(target)
    except OSError:
        return False


_WARNED: set = set()


def _unusable(name: str, exc: OSError) -> dict:
    """The reason a library cannot be cached (said once per directory on stderr): the caller falls back."""
    where = str(cache_dir())
    if where not in _WARNED:
        _WARNED.add(where)
        announce(f"the compile cache {where} is not usable ({exc.strerror or exc}); running without compiled "
                 f"code (slower). Set HASCTL_CACHE to a writable directory.")
    return dict(name=name, cache_hit=False, compile_s=0.0, reason=f"cache {where} not usable: {exc.strerror or exc}")


#: bytes of CasADi-generated C that gcc -O2 compiles per second here (for the estimate a build announces)
COMPILE_RATE = 100e3


def announce(message: str) -> None:
    """A one-line progress message on stderr (``HASCTL_QUIET=1`` silences it)."""
    if os.environ.get("HASCTL_QUIET", "").lower() not in ("1", "yes", "on"):
        print(f"hasctl: {message}", file=sys.stderr, flush=True)


def _install(built: Path, target: Path) -> None:
    """Put a built library into the cache atomically (a concurrent reader never sees half a file), with
    its checksum beside it (written last: a library without a matching checksum is rebuilt) and the
    permissions the user's umask gives a new file."""
    data = built.read_bytes()
    write_atomic(target, data, mode=0o777)
    write_atomic(target.with_suffix(".sha256"), hashlib.sha256(data).hexdigest() + "\n")


def compiled(fun: ca.Function, *, compiler: str = "gcc", flags: tuple = ()) -> ca.Function:
    """``fun`` as a compiled, cached ``casadi.external`` (or ``fun`` itself without a compiler).

    ``flags`` follow :data:`FLAGS` on the command line: ``("-O1",)`` compiles a very large Function (a
    Jacobian of many integration steps) in a fifth of the time ``-O2`` takes, and runs nearly as fast."""
    return compile_info(fun, compiler=compiler, flags=flags)[0]


def compile_info(fun: ca.Function, *, compiler: str = "gcc", flags: tuple = ()) -> tuple[ca.Function, dict]:
    """:func:`compiled` and what it did: ``{"name", "cache_hit", "compile_s", "path" or "reason"}``."""
    name = fun.name()
    if jit_disabled():
        return fun, dict(name=name, cache_hit=False, compile_s=0.0, reason="HASCTL_JIT off: CasADi VM")
    cc = shutil.which(compiler)
    if cc is None:
        return fun, dict(name=name, cache_hit=False, compile_s=0.0, reason=f"{compiler} not found: CasADi VM")
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fun)
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            cg.generate()
        finally:
            os.chdir(cwd)
        code = (Path(tmp) / f"{name}.c").read_text()
    path, info = compile_sources(name, {f"{name}.c": code}, flags=("-lm", *flags), compiler=compiler)
    if path is None:
        return fun, dict(info, reason=f"{info['reason']}: CasADi VM")
    return ca.external(name, path), info
