"""C for the linear MPC's move: CasADi code generation around DAQP.

:meth:`hasctl.synthesis.mpc_qp.MPCProblem.qp_functions` gives the move around its QP as two CasADi
Functions: ``prep`` assembles the QP's changing vectors from the measurements and the road ahead by
the same code as the Python controller, ``post`` applies the Python controller's KKT-residual test
and falls back to the LQR move.  CasADi generates both (``NAME_qp.c``).  Between them ``NAME.c``
calls DAQP (a dual active-set QP solver for embedded MPC: Arnström, Bemporad & Axehill, IEEE TAC
2022) directly, set up once: the constant Hessian is factorised in ``NAME_init``, each move only
updates the linear term and the bounds (``update_ldp``) and starts from the previous move's working
set.  ``NAME_step(NAME_state *s, const double m[NAME_NM], const double road[NAME_NV], double u[1])``
runs at the loop rate: a new move every ``NAME_EVERY`` samples, held in between, fallbacks counted in
``s->fallbacks``, then the supply monitor, as in Python; ``road`` is the previewed road velocity [m/s]
averaged over each MPC interval ahead (``mpc-preview``; ``mpc`` ignores it); the QP's constants are
``static const``.  ``NAME_init`` allocates DAQP's workspace once (``malloc`` inside ``setup_daqp``);
``NAME_step`` allocates nothing.

The same sources serve the C export (:mod:`hasctl.export.mpc`, which adds a harness and a Makefile)
and the simulator's compiled loop (:mod:`hasctl.simulation.compiled`).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .carrays import c_array as _arr, failed_sensor_c
from ..synthesis.supervisor import supervisor_c

#: the state fields of a controller without a supervisor: the last command, the (never set) trip code
_U_LAST = "    double u_last;\n    int sup_code, sup_channel;\n"

__all__ = ["PRIMAL_TOL", "MPCSources", "daqp_build_flags", "mpc_sources"]

#: DAQP's primal feasibility tolerance in the generated code (its default is 1e-6)
PRIMAL_TOL = 1e-9


def daqp_build_flags() -> list[str]:
    """gcc flags that find DAQP's header and the library shipped in the casadi package."""
    root = Path(os.path.dirname(ca.__file__))
    return [f"-I{root / 'include'}", f"-L{root}", "-ldaqp", f"-Wl,-rpath,{root}", "-lm"]


def generate_pair(qpname: str, prep: ca.Function, post: ca.Function) -> tuple[str, str]:
    """CasADi's C for ``prep`` and ``post`` in one file ``qpname.c`` with its header: ``(source, header)``."""
    cg = ca.CodeGenerator(f"{qpname}.c", {"with_header": True, "casadi_int": "long int"})
    cg.add(prep)
    cg.add(post)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + os.sep)
        return (Path(tmp) / f"{qpname}.c").read_text(), (Path(tmp) / f"{qpname}.h").read_text()


def work_fields_c(work: dict) -> str:
    """The state struct's work arrays for the generated functions (sizes from :func:`_generated_work`)."""
    return (f"    const casadi_real *arg[{work['arg']}];\n    casadi_real *res_[{work['res']}];\n"
            f"    casadi_int iw[{max(work['iw'], 1)}];\n    casadi_real w[{max(work['w'], 1)}];\n")


def _generated_work(src: str, names) -> dict:
    """The work-array sizes the generated code declares (``NAME_work``), the largest over ``names``:
    smaller than the CasADi VM's ``sz_w`` (1254 against 24453 doubles here); ``NAME_init`` checks them."""
    import re

    out = {"arg": 0, "res": 0, "iw": 0, "w": 0}
    for fn in names:
        body = re.search(rf"int {fn}_work\(.*?\{{(.*?)return 0;", src, re.S)
        if body is None:
            raise RuntimeError(f"the generated code has no {fn}_work")
        for k in out:
            out[k] = max(out[k], int(re.search(rf"\*sz_{k} = (\d+);", body.group(1)).group(1)))
    return out


@dataclass(frozen=True)
class MPCSources:
    """The C of one MPC move at the loop rate: ``files`` (name -> text: ``NAME.h``, ``NAME.c``,
    ``NAME_qp.h``, ``NAME_qp.c``) and the sizes a caller needs."""

    name: str
    files: dict
    nm: int
    nv: int
    every: int
    horizon: int
    nz: int
    na: int
    monitor: bool


def _entry_c(name: str, sup, nm: int) -> str:
    """The start of a generated MPC step: once tripped the safe command; the supervisor (or, without one,
    the failed-sensor latch) before any move."""
    if sup is None:
        return failed_sensor_c(nm, "0.0")
    return f"""    if (s->tripped || {name}_supervise(s, m, s->u_last)) {{   /* the safe command, no move */
        s->tripped = 1;
        u[0] = SUP_SAFE;
        s->u_last = u[0];
        s->k++;
        return 1;
    }}
"""


