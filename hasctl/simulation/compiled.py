"""Compiled code in the loop: CasADi Functions called through ctypes, and whole closed loops in C.

:class:`NativeFunction` calls a CasADi Function that :mod:`hasctl.jit` compiled to a shared library
directly through ctypes, with its argument and work arrays allocated once: about 2 us a call, where
calling the same library through ``casadi.external`` costs tens of microseconds of argument
conversion.  The Python loop (any controller) uses it for the plant step and the measurements.

:func:`run_compiled` runs a whole closed loop in C for a controller that has generated C (the linear
MPCs, :mod:`hasctl.codegen.mpc`): the measurements (with their noise, delay and a frozen sensor),
the controller's move (the exported ``NAME_step``: DAQP set up once and warm-started, the KKT test,
the LQR fallback, the supervisor), the plant step and the switches to a faulted and a fail-safe plant are one call,
written in C once in :data:`LOOP_C` and compiled with the controller's sources into one cached
library.  The plant step and the measurement function are the ones the other engines use (compiled once per
model, the car's parameters a run-time input: :mod:`hasctl.model.parametric`), passed in as function
pointers with the car's vectors, so a new controller compiles only its own code.  The loop stops at the first
non-finite state or command and says where.

Examples
--------
>>> import casadi as ca
>>> from hasctl.jit import compile_info
>>> x = ca.SX.sym("x", 2)
>>> fun = ca.Function("twice", [x], [2 * x])
>>> info = compile_info(fun)[1]
>>> f = NativeFunction(fun, info["path"]) if "path" in info else None      # None without gcc
>>> f is None or f([1.0, 2.0]).tolist() == [2.0, 4.0]
True
"""

from __future__ import annotations

import ctypes
import weakref

import casadi as ca
import numpy as np

from ..jit import compile_sources

__all__ = ["Buffered", "NativeFunction", "native_controller", "run_compiled", "LOOP_C"]

_CINT = ctypes.c_longlong          # casadi_int of CasADi's generated code (long long int by default)
_P = ctypes.POINTER(ctypes.c_double)


def _require_dense(fun: ca.Function) -> None:
    """Both callers hand over flat buffers: a sparse input or output would be read or written wrongly."""
    for kind, n, sp in (("input", fun.n_in(), fun.sparsity_in), ("output", fun.n_out(), fun.sparsity_out)):
        for i in range(n):
            if not sp(i).is_dense():
                raise ValueError(f"{fun.name()}: {kind} {i} is not dense")


class NativeFunction:
    """A compiled CasADi Function (dense inputs and outputs) called through ctypes.

    ``f(*inputs)`` copies the inputs into buffers allocated once, calls the library and returns the first
    output (a copy; ``f.outputs`` holds all of them).  ``address`` is the C function pointer, ``work``
    the sizes ``(arg, res, iw, w)`` its work arrays need.
    """

    def __init__(self, fun: ca.Function, path: str) -> None:
        self.name, self.path = fun.name(), path
        self._lib = ctypes.CDLL(path)
        f = getattr(self._lib, self.name)
        f.restype = ctypes.c_int
        f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int]
        self._f = f
        sizes = [_CINT() for _ in range(4)]
        work = getattr(self._lib, f"{self.name}_work")
        work.restype = ctypes.c_int
        if work(*[ctypes.byref(s) for s in sizes]) != 0:
            raise RuntimeError(f"{self.name}_work failed")
        self.work = tuple(int(s.value) for s in sizes)
        self.address = ctypes.cast(f, ctypes.c_void_p).value
        self.inputs = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
        self.outputs = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
        _require_dense(fun)
        self._iw = np.zeros(max(self.work[2], 1), dtype=np.int64)
        self._w = np.zeros(max(self.work[3], 1))
        arg = (ctypes.c_void_p * max(self.work[0], 1))()
        res = (ctypes.c_void_p * max(self.work[1], 1))()
        for i, b in enumerate(self.inputs):
            arg[i] = b.ctypes.data
        for i, b in enumerate(self.outputs):
            res[i] = b.ctypes.data
        self._arg, self._res = arg, res
        self._call = (arg, res, self._iw.ctypes.data, self._w.ctypes.data, 0)

    def __call__(self, *xs) -> np.ndarray:
        for b, x in zip(self.inputs, xs):
            b[:] = x
        if self._f(*self._call) != 0:
            raise RuntimeError(f"{self.name} returned an error")
        return self.outputs[0].copy()


