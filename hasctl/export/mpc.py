"""``hasctl export`` of the MPC designs: the generated move (:mod:`hasctl.codegen.mpc`) with a harness.

This module writes into ``out``:

* ``NAME_qp.c`` / ``.h``: the generated ``prep`` and ``post`` around the QP;
* ``NAME.h`` / ``NAME.c``: ``NAME_init(NAME_state *s)`` and ``NAME_step(NAME_state *s, const double
  m[NAME_NM], const double road[NAME_NV], double u[1])`` at the loop rate (:mod:`hasctl.codegen.mpc`
  says what they do);
* ``harness.c`` (stdin records of ``NM + NV`` doubles -> commands; ``--bench R`` replays the input R
  times and prints the time per loop step and per move) and a ``Makefile`` that links the DAQP
  library CasADi ships (for a target, compile DAQP's sources, MIT licence, with the same files).
"""

from __future__ import annotations

from pathlib import Path

from ..codegen.mpc import PRIMAL_TOL, daqp_build_flags, mpc_sources

__all__ = ["PRIMAL_TOL", "daqp_build_flags", "export_mpc"]


def export_mpc(ctrl, *, out, name: str) -> list[str]:
    """Write the MPC ``ctrl`` (a :class:`~hasctl.synthesis.monitor.SupplyMonitor` around a ``LinearMPC``, or the
    bare ``LinearMPC``) as C into ``out``; returns the paths (header, sources, harness, Makefile)."""
    src = mpc_sources(ctrl, name=name)
    name, nm, nv = src.name, src.nm, src.nv
    N = name.upper()
    qpname = f"{name}_qp"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for fname in (f"{qpname}.c", f"{qpname}.h"):
        (out / fname).write_text(src.files[fname])
    header, body = src.files[f"{name}.h"], src.files[f"{name}.c"]
    rec = nm + nv
    harness = f"""/* harness for {name}: stdin binary doubles, {nm} measurements + {nv} road values per sample -> stdout
 * one command per sample; "harness --bench R" replays the input R times and prints the median time
 * per loop sample and per move. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "{name}.h"
static int cmp(const void *a, const void *b) {{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}}
int main(int argc, char **argv) {{
    static {name}_state s;
    size_t cap = 1024, n = 0;
    double *rec = malloc(cap * {rec} * sizeof(double)), u[1];
    while (rec && fread(rec + n * {rec}, sizeof(double), {rec}, stdin) == {rec}) {{
        if (++n == cap) {{ cap *= 2; rec = realloc(rec, cap * {rec} * sizeof(double)); }}
    }}
    if (!rec || {name}_init(&s) != 0) return 1;
    if (argc == 3 && strcmp(argv[1], "--bench") == 0) {{
        long reps = atol(argv[2]);
        double *t, acc = 0.0;
        if (reps < 1 || n == 0) {{ fprintf(stderr, "--bench needs a positive count and input records\\n"); return 2; }}
        t = malloc((size_t)reps * sizeof(double));
        if (!t) return 1;
        for (long r = 0; r < reps; ++r) {{
            struct timespec t0, t1;
            {name}_free(&s);
            if ({name}_init(&s) != 0) return 1;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            for (size_t k = 0; k < n; ++k) {{ {name}_step(&s, rec + k * {rec}, rec + k * {rec} + {nm}, u); acc += u[0]; }}
            clock_gettime(CLOCK_MONOTONIC, &t1);
            t[r] = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)n;
        }}
        qsort(t, (size_t)reps, sizeof(double), cmp);
        printf("%.1f ns per loop sample, %.1f us per move (median of %ld replays of %zu samples; fallbacks %ld; checksum %g)\\n",
               t[reps / 2], 1e-3 * t[reps / 2] * {N}_EVERY, reps, n, s.fallbacks, acc);
        return 0;
    }}
    for (size_t k = 0; k < n; ++k) {{
        {name}_step(&s, rec + k * {rec}, rec + k * {rec} + {nm}, u);
        fwrite(u, sizeof(double), 1, stdout);
    }}
    fprintf(stderr, "fallbacks %ld\\n", s.fallbacks);
    return 0;
}}
"""
    flags = daqp_build_flags()
    makefile = f"""# build the {name} harness against the DAQP library shipped with casadi (hasctl export)
CFLAGS ?= -std=c99 -O2 -Wall
harness: harness.c {name}.c {qpname}.c
\t$(CC) $(CFLAGS) {flags[0]} harness.c {name}.c {qpname}.c -o harness {" ".join(flags[1:])}
"""
    paths = [out / f"{name}.h", out / f"{name}.c", out / "harness.c", out / "Makefile"]
    for p, text in zip(paths, (header, body, harness, makefile)):
        p.write_text(text)
    return [str(paths[0]), str(out / f"{qpname}.h"), str(paths[1]), str(out / f"{qpname}.c"), str(paths[2]),
            str(paths[3])]
