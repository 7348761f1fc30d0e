"""C text for constant arrays and the failed-sensor latch, shared by the generated controllers (the
supervisor's C is :func:`hasctl.synthesis.supervisor.supervisor_c`)."""

from __future__ import annotations

import numpy as np

__all__ = ["c_array", "failed_sensor_c", "nonfinite_c"]


def c_array(name: str, M, *, inf: str | None = None) -> str:
    """``M`` (row-major) as a ``static const double`` array; infinite entries as ``+-inf`` (a C
    expression, e.g. ``DAQP_INF``) where given, else refused."""
    flat = np.asarray(M, float).ravel(order="C")
    if flat.size == 0:
        return f"static const double {name}[1] = {{0.0}};  /* empty */\n"
    if not np.all(np.isfinite(flat)) and (inf is None or np.any(np.isnan(flat))):
        raise ValueError(f"C array {name}: non-finite entries")

    def num(v):
        return f"{v:.17g}" if np.isfinite(v) else (inf if v > 0 else f"-{inf}")

    body = ",\n    ".join(", ".join(num(v) for v in flat[i:i + 4]) for i in range(0, flat.size, 4))
    return f"static const double {name}[{flat.size}] = {{\n    {body}\n}};\n"


def nonfinite_c(nm: int) -> str:
    """C that latches the safe state when any of the ``nm`` measurements ``m`` is NaN or infinite (a
    failed sensor): ``x - x`` is 0 for every finite x and NaN otherwise (no libm needed)."""
    return (f"    for (int j = 0; j < {nm}; ++j) if (m[j] - m[j] != 0.0) {{ s->tripped = 1; s->failed = 1; }}\n")


def failed_sensor_c(nm: int, safe: str) -> str:
    """C for an MPC's step: a NaN or infinite measurement (a failed sensor) latches the safe state and
    returns the ``safe`` command at once, without a move (the Python wrapper never passes it to the law)."""
    return f"""    {{  /* a NaN or infinite measurement is a failed sensor: the safe command, no move */
        int bad = 0;
        for (int j = 0; j < {nm}; ++j) if (m[j] - m[j] != 0.0) bad = 1;
        if (bad) {{
            s->tripped = 1;
            s->failed = 1;
            u[0] = {safe};
            return 1;
        }}
    }}
"""