class Buffered:
    """A CasADi Function called through its ``FunctionBuffer``: numpy arrays in and out, no DM.

    ``f(*inputs)`` returns the outputs as numpy arrays of shape ``(columns, rows)``: CasADi stores a
    matrix by columns, so an ``n x N`` output (N samples of an n-vector) arrives as an ``N x n`` array
    without a copy, and an input ``n x N`` is given as the ``N x n`` array.  Converting DM outputs
    element by element (``DM.full``) cost more than the loop itself on long runs.

    Examples
    --------
    >>> import casadi as ca, numpy as np
    >>> x = ca.MX.sym("x", 2)
    >>> f = Buffered(ca.Function("f", [x], [ca.repmat(2 * x, 1, 3)]))
    >>> f(np.array([1.0, 2.0]))[0].tolist()
    [[2.0, 4.0], [2.0, 4.0], [2.0, 4.0]]
    """

    def __init__(self, fun: ca.Function) -> None:
        self.fun = fun
        self._buf, self._eval = fun.buffer()
        self._shapes_in = [(fun.size2_in(i), fun.size1_in(i)) for i in range(fun.n_in())]
        self._shapes = [(fun.size2_out(i), fun.size1_out(i)) for i in range(fun.n_out())]
        _require_dense(fun)

    def __call__(self, *xs) -> list[np.ndarray]:
        keep = []
        for i, (x, shape) in enumerate(zip(xs, self._shapes_in)):
            a = np.ascontiguousarray(x, dtype=float)
            if a.size != shape[0] * shape[1]:
                raise ValueError(f"{self.fun.name()}: input {i} has {a.size} values, expected {shape[0] * shape[1]}")
            keep.append(a)
            self._buf.set_arg(i, memoryview(a.reshape(-1)))
        outs = [np.empty(s) for s in self._shapes]
        for i, o in enumerate(outs):
            self._buf.set_res(i, memoryview(o.reshape(-1)))
        self._eval()
        return outs


#: The closed loop in C, around a controller NAME with ``NAME_init``/``NAME_step``/``NAME_free``
#: (:mod:`hasctl.codegen.mpc`).  The sample-by-sample definition is the Python loop's
#: (:func:`hasctl.simulation.closedloop._run_python`): measure with the previous command and the road
#: velocity now, add the noise, freeze a dropped sensor, pass through the delay line, move, step.
LOOP_C = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "@NAME@.h"
#define MAXN 64
#define MAXM 64
#define MAXCAR 256
typedef long long int cint;
typedef int (*cfun)(const double **arg, double **res, cint *iw, double *w, int mem);
typedef int (*sinkfun)(long k0, long L);

/* stats: [0] samples done, [1] fallbacks, [2] moves, [3] largest KKT residual, [4] sample the supervisor
   tripped at (-1: never), [5] moves with the travel constraint active, [6] the trip code, [7] the trip
   channel, [8] the sample the fail-safe valve switched at (-1: never; n_resp samples after the trip,
   n_resp < 0: no fail-safe valve).
   The run goes by chunks of `chunk` samples: X (chunk x n) gets the states at the chunk's samples, U the
   commands applied from them, and after each chunk sink(k0, L) takes them and refills eta (the next
   chunk's noise, chunk x nm) and road (the preview of the next chunk's moves, from move ceil(k0 / EVERY)).
   returns 0; 1 the controller's set-up failed; 2 a non-finite state after sample stats[0]; 3 a
   non-finite command at sample stats[0]; 4 sizes out of range; 5 out of memory; 6 the sink failed */
