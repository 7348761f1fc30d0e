"""The MPC speed benchmark: QP solvers on hasctl's MPC problem, and do-mpc and python-control on it.

Run: ``python benchmarks/mpc_speed.py`` (text tables) or ``python benchmarks/mpc_speed.py --json`` (one
JSON object on stdout, non-finite numbers as null); about 4 minutes on the project's 2-core machine.
Options: ``--repeats R`` (default 3), ``--budget S`` (seconds one solver may spend replaying one model's
sequence, default 4), ``--pc-steps K`` (steps python-control solves, default 4: about 10 s each),
``--peers-python PATH`` (the interpreter that has do-mpc; default ``../peers-venv/bin/python`` beside this
repository, made by ``python3 -m venv ../peers-venv && ../peers-venv/bin/pip install do-mpc``), ``--quick``
(20 steps, one repeat, 1 s budget).  Progress goes to stderr.  The standalone solvers are optional
(``pip install daqp piqp osqp proxsuite quadprog``); a missing one is reported as not installed.

What is measured, and how
-------------------------
*The QP sequence.*  The catalogue's ``mpc`` design (:class:`hasctl.synthesis.linear_mpc.LinearMPC`: 2 ms, horizon
20, a condensed QP of 80 variables and 140 constraints) on the ``upgraded`` set runs on the nonlinear
plant over scenario ``bump8-30`` (8 cm bump over 2 m at 30 km/h, 3 s: 1500 solves); the plant state is
recorded at every solve.  It gives the design model's scaled state x0 (7 states: supply and lines
residualised) for LinearMPC's QP, and the full 12-state scaled state for the same condensed QP built on
the full linear model (a LinearMPC whose design residualises nothing: LinearMPC has no option for that,
so the ``lq_design`` its QP module calls is wrapped while it is built).  The QP data are read from the LinearMPC
(:class:`CondensedQP` mirrors ``LinearMPC.solve``; the benchmark checks that its moves equal
``LinearMPC.step``'s).  A step is *constrained* when qpOASES's solution has an active valve bound, an
active output row or a positive slack.

*Solvers.*  Every CasADi conic plugin of this casadi wheel (``CASADI_SOLVERS``) and the PyPI solvers
(``STANDALONE``, set up once, then only the linear term and the bounds updated) replay the sequence, each
in a forked process with a deadline (``2 budget + 2`` s), so that a plugin that does not load, rejects
the QP, crashes or hangs is a reported result.  The process first solves the hardest step once (cold); a
solver too slow for the budget then runs on every k-th step only.  Timed: the solver call alone, as
``LinearMPC.solve`` times it, with H and A passed as ``casadi.DM`` made once (the row "H, A as numpy"
passes numpy arrays on every call, as LinearMPC does today).  Warm start as ``LinearMPC.step``: after an
accepted solve the shifted solution goes in as ``x0`` (CasADi's qpOASES interface ignores it and
hot-starts from its own last working set); "dual warm start" also passes the shifted multipliers.  Per
step the median over the repeats (a fresh solver each), then median, 95th percentile and max over the
steps.  KKT: :func:`hasctl.synthesis.linear_mpc.kkt_residual` with the solver's multipliers (daqp's standalone
multipliers share CasADi's convention).  A step *fails* when the solver reports failure, the answer is
not finite, or the KKT residual is above LinearMPC's acceptance threshold (``kkt_tol * max(1, |F x0|)``);
where there are no multipliers to check, when the solution differs from qpOASES's by more than 1e-6
(relative).  *silent* counts the failures the solver reported as successes.

*Peers.*  python-control (``control.optimal.OptimalControlProblem.compute_trajectory``: shooting with
scipy's default SLSQP and finite-difference gradients; warm start as its ``create_mpc_iosystem``, the
previous inputs shifted, within each run of consecutive steps) and do-mpc (IPOPT via ``make_step``, in
a subprocess of the peers' venv, the data in a temporary .npz) solve the *same* problem: the same
discrete design model and cost (stage ``x'Qx + 2x'Nu + u'Ru``, DARE terminal cost), the hard valve
bound, and the soft output constraints with hasctl's slacks (one per step for travel, tyre load and
pressures; L1 price plus the quadratic term) as three extra inputs that do not enter the dynamics, with
hard linear constraints on the next state ``x+ = Phi x + Gamma u`` written through ``(x, u)``.  Their data
are checked against hasctl's condensed QP (objective differences and constraint rows for random moves)
and their first moves compared with hasctl's.  do-mpc solves all 1500 states, python-control (slow) a few:
the first constrained steps and the unconstrained steps with the largest moves.  Timed per step: the
peer's whole MPC step against hasctl's whole ``LinearMPC.step`` (QP data, qpOASES, KKT check) on the same
states; ratio = peer / hasctl (targets: 10x do-mpc, 100x python-control).

The machine is shared (CI and other jobs may run beside it): the load average at start and end is
printed with the figures.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import functools
import gc
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

TARGET_MS = 1.0                      # target: median solve <= 1 ms, horizon 20, full linear model
TARGET_RATIO = {"do-mpc": 10.0, "python-control": 100.0}
SCENARIO, PARAMS = "bump8-30", "upgraded"
DEFAULT_PEERS_PYTHON = Path(__file__).resolve().parents[2] / "peers-venv" / "bin" / "python"

#: CasADi conic plugins: (label, plugin, options, matrices, dual warm start).  matrices: "dense" = the dense
#: patterns LinearMPC builds, H and A passed as casadi.DM made once; "numpy" = the same, but H and A passed
#: as numpy arrays on every call, as LinearMPC.solve does; "sparse" = only the structural non-zeros.
_QUIET = {"print_iter": False, "print_header": False, "print_info": False}
CASADI_SOLVERS = (
    ("qpoases", "qpoases", {"printLevel": "none"}, "dense", False),
    ("qpoases, H, A as numpy (LinearMPC)", "qpoases", {"printLevel": "none"}, "numpy", False),
    ("daqp", "daqp", {}, "dense", False),
    ("hpipm (no structure options)", "hpipm", {}, "dense", False),
    ("hpipm (one dense stage)", "hpipm", "one-stage", "dense", False),
    ("piqp", "piqp", {}, "dense", False),
    ("piqp, sparse pattern", "piqp", {}, "sparse", False),
    ("proxqp", "proxqp", {}, "dense", False),
    ("osqp (defaults)", "osqp", {"osqp": {"verbose": False}}, "dense", False),
    ("osqp eps 1e-9 polish, sparse", "osqp", {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9,
                                                        "polishing": True, "max_iter": 20000}}, "sparse", False),
    ("highs", "highs", {"highs": {"output_flag": False}}, "dense", False),
    ("qrqp", "qrqp", _QUIET, "dense", False),
    ("qrqp, dual warm start", "qrqp", _QUIET, "dense", True),
    ("ipqp", "ipqp", _QUIET, "dense", False),
    ("superscs", "superscs", {"superscs": {"verbose": 0}}, "dense", False),
    ("fatrop", "fatrop", {}, "dense", False),
    ("nlpsol (ipopt)", "nlpsol", {"nlpsol": "ipopt", "nlpsol_options": {"ipopt.print_level": 0, "ipopt.sb": "yes",
                                                                       "print_time": False}}, "dense", False),
    ("clp", "clp", {}, "dense", False),
    ("cbc", "cbc", {}, "dense", False),
    ("gurobi", "gurobi", {}, "dense", False),
    ("cplex", "cplex", {}, "dense", False),
    ("mosek", "mosek", {}, "dense", False),
    ("xpress", "xpress", {}, "dense", False),
)


def log(msg: str) -> None:
    """Progress on stderr (stdout carries only the report)."""
    print(f"[mpc_speed {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


@contextlib.contextmanager
def _fd_to(fd: int, path: str):
    """File descriptor ``fd`` to ``path`` for the block (solvers write banners and errors at C level)."""
    stream = sys.stdout if fd == 1 else sys.stderr
    stream.flush()
    saved, target = os.dup(fd), os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
    try:
        os.dup2(target, fd)
        yield
    finally:
        stream.flush()
        os.dup2(saved, fd)
        os.close(saved)
        os.close(target)


def c_stdout_to_devnull():
    """Send file descriptor 1 to /dev/null for the block (solvers' C-level banners and logs)."""
    return _fd_to(1, os.devnull)


@contextlib.contextmanager
def no_gc():
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


def stats_ms(times_s) -> dict:
    t = np.asarray(times_s, float) * 1e3
    if t.size == 0:
        return {"median_ms": None, "p95_ms": None, "max_ms": None}
    return {"median_ms": float(np.median(t)), "p95_ms": float(np.percentile(t, 95)), "max_ms": float(t.max())}


# --- the QP sequence -------------------------------------------------------------------------------

def _linear_mpc(design):
    """The LinearMPC inside the catalogue design's controller (a SupplyMonitor around it)."""
    from hasctl.synthesis.linear_mpc import LinearMPC

    ctrl = design.controller
    mpc = ctrl.inner if hasattr(ctrl, "inner") else ctrl
    if not isinstance(mpc, LinearMPC):
        raise TypeError(f"no LinearMPC inside the catalogue's 'mpc' controller ({type(ctrl).__name__})")
    return mpc


def record_sequence(quick: bool = False) -> dict:
    """Run the ``mpc`` design on the scenario; the full plant state at every MPC solve."""
    from hasctl import registry, simulate
    from hasctl.model.parameters import named
    from hasctl.studies.evaluate import scenario_road

    design = registry.design("mpc", named(PARAMS), dt=1e-3)
    plant, ctrl = design.build_plant(), design.controller
    mpc = _linear_mpc(design)
    states, inner_step = [], mpc.step

    def recording_step(t, m):
        if mpc._k % mpc.every == 0:
            states.append(np.array(m, float))
        return inner_step(t, m)

    mpc.step = recording_step
    t0 = time.perf_counter()
    res = simulate(plant, ctrl, scenario_road(SCENARIO), engine="python")    # the Python MPC's own QPs, recorded
    wall = time.perf_counter() - t0
    del mpc.step
    M = np.array(states)
    if quick:                              # the bump's first constrained steps (from 0.275 s) and a few after
        i0 = int(round(0.275 / mpc.settings.ts))
        M = M[i0:i0 + 20]
    return {"plant": plant, "mpc": mpc, "M": M, "closed_loop": {
        "wall_s": wall, "solves": int(mpc.info["solves"]), "fallbacks": int(mpc.info["fallbacks"]),
        "kkt_max": float(mpc.info["kkt_max"]), "solve_ms": stats_ms(mpc.info["solve_times"]),
        "susp_travel_peak_mm": float(res.metrics["susp_travel_peak"] * 1e3)}}


def full_model_mpc(design_mpc):
    """A LinearMPC with the same settings and weights on the full linear model (nothing residualised).

    LinearMPC has no option for its design's residualised states, so the ``lq_design`` its QP module
    calls is wrapped for the duration of the construction (suggested hook: a ``fast_states`` argument)."""
    import hasctl.synthesis.mpc_qp as mpc_module
    from hasctl.synthesis.linear_mpc import LinearMPC

    original = mpc_module.lq_design
    mpc_module.lq_design = functools.partial(original, fast_states=())
    try:
        full = LinearMPC(plant=design_mpc.plant, dt=design_mpc.dt, limits=design_mpc.limits,
                         command_limit=design_mpc.command_limit, settings=design_mpc.settings, name="mpc-full")
    finally:
        mpc_module.lq_design = original
    if len(full.problem.design_states) != len(design_mpc.plant.state_names):
        raise RuntimeError("could not build the full-model LinearMPC "
                           "(hasctl.synthesis.mpc_qp no longer calls lq_design)")
    return full


class CondensedQP:
    """LinearMPC's QP ``min z'Hz/2 + g'z, A z <= uba, lbx <= z <= ubx`` for a state x0 (no preview).

    From the LinearMPC's ``problem`` (:class:`hasctl.synthesis.mpc_qp.MPCProblem`: the QP ``LinearMPC.solve``
    solves; :func:`replay_controller` checks that the controller's moves equal the ones from this QP)."""

    def __init__(self, mpc):
        self.mpc = mpc
        self.problem = p = mpc.problem
        self.N = p.settings.horizon
        c = p.qp_constants
        self.H, self.A = np.asarray(c["h"], float), np.asarray(c["a"], float)
        self.lbx, self.ubx = np.asarray(c["lbx"], float), np.asarray(c["ubx"], float)
        self.nz, self.nc = self.H.shape[0], self.A.shape[0]
        self.su = p.command_scale
        self.kkt_tol = float(p.settings.kkt_tol)

    def x0(self, m):
        return self.problem.x0(m)

    def vectors(self, x0):
        q = self.problem.qp(x0)
        return q["g"], q["lba"], q["uba"]

    def accept_tol(self, x0):
        return self.problem.kkt_tolerance(x0)

    def shift(self, z):
        N = self.N
        return np.concatenate([z[1:N], z[N - 1:N], z[N:]])

    def shift_duals(self, lam_x, lam_a):
        N = self.N
        la = lam_a.reshape(-1, N)
        return self.shift(lam_x), np.hstack([la[:, 1:], la[:, -1:]]).ravel()

    def constrained(self, z, lam_x, lam_a, tol=1e-9):
        N = self.N
        return bool(np.abs(lam_x[:N]).max() > tol or np.abs(lam_a).max() > tol or z[N:].max() > tol)


# --- solvers: adapters ------------------------------------------------------------------------------
#
# An adapter factory ``make()`` returns ``solve(g, lba, uba, warm) -> (seconds, z, success, lam)``: the
# solver call alone is timed (as LinearMPC.solve times it); ``lam = (lam_x, lam_a)`` in CasADi's sign
# convention, or None when the solver gives none that convention can be trusted for.

def _casadi_options(qp, options):
    if options == "one-stage":          # HPIPM's OCP structure for a dense QP: a single stage, no dynamics
        return {"N": 0, "nx": [qp.nz], "nu": [0], "ng": [qp.nc]}
    return dict(options)


def _casadi_solver(qp, plugin, options, matrices):
    """The conic and the H, A to pass on each call (see ``CASADI_SOLVERS``)."""
    import casadi as ca

    Hd, Ad = ca.DM(qp.H), ca.DM(qp.A)
    if matrices == "sparse":
        Hd, Ad = ca.sparsify(Hd), ca.sparsify(Ad)
    opts = {"error_on_fail": False, **_casadi_options(qp, options)}
    S = ca.conic("bench_qp", plugin, {"h": Hd.sparsity(), "a": Ad.sparsity()}, opts)
    return (S, qp.H, qp.A) if matrices == "numpy" else (S, Hd, Ad)


def casadi_adapter(qp, plugin, options, matrices):
    def make():
        S, Hd, Ad = _casadi_solver(qp, plugin, options, matrices)

        def solve(g, lba, uba, warm):
            args = {"h": Hd, "g": g, "a": Ad, "lba": lba, "uba": uba, "lbx": qp.lbx, "ubx": qp.ubx}
            if warm is not None:
                args["x0"] = warm[0]
                if warm[1] is not None:
                    args["lam_x0"], args["lam_a0"] = warm[1], warm[2]
            t0 = time.perf_counter()
            sol = S(**args)
            t = time.perf_counter() - t0
            lam = (np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_a"]).ravel())
            return t, np.asarray(sol["x"]).ravel(), bool(S.stats()["success"]), lam
        return solve
    return make


def _timed(fn):
    def solve(g, lba, uba, warm):
        t0 = time.perf_counter()
        z, ok, lam = fn(g, lba, uba)
        return time.perf_counter() - t0, z, ok, lam
    return solve


def _standalone_daqp(qp):
    import daqp

    n, m, big = qp.nz, qp.nc, 1e30
    lo_x, hi_x = np.maximum(qp.lbx, -big), np.minimum(qp.ubx, big)
    model, state = daqp.Model(), {"setup": False}

    def fn(g, lba, uba):
        bu, bl = np.concatenate([hi_x, uba]), np.concatenate([lo_x, np.full(m, -big)])
        if not state["setup"]:
            model.setup(qp.H.copy(), g, qp.A.copy(), bu, bl, np.zeros(n + m, dtype=np.int32))
            state["setup"] = True
        else:
            model.update(f=g, bupper=bu, blower=bl)
        x, _, flag, info = model.solve()
        lam = np.asarray(info["lam"])              # bounds first, then rows; CasADi's sign convention
        return np.array(x), flag == 1, (lam[:n].copy(), lam[n:].copy())
    return _timed(fn)


def _standalone_piqp(qp):
    import piqp
    import scipy.sparse as sps

    s, state = piqp.SparseSolver(), {"setup": False}
    s.settings.verbose = False

    def fn(g, lba, uba):
        if not state["setup"]:
            s.setup(sps.csc_matrix(np.triu(qp.H)), g, None, None, sps.csc_matrix(qp.A), lba, uba, qp.lbx, qp.ubx)
            state["setup"] = True
        else:
            s.update(c=g, h_u=uba)
        status = s.solve()
        return np.array(s.result.x), status == piqp.PIQP_SOLVED, None
    return _timed(fn)


def _standalone_osqp(qp):
    import osqp
    import scipy.sparse as sps

    A = sps.vstack([sps.csc_matrix(qp.A), sps.eye(qp.nz)]).tocsc()
    o, state = osqp.OSQP(), {"setup": False}

    def fn(g, lba, uba):
        lo, hi = np.concatenate([lba, qp.lbx]), np.concatenate([uba, qp.ubx])
        if not state["setup"]:
            o.setup(P=sps.csc_matrix(np.triu(qp.H)), q=g, A=A, l=lo, u=hi, verbose=False, eps_abs=1e-9,
                    eps_rel=1e-9, polishing=True, max_iter=20000, warm_starting=True)
            state["setup"] = True
        else:
            o.update(q=g, l=lo, u=hi)
        r = o.solve()
        return np.array(r.x), r.info.status == "solved", None
    return _timed(fn)


def _standalone_proxsuite(qp):
    import proxsuite

    big = 1e20
    solver, state = proxsuite.proxqp.dense.QP(qp.nz, 0, qp.nc, True), {"setup": False}
    solver.settings.eps_abs, solver.settings.verbose = 1e-9, False

    def fn(g, lba, uba):
        if not state["setup"]:
            solver.init(qp.H, g, None, None, qp.A, np.maximum(lba, -big), np.minimum(uba, big),
                        np.maximum(qp.lbx, -big), np.minimum(qp.ubx, big))
            solver.solve()
            # warm start from the previous result once there is one (set before the first solve, it crashes)
            solver.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            state["setup"] = True
        else:
            solver.update(g=g, u=np.minimum(uba, big))
            solver.solve()
        ok = solver.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        return np.array(solver.results.x), ok, None
    return _timed(fn)


def _standalone_quadprog(qp):
    import quadprog

    hi, lo = np.isfinite(qp.ubx), np.isfinite(qp.lbx)
    C = np.vstack([-qp.A, -np.eye(qp.nz)[hi], np.eye(qp.nz)[lo]]).T.copy()

    def fn(g, lba, uba):
        b = np.concatenate([-uba, -qp.ubx[hi], qp.lbx[lo]])
        try:
            return np.array(quadprog.solve_qp(qp.H, -g, C, b, 0)[0]), True, None
        except ValueError:
            return np.full(qp.nz, np.nan), False, None
    return _timed(fn)


#: PyPI solvers: (name, module, adapter, how it is used)
STANDALONE = (
    ("daqp", "daqp", _standalone_daqp, ("daqp.Model: set up once, working set kept in its workspace; its "
                                         "multipliers are in CasADi's convention, so the KKT check applies")),
    ("piqp", "piqp", _standalone_piqp, "piqp.SparseSolver: set up once, interior point (no warm start)"),
    ("osqp", "osqp", _standalone_osqp, "osqp.OSQP: set up once, eps 1e-9, polish, warm start from its last solution"),
    ("proxsuite", "proxsuite", _standalone_proxsuite, ("proxsuite.proxqp.dense.QP: set up once, eps 1e-9, warm "
                                                       "start with the previous result")),
    ("quadprog", "quadprog", _standalone_quadprog, "quadprog.solve_qp: dense Goldfarb-Idnani, from scratch"),
)


# --- solvers: the replay -----------------------------------------------------------------------------

def _stride(t_one, n, budget):
    """Every how many steps a solver taking ``t_one`` seconds a solve runs, to fit ``budget``; at least 20
    steps are tried (the budget then stops a very slow one early)."""
    k = int(np.ceil(t_one * n / (0.8 * budget))) if t_one else 1
    return max(1, min(k, n // 20))


def _replay(qp, X, make, *, dual, repeats, budget, emit):
    """Solve the sequence ``repeats`` times (a fresh solver each time), warm-started as LinearMPC.step;
    ``emit`` gets one record per solve.  The first repeat decides acceptance, the later ones reuse it."""
    from hasctl.synthesis.linear_mpc import kkt_residual

    accepted_0, t_used = [], 0.0
    for r in range(repeats):
        solve, warm = make(), None
        t_start = time.perf_counter()
        for i, x0 in enumerate(X):
            if r > 0 and i >= len(accepted_0):
                break
            g, lba, uba = qp.vectors(x0)
            t, z, success, lam = solve(g, lba, uba, warm)
            if r == 0:
                z = np.array(z, dtype=float)             # a copy: some solvers return views of their memory
                finite = bool(np.all(np.isfinite(z)))
                k = None
                if lam is not None:
                    k = kkt_residual(qp.H, g, qp.A, lba, uba, qp.lbx, qp.ubx, z, lam[1], lam[0]) if finite else np.inf
                accepted = bool(success and finite and (k is None or k <= qp.accept_tol(x0)))
                accepted_0.append(accepted)
                emit(("step", i, t, z, lam, bool(success), k, accepted))
            else:
                accepted = accepted_0[i]
                emit(("time", r, i, t))
            warm = None
            if accepted:
                lx, la = qp.shift_duals(*lam) if (dual and lam is not None) else (None, None)
                warm = (qp.shift(z), lx, la)
            if time.perf_counter() - t_start > budget:
                break
        t_used += time.perf_counter() - t_start
        if len(accepted_0) < len(X) or t_used * (r + 2) / (r + 1) > budget:
            break                                        # out of budget: fewer repeats


def _c_stderr_to(path):
    """File descriptor 2 to ``path`` for the block (CasADi says why a plugin does not load on stderr)."""
    return _fd_to(2, path)


def _replay_child(qp, X, make, dual, repeats, budget, x_pilot, fixed_stride, err, conn):
    try:
        with c_stdout_to_devnull():
            try:
                with _c_stderr_to(err):
                    solve = make()                       # a plugin that does not load fails here
            except Exception as e:  # noqa: BLE001 - re-raised with what CasADi wrote on stderr
                raise RuntimeError(str(e) + "\n" + Path(err).read_text(errors="replace")) from None
            t_pilot = solve(*qp.vectors(x_pilot), None)[0]  # cold, on the hardest step: sets the stride
        conn.send(("pilot", t_pilot))
        stride = fixed_stride or _stride(t_pilot, len(X), budget)
        conn.send(("stride", stride))
        with c_stdout_to_devnull(), no_gc():
            _replay(qp, X[::stride], make, dual=dual, repeats=repeats, budget=budget, emit=conn.send)
        conn.send(("done",))
    except ImportError as e:
        conn.send(("not installed", str(e)))
    except Exception as e:  # noqa: BLE001 - the reason is the result
        conn.send(("error", _load_error(str(e))))
    finally:
        conn.close()


def _load_error(msg: str) -> str:
    lines = [ln.strip() for ln in msg.splitlines() if ln.strip()]
    codes = [ln.split("Error code:", 1)[1].strip() for ln in lines if "Error code:" in ln]
    useful = [c for c in codes if not c.startswith("./")]
    if useful:
        return "plugin not loadable: " + useful[0]
    adaptor = [ln.split("WARNING(\"", 1)[-1].split("..\")")[0] for ln in lines if "Failed to load" in ln]
    if adaptor:                                          # Gurobi, CPLEX: a commercial library that is not here
        return "plugin not loadable: " + adaptor[0]
    for ln in reversed(lines):
        if "Assertion" in ln or "failed" in ln.lower() or "Not an LP" in ln:
            return ln[-200:]
    return (lines[-1] if lines else "error")[-200:]


def run_solver(qp, X, make, *, dual=False, repeats=1, budget=5.0, ref=None, fixed_stride=None) -> dict:
    """Replay ``X`` with the adapter ``make`` in a forked process with a hard deadline (pilot solve plus
    replay: ``2 budget + 2`` s), so that a crash, a hang or a plugin that does not load is a result."""
    import signal

    ctx = multiprocessing.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    x_pilot = X[int(np.argmax(np.abs(X).max(axis=1)))]
    fd, err = tempfile.mkstemp(prefix="mpc_speed_", suffix=".log")
    os.close(fd)
    p = ctx.Process(target=_replay_child, args=(qp, X, make, dual, repeats, budget, x_pilot, fixed_stride, err, child))
    p.start()
    child.close()
    deadline = time.perf_counter() + 2 * budget + 2.0
    recs, status, reason, stride, pilot = [], "timeout", None, 1, None
    while True:
        left = deadline - time.perf_counter()
        if left <= 0 or not parent.poll(left):
            break
        try:
            msg = parent.recv()
        except EOFError:
            status = "died"
            break
        if msg[0] == "done":
            status = "done"
            break
        if msg[0] in ("error", "not installed"):
            status, reason = msg
            break
        if msg[0] == "pilot":
            pilot = msg[1]
        elif msg[0] == "stride":
            stride = msg[1]
        else:
            recs.append(msg)
    if p.is_alive():
        p.kill()
    p.join()
    os.unlink(err)
    if status == "died" and p.exitcode and p.exitcode < 0:
        reason = f"the process died with {signal.Signals(-p.exitcode).name}"
    elif status == "timeout":
        reason = f"no result within {2 * budget + 2:g} s (killed)"
    steps = [r for r in recs if r[0] == "step"]
    if not steps:
        return {"status": "error" if status in ("timeout", "died") else status,
                "reason": reason + ("" if pilot is None else f"; the pilot solve took {pilot * 1e3:.0f} ms")}
    out = _summarize(qp, X[::stride], recs, ref=None if ref is None else ref[::stride])
    if status == "done" and out["steps"] < out["of"]:
        status, reason = "budget", f"its {budget:g} s budget ran out"
    out.update(status="ran", stride=int(stride), sequence=len(X), pilot_ms=None if pilot is None else pilot * 1e3,
               stopped=None if status == "done" else f"{status}: {reason}")
    return out


def _summarize(qp, X, recs, ref=None) -> dict:
    steps = [r for r in recs if r[0] == "step"]
    done = len(steps)
    T = {0: [r[2] for r in steps]}
    for _, rep, i, t in (r for r in recs if r[0] == "time"):
        T.setdefault(rep, []).append(t)
    full = [np.array(v) for v in T.values() if len(v) == done]
    times = np.median(np.array(full), axis=0)
    Z = np.array([r[3] for r in steps])
    success = np.array([r[5] for r in steps])
    accepted = np.array([r[7] for r in steps])
    kkts = [r[6] for r in steps if r[6] is not None]
    has_lam = steps[0][4] is not None
    out = {"steps": done, "of": len(X), "repeats": len(full), **stats_ms(times), "times_s": times, "Z": Z,
           "LX": np.array([r[4][0] for r in steps]) if has_lam else None,
           "LA": np.array([r[4][1] for r in steps]) if has_lam else None,
           "kkt_max": float(max(kkts)) if kkts else None}
    bad = ~accepted
    if ref is not None:
        zr = ref[:done]
        dz = np.abs(Z - zr).max(axis=1) / np.maximum(1.0, np.abs(zr).max(axis=1))
        du = np.abs(Z[:, 0] - zr[:, 0]) * qp.su
        out.update(max_dev=float(np.nanmax(dz)) if np.isfinite(dz).any() else None,
                   max_du=float(np.nanmax(du)) if np.isfinite(du).any() else None,
                   nonfinite=int(np.sum(~np.isfinite(du))))
        if not has_lam:                                  # no KKT check: the deviation decides
            bad = bad | ~(dz <= 1e-6)
    out.update(fails=int(bad.sum()), silent=int((bad & success).sum()))
    return out


def _version(module: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(module)
    except PackageNotFoundError:
        return "(not installed)"


def solver_table(qp, X, *, repeats, budget) -> tuple[list, dict]:
    """All solvers on one model's QP sequence; qpOASES first (the reference)."""
    rows, ref = [], None
    for label, plugin, options, matrices, dual in CASADI_SOLVERS:
        log(f"  casadi {label}")
        r = run_solver(qp, X, casadi_adapter(qp, plugin, options, matrices), dual=dual, repeats=repeats,
                       budget=budget, ref=None if ref is None else ref["Z"],
                       fixed_stride=1 if plugin == "qpoases" else None)
        if ref is None:
            if r["status"] != "ran" or r["steps"] < len(X) or r["fails"]:
                raise RuntimeError(f"qpOASES (the reference) did not solve the whole sequence: {r}")
            ref = r
            r.update(max_du=0.0, max_dev=0.0)
        rows.append({"solver": f"casadi {label}", **r})
    for name, module, adapter, how in STANDALONE:
        log(f"  {name} (PyPI)")
        r = run_solver(qp, X, functools.partial(adapter, qp), repeats=repeats, budget=budget, ref=ref["Z"])
        rows.append({"solver": f"{name} (PyPI)", **r, "how": f"{module} {_version(module)}, {how}"})
    return rows, ref


# --- hasctl's whole controller step ---------------------------------------------------------------------

def replay_controller(mpc, M, *, repeats) -> dict:
    """``LinearMPC.step`` on the recorded states (each repeated ``every`` times: one solve and the held
    move); times the solving calls.  Returns the moves too (valve command)."""
    per_rep, U = [], []
    for _ in range(repeats):
        mpc.reset()
        times, u_list, k = [], [], 0
        with no_gc():
            for m in M:
                for j in range(mpc.every):
                    t0 = time.perf_counter()
                    u = mpc.step(k * mpc.dt, m)
                    if j == 0:
                        times.append(time.perf_counter() - t0)
                        u_list.append(float(u[0]))
                    k += 1
        per_rep.append(times)
        U = u_list
    fallbacks = int(mpc.info["fallbacks"])
    return {"times_s": np.median(np.array(per_rep), axis=0), "u": np.array(U), "fallbacks": fallbacks}


def python_overhead(qp, X, ref) -> dict:
    """Median cost of what LinearMPC.step does around the solver: the QP vectors and the KKT check [ms]."""
    from hasctl.synthesis.linear_mpc import kkt_residual

    tv, tk = [], []
    with no_gc():
        for x0, z, lx, la in zip(X, ref["Z"], ref["LX"], ref["LA"]):
            t0 = time.perf_counter()
            g, lba, uba = qp.vectors(x0)
            t1 = time.perf_counter()
            kkt_residual(qp.H, g, qp.A, lba, uba, qp.lbx, qp.ubx, z, la, lx)
            tk.append(time.perf_counter() - t1)
            tv.append(t1 - t0)
    return {"qp_vectors_median_ms": float(np.median(tv) * 1e3), "kkt_check_median_ms": float(np.median(tk) * 1e3)}


# --- peers: the same problem ------------------------------------------------------------------------------

def peer_problem(mpc) -> dict:
    """The MPC problem as a discrete model, stage and terminal costs and linear constraints (scaled units),
    rebuilt from the design as LinearMPC does; checked against its QP by :func:`check_peer_problem`."""
    from hasctl.synthesis.lq import lq_design

    p = mpc.problem
    s = p.settings
    d = lq_design(p.plant, dt=s.ts, limits=p.limits, command_limit=p.command_limit, op=p.op)
    G = d.model
    Phi, Gam = np.asarray(G.A), np.asarray(G.B[:, [0]])
    Q, R, Nx, P = d.Q, d.R, d.N, d.P               # the LQR design's cost and DARE solution, as LinearMPC's
    out = list(G.output_labels)
    Ct, Cf, Ca, Cb = (np.asarray(G.C[[out.index(k)]]) for k in ("susp_travel", "tyre_force_dyn", "p_a", "p_b"))
    b = p.bounds
    e = np.eye(3)
    # rows on (x, u, s_travel, s_tyre, s_p): the constrained output at the next state minus its slack
    spec = [(Ct, 1, 0, b["travel"]), (Ct, -1, 0, b["travel"]), (Cf, -1, 1, -b["tyre_low"]),
            (Ca, 1, 2, b["p_high"]), (Ca, -1, 2, -b["p_low"]), (Cb, 1, 2, b["p_high"]), (Cb, -1, 2, -b["p_low"])]
    Mrows = np.array([np.concatenate([sg * C @ Phi, sg * C @ Gam, -e[j]], axis=None) for C, sg, j, _ in spec])
    ub = np.array([bound for *_, bound in spec])
    return {"Phi": Phi, "Gam": Gam, "Q": Q, "R": np.asarray(R), "Nx": np.asarray(Nx), "P": np.asarray(P),
            "M": Mrows, "ub": ub, "ulim": float(p.qp_constants["ubx"][0]), "penalty": float(s.penalty),
            "sq": float(s.slack_quadratic), "N": int(s.horizon), "ts": float(s.ts)}


def _peer_cost_and_rows(data, x0, z):
    """The peers' objective and constraint values (in hasctl's row order) for the decision vector z."""
    N, Phi, Gam = data["N"], data["Phi"], data["Gam"]
    u, S = z[:N], np.column_stack([z[N:2 * N], z[2 * N:3 * N], z[3 * N:4 * N]])
    x, J, rows = np.array(x0, float), 0.0, []
    for k in range(N):
        J += x @ data["Q"] @ x + 2 * u[k] * (x @ data["Nx"][:, 0]) + data["R"][0, 0] * u[k] ** 2
        J += data["sq"] * S[k] @ S[k] + data["penalty"] * S[k].sum()
        rows.append(data["M"] @ np.concatenate([x, [u[k]], S[k]]) - data["ub"])
        x = Phi @ x + Gam[:, 0] * u[k]
    J += x @ data["P"] @ x
    return J, np.array(rows).T.ravel()


def check_peer_problem(data, qp, X, seed=0) -> dict:
    """Largest mismatch between the peers' problem and hasctl's QP, for random moves at recorded states."""
    rng = np.random.default_rng(seed)
    obj, con = 0.0, 0.0
    for x0 in X[np.linspace(0, len(X) - 1, 5).astype(int)]:
        g, _, uba = qp.vectors(x0)
        z1, z2 = rng.normal(size=qp.nz), rng.normal(size=qp.nz)
        J1, r1 = _peer_cost_and_rows(data, x0, z1)
        J2, _ = _peer_cost_and_rows(data, x0, z2)
        q1, q2 = 0.5 * z1 @ qp.H @ z1 + g @ z1, 0.5 * z2 @ qp.H @ z2 + g @ z2
        obj = max(obj, abs((J1 - J2) - (q1 - q2)) / max(1.0, abs(J1 - J2)))
        con = max(con, float(np.abs(r1 - (qp.A @ z1 - uba)).max()))
    return {"objective_rel": float(obj), "constraints_abs": float(con)}


def python_control_steps(constrained, u, n) -> np.ndarray:
    """python-control is slow: ``n`` steps, ``n // 2`` from the first constrained step on and the rest the
    unconstrained steps with the largest moves (so that the moves are compared where they are large)."""
    con = np.flatnonzero(constrained)
    picks = set(range(int(con[0]), min(len(u), int(con[0]) + n // 2))) if con.size else set()
    unc = [int(i) for i in np.flatnonzero(~constrained)[np.argsort(-np.abs(u[~constrained]))] if int(i) not in picks]
    picks |= set(unc[:n - len(picks)])
    return np.array(sorted(picks), dtype=int)


def _ranges(steps) -> str:
    """'55-56,160-161' for steps [55, 56, 160, 161]."""
    out, start = [], None
    for j, i in enumerate(steps):
        if start is None:
            start = i
        if j + 1 == len(steps) or steps[j + 1] != i + 1:
            out.append(f"{start}" if start == i else f"{start}-{i}")
            start = None
    return ",".join(out)


def run_python_control(data, X, steps) -> dict:
    import control
    import control.optimal as opt
    from scipy.optimize import LinearConstraint

    Phi, Gam, N = data["Phi"], data["Gam"], data["N"]
    n = Phi.shape[0]
    sys_d = control.ss(Phi, np.hstack([Gam, np.zeros((n, 3))]), np.eye(n), np.zeros((n, 4)), dt=data["ts"])
    Q, R, Nx, P, sq, pen = data["Q"], data["R"][0, 0], data["Nx"][:, 0], data["P"], data["sq"], data["penalty"]

    def stage(x, u):
        s = u[1:]
        return x @ Q @ x + 2 * u[0] * (x @ Nx) + R * u[0] ** 2 + sq * (s @ s) + pen * s.sum()

    def terminal(x, u):
        return x @ P @ x

    inf = np.inf
    constraints = [(LinearConstraint, data["M"], np.full(7, -inf), data["ub"]),
                   opt.input_range_constraint(sys_d, [-data["ulim"], 0, 0, 0], [data["ulim"], inf, inf, inf])]
    ocp = opt.OptimalControlProblem(sys_d, np.arange(N + 1) * data["ts"], stage, trajectory_constraints=constraints,
                                    terminal_cost=terminal)
    times, u0, ok, guess, messages, prev = [], [], [], None, set(), None
    for i in steps:
        if prev is None or i != prev + 1:
            guess = None                               # a new window starts cold
        prev = i
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # its failure warning; the message is kept below
            t0 = time.perf_counter()
            res = ocp.compute_trajectory(X[i], initial_guess=guess, print_summary=False)
            times.append(time.perf_counter() - t0)
        if not res.success:
            messages.add(str(res.message))
        inputs = np.asarray(res.inputs).reshape(4, -1)
        guess = np.hstack([inputs[:, 1:], inputs[:, -1:]])       # as create_mpc_iosystem shifts its state
        u0.append(float(inputs[0, 0]))
        ok.append(bool(res.success))
    return {"times_s": np.array(times), "u0": np.array(u0), "success": np.array(ok), "messages": sorted(messages),
            "how": f"control {control.__version__}, OptimalControlProblem.compute_trajectory, shooting, scipy "
                   f"minimize's default for constraints (SLSQP, finite-difference gradients), 84 inputs"}


def run_do_mpc(data, X, steps, peers_python) -> dict:
    """The do-mpc worker (this file with --dompc-worker) in the peers' interpreter."""
    exe = None
    for cand in (peers_python, sys.executable):
        if cand and Path(cand).exists():
            r = subprocess.run([str(cand), "-c", "import do_mpc"], check=False, capture_output=True, text=True)
            if r.returncode == 0:
                exe = str(cand)
                break
    if exe is None:
        return {"error": f"not installed: no do_mpc in {peers_python} (missing)" if not Path(peers_python).exists()
                else f"not installed: {peers_python} cannot import do_mpc"}
    with tempfile.TemporaryDirectory() as tmp:
        inp, out = Path(tmp) / "problem.npz", Path(tmp) / "result.npz"
        np.savez(inp, X=X[steps], **{k: np.asarray(v) for k, v in data.items()})
        r = subprocess.run([exe, str(Path(__file__).resolve()), "--dompc-worker", str(inp), str(out)],
                           check=False, capture_output=True, text=True, timeout=600)
        if r.returncode != 0 or not out.exists():
            tail = (r.stderr or r.stdout).strip().splitlines()[-3:]
            return {"error": f"the do-mpc worker failed (exit {r.returncode}): " + " | ".join(tail)}
        res = dict(np.load(out, allow_pickle=False))
    return {"times_s": res["times"], "u0": res["u0"], "success": res["success"].astype(bool),
            "setup_s": float(res["setup_s"]), "how": str(res["how"]), "python": exe}


def dompc_worker(inp: str, out: str) -> None:
    """Runs in the peers' venv: do-mpc on the problem in ``inp``; per-step times and first moves to ``out``."""
    import warnings

    warnings.filterwarnings("ignore")        # do-mpc's notes on optional features it lacks here
    import casadi as ca
    import do_mpc

    d = np.load(inp)
    Phi, Gam, N = ca.DM(d["Phi"]), ca.DM(d["Gam"]), int(d["N"])
    n = d["Phi"].shape[0]
    t_setup = time.perf_counter()
    model = do_mpc.model.Model("discrete", "SX")
    x = model.set_variable("_x", "x", shape=(n, 1))
    u = model.set_variable("_u", "u", shape=(1, 1))
    s = model.set_variable("_u", "s", shape=(3, 1))
    model.set_rhs("x", ca.mtimes(Phi, x) + ca.mtimes(Gam, u))
    Q, Nx, P, R = ca.DM(d["Q"]), ca.DM(d["Nx"]), ca.DM(d["P"]), float(d["R"][0, 0])
    stage = ca.mtimes([x.T, Q, x]) + 2 * ca.mtimes([x.T, Nx, u]) + R * u ** 2 \
        + float(d["sq"]) * ca.sumsqr(s) + float(d["penalty"]) * ca.sum1(s)
    model.set_expression("stage", stage)
    model.set_expression("terminal", ca.mtimes([x.T, P, x]))
    model.setup()
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = N
    mpc.settings.t_step = float(d["ts"])
    mpc.settings.store_full_solution = False
    mpc.settings.supress_ipopt_output()
    mpc.set_objective(lterm=model.aux["stage"], mterm=model.aux["terminal"])
    mpc.set_rterm(u=0.0, s=0.0)
    ulim = float(d["ulim"])
    mpc.bounds["lower", "_u", "u"], mpc.bounds["upper", "_u", "u"] = -ulim, ulim
    mpc.bounds["lower", "_u", "s"] = np.zeros((3, 1))
    xus = ca.vertcat(x, u, s)
    for i, (row, ub) in enumerate(zip(d["M"], d["ub"])):
        mpc.set_nl_cons(f"c{i}", ca.mtimes(ca.DM(row).T, xus), ub=float(ub))
    mpc.setup()
    X = d["X"]
    mpc.x0 = X[0]
    mpc.set_initial_guess()
    setup_s = time.perf_counter() - t_setup
    times, u0, ok = [], [], []
    for x0 in X:
        t0 = time.perf_counter()
        uk = mpc.make_step(np.asarray(x0).reshape(-1, 1))
        times.append(time.perf_counter() - t0)
        u0.append(float(np.asarray(uk).ravel()[0]))
        ok.append(bool(mpc.solver_stats["success"]))
    how = f"do-mpc {do_mpc.__version__}, casadi {ca.__version__}, IPOPT via make_step (warm start: its last solution)"
    np.savez(out, times=np.array(times), u0=np.array(u0), success=np.array(ok), setup_s=setup_s, how=how)


# --- the benchmark ---------------------------------------------------------------------------------------

def benchmark(*, repeats=3, budget=4.0, pc_steps=4, peers_python=DEFAULT_PEERS_PYTHON, quick=False) -> dict:
    import casadi as ca

    t_start = time.perf_counter()
    out = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "cpus": os.cpu_count(),
           "loadavg_start": os.getloadavg(), "casadi": ca.__version__, "scenario": SCENARIO, "params": PARAMS,
           "repeats": repeats, "budget_s": budget, "target_ms": TARGET_MS}
    log("closed loop: mpc on the nonlinear plant")
    seq = record_sequence(quick=quick)
    mpc, M = seq["mpc"], seq["M"]
    out["closed_loop"] = seq["closed_loop"]
    models = {"design": mpc, "full": full_model_mpc(mpc)}
    out["models"] = {}
    refs = {}
    for key, m in models.items():
        qp = CondensedQP(m)
        X = np.array([qp.x0(s) for s in M])
        log(f"{key} model ({len(m.problem.design_states)} states): solvers")
        rows, ref = solver_table(qp, X, repeats=repeats, budget=budget)
        con = np.array([qp.constrained(z, lx, la) for z, lx, la in zip(ref["Z"], ref["LX"], ref["LA"])])
        log(f"{key} model: LinearMPC.step replay")
        ctl = replay_controller(m, M, repeats=repeats)
        u_ref = np.clip(ref["Z"][:, 0] * qp.su, -1.0, 1.0)
        over = python_overhead(qp, X, ref)
        out["models"][key] = {
            "states": len(m.problem.design_states), "nz": qp.nz, "nc": qp.nc, "steps": len(X), "constrained": int(con.sum()),
            "qp_matches_step": float(np.abs(ctl["u"] - u_ref).max()),
            "controller_step": {**stats_ms(ctl["times_s"]), "fallbacks": ctl["fallbacks"], **over},
            "solvers": [{k: v for k, v in r.items() if k not in ("times_s", "Z", "LX", "LA")} for r in rows]}
        refs[key] = {"qp": qp, "X": X, "ref": ref, "constrained": con, "ctl": ctl}

    # peers on the design model
    d = refs["design"]
    qp, X, con = d["qp"], d["X"], d["constrained"]
    data = peer_problem(mpc)
    out["peer_problem_check"] = check_peer_problem(data, qp, X)
    u_hasctl = d["ref"]["Z"][:, 0]
    ctl_t = d["ctl"]["times_s"]
    windows = {"python-control": python_control_steps(con, u_hasctl, pc_steps), "do-mpc": np.arange(len(X))}
    out["peers"] = {}
    for name in ("do-mpc", "python-control"):
        steps = windows[name]
        log(f"peer {name} on {len(steps)} steps")
        try:
            r = run_do_mpc(data, X, steps, peers_python) if name == "do-mpc" else run_python_control(data, X, steps)
        except Exception as e:  # noqa: BLE001 - a peer that cannot run is reported, not fatal
            r = {"error": f"{type(e).__name__}: {e}"}
        if "error" in r:
            out["peers"][name] = {"status": "not run", "reason": r["error"]}
            continue
        du = np.abs(r["u0"] - u_hasctl[steps]) * qp.su
        c = con[steps]
        hs = stats_ms(ctl_t[steps])
        ps = stats_ms(r["times_s"])
        solver_median = stats_ms(d["ref"]["times_s"][steps])["median_ms"]
        out["peers"][name] = {
            "status": "ran", "how": r["how"], "steps": _ranges(steps), "n": len(steps),
            "constrained": int(c.sum()), "failures": int((~r["success"]).sum()),
            **{f"peer_{k}": v for k, v in ps.items()},
            **{f"hasctl_{k}": v for k, v in hs.items()}, "ratio": ps["median_ms"] / hs["median_ms"],
            "target_ratio": TARGET_RATIO[name], "hasctl_qpoases_median_ms": solver_median,
            "ratio_vs_qpoases_call": ps["median_ms"] / solver_median, "messages": r.get("messages", []),
            "max_du_unconstrained": float(du[~c].max()) if (~c).any() else None,
            "max_u_unconstrained": float(np.abs(u_hasctl[steps][~c]).max() * qp.su) if (~c).any() else None,
            "max_du_constrained": float(du[c].max()) if c.any() else None,
            **({"setup_s": r["setup_s"]} if "setup_s" in r else {})}
    out["loadavg_end"] = os.getloadavg()
    out["wall_s"] = time.perf_counter() - t_start
    return out


# --- report --------------------------------------------------------------------------------------------

def _f(v, fmt="{:.3f}"):
    return "-" if v is None else fmt.format(v)


def render(out: dict) -> str:
    L = []
    cl = out["closed_loop"]
    L.append(f"MPC speed benchmark, {out['date']}, {out['cpus']} cores, casadi {out['casadi']}, "
             f"load average {out['loadavg_start'][0]:.2f} at start, {out['loadavg_end'][0]:.2f} at end")
    L.append(f"Sequence: design 'mpc' on '{out['params']}', scenario {out['scenario']}: {cl['solves']} solves in the "
             f"closed loop ({cl['wall_s']:.1f} s, peak travel {cl['susp_travel_peak_mm']:.1f} mm, fallbacks "
             f"{cl['fallbacks']}, qpOASES median in that loop {_f(cl['solve_ms']['median_ms'])} ms)")
    L.append(f"Times: the solver call only; per step the median over up to {out['repeats']} repeats, then median / p95 "
             f"/ max over the steps; a solver gets {out['budget_s']:g} s per model (slow ones run every k-th step).")
    L.append("check: KKT = max kkt_residual (CasADi rows, solver's multipliers); dev = max |z - z_qpOASES| / "
             "max(1, |z_qpOASES|) (PyPI rows).  fails: reported failure, non-finite, KKT above LinearMPC's acceptance "
             "or dev > 1e-6; silent: of those, reported as success.  max|du|: first move vs qpOASES [valve stroke].")
    for key, title in (("design", "design model (LinearMPC as shipped)"), ("full", "full linear model")):
        m = out["models"][key]
        L.append("")
        L.append(f"== Solvers, {title}: {m['states']} states, horizon 20, QP {m['nz']} variables x {m['nc']} "
                 f"constraints, {m['steps']} steps ({m['constrained']} constrained); target: median <= "
                 f"{out['target_ms']:g} ms" + (" on this model" if key == "full" else " (on the full model)"))
        L.append(f"{'solver':40s} {'median':>8s} {'p95':>8s} {'max':>8s} {'check':>12s} {'fails':>5s} {'silent':>6s} "
                 f"{'max|du|':>8s} {'steps':>13s} {'rep':>3s}  target")
        notes, stopped = [], []
        for r in m["solvers"]:
            if r["status"] != "ran":
                notes.append(f"  {r['solver']}: {r['status']}: {r['reason']}")
                continue
            check = ("KKT " + _f(r["kkt_max"], "{:.0e}")) if r.get("kkt_max") is not None \
                else ("dev " + _f(r.get("max_dev"), "{:.0e}"))
            if r.get("stopped"):
                stopped.append(f"  {r['solver']}: {r['stopped']}; figures over the {r['steps']} steps it did")
            steps = f"{r['steps']}/{r['of']}" + (f" (1/{r['stride']})" if r.get("stride", 1) > 1 else "")
            met = "met" if r["median_ms"] <= out["target_ms"] else "NOT met"
            L.append(f"{r['solver']:40s} {_f(r['median_ms']):>8s} {_f(r['p95_ms']):>8s} "
                     f"{_f(r['max_ms'], '{:.2f}'):>8s} "
                     f"{check:>12s} {r['fails']:>5d} {r['silent']:>6d} {_f(r.get('max_du'), '{:.0e}'):>8s} "
                     f"{steps:>13s} {r['repeats']:>3d}  {met}")
        c = m["controller_step"]
        L.append(f"hasctl LinearMPC.step (whole step): median {_f(c['median_ms'])} ms, p95 {_f(c['p95_ms'])} ms "
                 f"(QP vectors {_f(c['qp_vectors_median_ms'])} ms + qpOASES + KKT check "
                 f"{_f(c['kkt_check_median_ms'])} ms + rest); fallbacks {c['fallbacks']}; its moves vs the "
                 f"benchmark's QP: max|du| {m['qp_matches_step']:.0e}")
        L.append("Not timed (each solver runs in a forked process, with a deadline):")
        L.extend(notes or ["  (none)"])
        if stopped:
            L.append("Stopped early:")
            L.extend(stopped)
        if key == "design":
            L.append("PyPI rows:")
            for r in m["solvers"]:
                if "how" in r:
                    L.append(f"  {r['solver']}: {r['how']}")
    pc = out["peer_problem_check"]
    L.append("")
    L.append(f"== Peers on the same problem (design model, horizon 20); their problem vs hasctl's QP: objective "
             f"{pc['objective_rel']:.0e} (relative), constraint rows {pc['constraints_abs']:.0e} (absolute)")
    L.append(f"{'peer':15s} {'steps':>13s} {'median ms':>10s} {'p95 ms':>9s} {'hasctl ms':>9s} {'ratio':>8s} "
             f"{'target':>7s} {'':7s} {'vs qpOASES call':>15s} {'fails':>5s}")
    for name, p in out["peers"].items():
        if p["status"] != "ran":
            L.append(f"{name:15s} not run: {p['reason']}")
            continue
        met = "met" if p["ratio"] >= p["target_ratio"] else "NOT met"
        L.append(f"{name:15s} {p['steps']:>13s} {_f(p['peer_median_ms'], '{:.2f}'):>10s} "
                 f"{_f(p['peer_p95_ms'], '{:.2f}'):>9s} {_f(p['hasctl_median_ms']):>9s} {p['ratio']:>7.1f}x "
                 f"{'>=' + format(p['target_ratio'], 'g') + 'x':>7s} {met:7s} {p['ratio_vs_qpoases_call']:>14.1f}x "
                 f"{p['failures']:>5d}")
        L.append(f"{'':15s} {p['how']}" + (f"; setup {p['setup_s']:.2f} s (not timed)" if "setup_s" in p else ""))
        L.append(f"{'':15s} first move vs hasctl [valve stroke]: unconstrained steps max|du| "
                 f"{_f(p['max_du_unconstrained'], '{:.1e}')} over {p['n'] - p['constrained']} (largest move there "
                 f"{_f(p['max_u_unconstrained'], '{:.2f}')}); constrained steps "
                 f"{_f(p['max_du_constrained'], '{:.1e}')} "
                 f"over {p['constrained']}")
        for msg in p["messages"]:
            L.append(f"{'':15s} failure message: {msg}")
    L.append("ratio = peer's whole MPC step / hasctl's whole LinearMPC.step, medians over the same states; "
             "'vs qpOASES call' divides by the solver call alone (the 'casadi qpoases' row).  Same model, cost, slacks and constraints (module "
             "docstring); differences in the move come from the peers' solvers and tolerances.")
    L.append(f"Benchmark wall time {out['wall_s']:.0f} s.")
    return "\n".join(L)


def _jsonable(v):
    """Plain JSON: numpy scalars to Python, non-finite numbers to None."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    return v


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--budget", type=float, default=4.0, help="seconds one solver may spend on one model")
    ap.add_argument("--pc-steps", type=int, default=4, help="steps python-control solves (it is slow)")
    ap.add_argument("--peers-python", default=str(DEFAULT_PEERS_PYTHON), help="interpreter with do-mpc")
    ap.add_argument("--quick", action="store_true", help="20 steps, one repeat, 1 s budget, 2 python-control steps")
    ap.add_argument("--dompc-worker", nargs=2, metavar=("IN", "OUT"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.dompc_worker:
        dompc_worker(*a.dompc_worker)
        return 0
    if a.repeats < 1 or a.budget <= 0 or a.pc_steps < 1:
        print("mpc_speed: --repeats and --pc-steps must be >= 1 and --budget > 0", file=sys.stderr)
        return 2
    out = benchmark(repeats=1 if a.quick else a.repeats, budget=min(a.budget, 1.0) if a.quick else a.budget,
                    pc_steps=min(a.pc_steps, 2) if a.quick else a.pc_steps, peers_python=a.peers_python,
                    quick=a.quick)
    print(json.dumps(_jsonable(out)) if a.json else render(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