def mpc_sources(ctrl, *, name: str) -> MPCSources:
    """The C of the MPC ``ctrl`` (a :class:`~hasctl.synthesis.supervisor.Supervised` around a ``LinearMPC``,
    or the bare ``LinearMPC``): ``NAME_init`` / ``NAME_step`` around DAQP (module docstring)."""
    from ..synthesis.linear_mpc import LinearMPC

    mpc = getattr(ctrl, "inner", ctrl)
    if not isinstance(mpc, LinearMPC):
        raise ValueError(f"{getattr(ctrl, 'name', ctrl)!r} is not a linear MPC")
    name = name.replace("-", "_")
    if not name.isidentifier():
        raise ValueError(f"export name {name!r} is not a C identifier")
    prep, post = mpc.problem.qp_functions()
    qpname = f"{name}_qp"
    qp_c, qp_h = generate_pair(qpname, prep, post)
    const = mpc.problem.qp_constants
    H, A, lbx, ubx = const["h"], const["a"], const["lbx"], const["ubx"]
    nz, na = H.shape[0], A.shape[0]
    nm_mpc, nv = prep.size1_in(0), prep.size1_in(1)
    work = _generated_work(qp_c, (prep.name(), post.name()))
    N = name.upper()
    sup = ctrl.supervision if ctrl is not mpc else None       # the supervisor, as in Supervised.step
    nm = sup.nm if sup is not None else nm_mpc
    sup_fields, sup_code, sup_reset = supervisor_c(sup, name) if sup is not None else ("", "", "")
    u_init = float(np.ravel(getattr(mpc, "u0", [0.0]))[0]) if np.size(getattr(mpc, "u0", [0.0])) else 0.0
    s = mpc.settings
    doubles = nz * nz + na * nz + nz + 2 * (nz + na) + nz + (nz + na)   # H, A, f, bu, bl, x, lam
    header = f"""/* {name}: the hasctl "{mpc.name}" controller, generated by hasctl export (C99).
 * Loop sample time {mpc.dt:g} s, a move every {mpc.every} samples ({s.ts:g} s), horizon {s.horizon}; QP: {nz} variables,
 * {na} constraints, solved by DAQP (set up once, warm-started from the last working set).
 * Measurements (SI, in this order): {", ".join(ctrl.measurements)}{"; the first " + str(nm_mpc) + " are the MPC's, the rest the supervisor's" if nm != nm_mpc else ""}.
 * road[{nv}]: previewed road velocity [m/s] averaged over each MPC interval ahead{"" if mpc.preview else " (ignored: no preview)"}.
 * Memory: {doubles + work["w"]} doubles, {nz + na} ints and {work["iw"]} casadi_ints in {name}_state, plus DAQP's workspace from {name}_init. */
#ifndef {N}_H
#define {N}_H
#include <daqp/api.h>
#include "{qpname}.h"
#define {N}_NM {nm}
#define {N}_NV {nv}
#define {N}_NU 1
#define {N}_EVERY {mpc.every}
#define {N}_HORIZON {s.horizon}
#define {N}_DT {mpc.dt!r}
#define {N}_NZ {nz}
#define {N}_NA {na}
static const char *const {N}_MEASUREMENTS[{nm}] = {{{", ".join(f'"{m}"' for m in ctrl.measurements)}}};
typedef struct {{
    long k, fallbacks;
    double u, kkt;
    int tripped, exitflag, failed;
{sup_fields or _U_LAST}
    DAQPProblem qp;
    DAQPWorkspace work;
    DAQPSettings settings;
    DAQPResult res;
    double H[{nz * nz}], A[{na * nz}], f[{nz}], bu[{nz + na}], bl[{nz + na}], x[{nz}], lam[{nz + na}];
    int sense[{nz + na}];
{work_fields_c(work)}}} {name}_state;
/* once, before the loop (allocates DAQP's workspace); returns 0, DAQP's negative setup flag, or -100 when
   the generated code needs more work memory than the state holds */
int {name}_init({name}_state *s);
/* frees DAQP's workspace */
void {name}_free({name}_state *s);
/* one loop sample: measurements m and the road ahead -> command u; returns 1 once the supervisor has tripped
   (the safe command from then on: no more moves) */
int {name}_step({name}_state *s, const double m[{N}_NM], const double road[{N}_NV], double u[{N}_NU]);
/* 1 when the last move used the travel slack (the soft travel constraint was active) */
static inline int {name}_travel_active(const {name}_state *s) {{
    double top = 0.0;
    for (int i = 0; i < {N}_HORIZON; ++i) top = s->x[{N}_HORIZON + i] > top ? s->x[{N}_HORIZON + i] : top;
    return top > 1e-9;
}}
#endif
"""
    body = f"""#include <string.h>
#include <daqp/utils.h>
#include <daqp/auxiliary.h>
#include "{name}.h"

/* the QP's constants: H (column-major = row-major, symmetric), A row by row, the bounds on z */
{_arr("H_", H.T)}{_arr("A_", A)}{_arr("LBX", lbx, inf="DAQP_INF")}{_arr("UBX", ubx, inf="DAQP_INF")}{sup_code}
int {name}_init({name}_state *s) {{
    int i, flag;
    double t;
    memset(s, 0, sizeof *s);
    s->u_last = {u_init!r};
{sup_reset}    memcpy(s->H, H_, sizeof H_);
    memcpy(s->A, A_, sizeof A_);
    for (i = 0; i < {nz}; ++i) {{ s->bl[i] = LBX[i]; s->bu[i] = UBX[i]; }}
    for (i = {nz}; i < {nz + na}; ++i) {{ s->bl[i] = -DAQP_INF; s->bu[i] = 0.0; }}
    s->qp.n = {nz};
    s->qp.m = {nz + na};
    s->qp.ms = {nz};
    s->qp.H = s->H;
    s->qp.f = s->f;
    s->qp.A = s->A;
    s->qp.bupper = s->bu;
    s->qp.blower = s->bl;
    s->qp.sense = s->sense;
    {{  /* the generated functions must fit the work arrays sized at export */
        casadi_int a, r, iw, w, k;
        for (k = 0; k < 2; ++k) {{
            if (k == 0) {prep.name()}_work(&a, &r, &iw, &w); else {post.name()}_work(&a, &r, &iw, &w);
            if (a > {work["arg"]} || r > {work["res"]} || iw > {max(work["iw"], 1)} || w > {max(work["w"], 1)}) return -100;
        }}
    }}
    daqp_default_settings(&s->settings);
    s->settings.primal_tol = {PRIMAL_TOL!r};
    s->work.settings = &s->settings;
    flag = setup_daqp(&s->qp, &s->work, &t);
    s->res.x = s->x;
    s->res.lam = s->lam;
    return flag < 0 ? flag : 0;
}}

void {name}_free({name}_state *s) {{
    s->work.settings = NULL;             /* ours, not DAQP's to free */
    free_daqp_ldp(&s->work);
    free_daqp_workspace(&s->work);
}}

int {name}_step({name}_state *s, const double m[{N}_NM], const double road[{N}_NV], double u[{N}_NU]) {{
{_entry_c(name, sup, nm)}    if (s->k % {N}_EVERY == 0) {{
        double fallback = 1.0, u_lqr = 0.0;
        s->arg[0] = m;
        s->arg[1] = road;
        s->res_[0] = s->f;
        s->res_[1] = s->bu + {nz};
        {prep.name()}(s->arg, s->res_, s->iw, s->w, 0);
        update_ldp(UPDATE_v + UPDATE_d, &s->work);
        daqp_solve(&s->res, &s->work);
        s->exitflag = s->res.exitflag;
        /* put the variables on their active bounds exactly: warm-started, DAQP recovers them to about
           1e-9, which times the exact penalty's multiplier (1e3) fails the KKT test's complementarity */
        for (int i = 0; i < {nz}; ++i) {{
            if (s->lam[i] < 0.0) s->x[i] = s->bl[i];
            else if (s->lam[i] > 0.0) s->x[i] = s->bu[i];
        }}
        s->arg[2] = s->x;
        s->arg[3] = s->lam;
        s->arg[4] = s->lam + {nz};
        s->res_[0] = &s->u;
        s->res_[1] = &fallback;
        s->res_[2] = &s->kkt;
        s->res_[3] = &u_lqr;
        {post.name()}(s->arg, s->res_, s->iw, s->w, 0);
        if (s->exitflag < 0) {{          /* the LQR move, and a cold start next move, as in Python */
            fallback = 1.0;
            s->u = u_lqr;
            deactivate_constraints(&s->work);
            reset_daqp_workspace(&s->work);
        }}
        if (fallback > 0.5) s->fallbacks++;
    }}
    s->k++;
    u[0] = s->u;
    s->u_last = u[0];
    return 0;
}}
"""
    files = {f"{name}.h": header, f"{name}.c": body, f"{qpname}.h": qp_h, f"{qpname}.c": qp_c}
    return MPCSources(name=name, files=files, nm=nm, nv=nv, every=mpc.every, horizon=s.horizon, nz=nz, na=na,
                      monitor=sup is not None)