int hasctl_loop(long N, long n, long nm, long d, long nv, const double *scale, void *step0p, void *step1p,
                long k_fault, void *measp, cint *iw, double *w, double *z, const double *v, const double *eta,
                const double *road, long dropout, double u_init, double *X, double *U, double *move_s,
                double *stats, const double *car, const double *theta, const double *offsets, long n_resp,
                long safe_index, long ncar, void *meas1p, long chunk, void *sinkp) {
    sinkfun sink = (sinkfun)sinkp;
    long k0 = 0, j0 = 0;
    cfun step0 = (cfun)step0p, step1 = (cfun)step1p, meas0 = (cfun)measp, meas1 = (cfun)meas1p, meas = meas0;
    @NAME@_state *s = malloc(sizeof *s);
    double *line = d > 0 ? malloc((size_t)(d * nm) * sizeof(double)) : NULL;
    double x[MAXN], zn[MAXN], m[MAXM], old[MAXM], uin[2], u[1] = {0.0}, frozen = 0.0, carw[MAXCAR];
    const double *arg[4];
    double *res[1];
    int code = 0, inited = 0, frozen_set = 0;
    long k, i, head = 0;
    stats[0] = 0; stats[1] = 0; stats[2] = 0; stats[3] = 0; stats[4] = -1; stats[5] = 0;
    stats[6] = 0; stats[7] = -1; stats[8] = -1;
    if (!s || (d > 0 && !line)) { code = 5; goto done; }
    if (n > MAXN || nm > MAXM || nm != @N@_NM || nv != @N@_NV || ncar > MAXCAR || safe_index >= ncar) {
        code = 4; goto done;
    }
    memcpy(carw, car, (size_t)ncar * sizeof(double));
    if (@NAME@_init(s) != 0) { code = 1; goto done; }
    inited = 1;
    uin[0] = u_init;
    if (d > 0) {                 /* the delay line starts full of the measurement at rest */
        for (i = 0; i < n; ++i) x[i] = scale[i] * z[i];
        uin[1] = 0.0;
        arg[0] = x; arg[1] = uin; arg[2] = theta; arg[3] = offsets; res[0] = m;
        meas(arg, res, iw, w, 0);
        for (i = 0; i < d; ++i) memcpy(line + i * nm, m, (size_t)nm * sizeof(double));
    }
    for (k = 0; k < N; ++k) {
        const double *m_used = m;
        int move = k % @N@_EVERY == 0, tripped;
        long fb0 = s->fallbacks;
        struct timespec t0, t1;
        for (i = 0; i < n; ++i) x[i] = scale[i] * z[i];
        uin[1] = v[k];
        meas = (k >= k_fault && meas1) ? meas1 : meas0;     /* a fault can change what a sensor reads */
        arg[0] = x; arg[1] = uin; arg[2] = theta; arg[3] = offsets; res[0] = m;
        meas(arg, res, iw, w, 0);
        for (i = 0; i < nm; ++i) m[i] += eta[(k - k0) * nm + i];
        if (dropout >= 0 && k >= k_fault) {
            if (!frozen_set) { frozen = m[dropout]; frozen_set = 1; }
            m[dropout] = frozen;
        }
        if (d > 0) {             /* the oldest measurement out, the newest in */
            memcpy(old, line + head * nm, (size_t)nm * sizeof(double));
            memcpy(line + head * nm, m, (size_t)nm * sizeof(double));
            head = (head + 1) % d;
            m_used = old;
        }
        if (move) clock_gettime(CLOCK_MONOTONIC, &t0);
        tripped = @NAME@_step(s, m_used, road + (k / @N@_EVERY - j0) * nv, u);
        if (tripped) move = 0;               /* the supervisor's safe command: no move made */
        if (move) {
            clock_gettime(CLOCK_MONOTONIC, &t1);
            move_s[k / @N@_EVERY] = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
            stats[2] += 1;
            stats[3] = isfinite(s->kkt) ? fmax(stats[3], s->kkt) : INFINITY;
            if (s->fallbacks == fb0 && @NAME@_travel_active(s)) stats[5] += 1;
        }
        if (tripped && stats[4] < 0) {
            stats[4] = (double)k;
            stats[6] = (double)s->sup_code;
            stats[7] = (double)s->sup_channel;
        }
        if (tripped && n_resp >= 0 && stats[8] < 0 && k - (long)stats[4] >= n_resp) {
            stats[8] = (double)k;            /* the fail-safe valve has switched */
            carw[safe_index] = 1.0;
        }
        if (!isfinite(u[0])) { code = 3; goto done; }
        uin[0] = u[0];
        arg[0] = z; arg[1] = uin; arg[2] = carw; res[0] = zn;
        ((k >= k_fault && step1) ? step1 : step0)(arg, res, iw, w, 0);
        for (i = 0; i < n; ++i) if (!isfinite(zn[i])) { code = 2; goto done; }
        for (i = 0; i < n; ++i) X[(k - k0) * n + i] = x[i];
        U[k - k0] = u[0];
        memcpy(z, zn, (size_t)n * sizeof(double));
        stats[0] = (double)(k + 1);
        if (k + 1 - k0 == chunk || k + 1 == N) {     /* the chunk is done: hand it over, get the next */
            if (sink(k0, k + 1 - k0) != 0) { code = 6; goto done; }
            k0 = k + 1;
            j0 = (k0 + @N@_EVERY - 1) / @N@_EVERY;
        }
    }
done:
    if (inited) { stats[1] = (double)s->fallbacks; @NAME@_free(s); }
    free(s);
    free(line);
    return code;
}
"""

_LOOPS: dict = {}          # id(controller) -> (library, info); dropped when the controller is collected


def _mpc_of(controller):
    """The linear or nonlinear MPC inside ``controller`` (or None)."""
    from ..synthesis.linear_mpc import LinearMPC
    from ..synthesis.nonlinear_mpc import NonlinearMPC

    inner = getattr(controller, "inner", controller)
    return inner if isinstance(inner, (LinearMPC, NonlinearMPC)) else None


def native_controller(controller):
    """``(ctypes library with hasctl_loop, info)`` for a controller with generated C, or ``(None, reason)``.

    Built once per controller object (the QP's constants are in its code) and cached on disk by the
    sources' hash, so the same design in a new process loads its library without compiling.
    """
    from ..codegen.mpc import daqp_build_flags, mpc_sources
    from ..codegen.nmpc import nmpc_sources
    from ..synthesis.nonlinear_mpc import NonlinearMPC

    mpc = _mpc_of(controller)
    if mpc is None:
        return None, f"no generated C for a {type(controller).__name__}"
    key = id(controller)
    if key in _LOOPS:
        return _LOOPS[key]
    if mpc.settings.time_budget is not None:
        return None, "a time budget per solve (wall-clock fallbacks) is checked in the Python loop"
    try:
        src = (nmpc_sources if isinstance(mpc, NonlinearMPC) else mpc_sources)(controller, name="ctl")
    except ValueError as exc:
        return None, str(exc)
    files = dict(src.files)
    files["loop.c"] = LOOP_C.replace("@NAME@", src.name).replace("@N@", src.name.upper())
    path, info = compile_sources(f"loop_{mpc.name.replace('-', '_')}", files, flags=daqp_build_flags())
    if path is None:
        return None, info["reason"]
    lib = ctypes.CDLL(path)
    fn = lib.hasctl_loop
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.c_long] * 5 + [_P, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p,
                                         ctypes.c_void_p, ctypes.c_void_p, _P, _P, _P, _P, ctypes.c_long,
                                         ctypes.c_double, _P, _P, _P, _P, _P, _P, _P,
                                         ctypes.c_long, ctypes.c_long, ctypes.c_long, ctypes.c_void_p,
                                         ctypes.c_long, ctypes.c_void_p]
    info = dict(info, every=src.every, nv=src.nv, nm=src.nm, linear=not isinstance(mpc, NonlinearMPC))
    _LOOPS[key] = (lib, info)
    weakref.finalize(controller, _LOOPS.pop, key, None)
    return lib, info


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_P)


#: the C signature of the loop's sink (the chunk's first sample and length; non-zero stops the run)
_SINK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_long, ctypes.c_long)


def run_compiled(lib, info, *, controller, road, z0, scale, eta, d, step0: NativeFunction,
                 step1: NativeFunction | None, k_fault: int, meas: NativeFunction, dropout: int | None,
                 n_resp: int = -1, safe_index: int = 0, meas1: NativeFunction | None = None, sink=None,
                 chunk: int = 1000, stats: np.ndarray | None = None):
    """One closed loop in C (module docstring), by chunks of ``chunk`` samples: after each,
    ``sink(k0, X, U)`` gets the physical states at samples ``k0 .. k0 + L - 1`` and the commands applied
    from them (views, valid during the call), and ``eta.chunk`` the next chunk's noise, so a long run holds
    no full-rate trajectory.  Returns ``(code, z, u_last, stats, move_s)``: the loop's return code (0
    done), the last (scaled) state, the last command, the statistics and each move's wall time."""
    from ..synthesis.mpc_qp import previewed_road

    mpc = _mpc_of(controller)
    controller.reset()
    if getattr(controller, "wants_road", False):
        controller.set_road(road)              # its checks, and the road for a later Python run
    N, n = len(road.t) - 1, len(scale)
    every, nv = info["every"], info["nv"]
    moves = -(-N // every)
    R = np.zeros((-(-chunk // every) + 1, nv))
    nm = len(eta.sigma)
    E = np.zeros((chunk, nm))
    X, U = np.empty((chunk, n)), np.empty(chunk)
    failure = []

    def fill(k0: int) -> None:
        """The noise and the road preview of the chunk from sample ``k0``."""
        L = min(chunk, N - k0)
        E[:L] = eta.chunk(k0, L)
        if mpc.preview:
            j0, j1 = -(-k0 // every), -(-(k0 + L) // every)
            for j in range(j0, j1):
                R[j - j0] = previewed_road(road, float(road.t[j * every]), mpc.dt, nv, every)

    def take(k0, L):
        try:
            sink(int(k0), X[:L], U[:L])
            if k0 + L < N:
                fill(int(k0 + L))
            return 0
        except BaseException as exc:            # noqa: BLE001 - re-raised below, outside the C frame
            failure.append(exc)
            return 1

    fill(0)
    callback = _SINK(take)
    work = [f.work for f in (step0, meas) + tuple(f for f in (step1, meas1) if f is not None)]
    iw = np.zeros(max(max(w[2] for w in work), 1), dtype=np.int64)
    w = np.zeros(max(max(w[3] for w in work), 1))
    z = np.ascontiguousarray(z0, float).copy()
    move_s = np.zeros(moves)
    stats = np.zeros(9) if stats is None else stats       # the sink may read it between chunks
    v = np.ascontiguousarray(road.velocity, float)
    code = lib.hasctl_loop(N, n, nm, d, nv, _ptr(np.ascontiguousarray(scale, float)), step0.address,
                           step1.address if step1 is not None else None, min(int(k_fault), N),
                           meas.address, iw.ctypes.data, w.ctypes.data, _ptr(z), _ptr(v), _ptr(E),
                           _ptr(R), -1 if dropout is None else int(dropout),
                           float(np.ravel(getattr(controller, "u0", [0.0]))[0]),
                           _ptr(X), _ptr(U), _ptr(move_s), _ptr(stats), _ptr(step0.inputs[2]),
                           _ptr(meas.inputs[2]), _ptr(meas.inputs[3]), int(n_resp), int(safe_index),
                           len(step0.inputs[2]), meas1.address if meas1 is not None else None, int(chunk),
                           ctypes.cast(callback, ctypes.c_void_p))
    if failure:
        raise failure[0]
    k = int(stats[0])
    u_last = float(U[(k - 1) % chunk]) if k else float(np.ravel(getattr(controller, "u0", [0.0]))[0])
    return code, z, u_last, stats, move_s
