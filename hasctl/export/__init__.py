"""C export of designs: the discrete LTI designs as plain C99 (:mod:`hasctl.export.c`), the linear MPCs by
CasADi code generation around DAQP (:mod:`hasctl.export.mpc`).

Examples
--------
>>> import hasctl, tempfile
>>> d = hasctl.registry.design("lqr", hasctl.parameters.thesis())
>>> paths = export(d, out=tempfile.mkdtemp())
>>> [p.rsplit("/", 1)[1] for p in paths]
['lqr.h', 'lqr.c', 'harness.c']
"""

from __future__ import annotations

from ..synthesis.controllers import LinearController
from ..synthesis.design import Design
from ..synthesis.linear_mpc import LinearMPC
from ..synthesis.supervisor import Supervised
from .c import export_c
from .mpc import export_mpc

__all__ = ["export", "export_c", "export_mpc", "exportable"]


def _mpc_of(ctrl):
    inner = ctrl.inner if isinstance(ctrl, Supervised) else ctrl
    return inner if isinstance(inner, LinearMPC) else None


def exportable(design: Design) -> bool:
    """True when ``design``'s controller exports to C (a LinearController or a linear MPC)."""
    c = design.controller
    return c is not None and (isinstance(c, LinearController) or _mpc_of(c) is not None)


def export(design: Design, *, out, name: str | None = None) -> list[str]:
    """Write ``design``'s controller as C into ``out``; returns the paths.

    LTI designs (a :class:`~hasctl.synthesis.controllers.LinearController`, with its supervisor) give
    ``NAME.h``, ``NAME.c`` and ``harness.c``; the linear MPCs the generated QP code, ``NAME.c`` around
    DAQP and a Makefile.  Anything else is refused with a one-line ValueError.
    """
    if not isinstance(design, Design):
        raise ValueError(f"export takes a hasctl.Design (e.g. hasctl.registry.design('lqr', params)), "
                         f"not {type(design).__name__}")
    ctrl = design.controller
    name = (name or design.name).replace("-", "_")
    if ctrl is not None and hasattr(ctrl, "as_linear"):
        ctrl = ctrl.as_linear()
    if ctrl is not None and _mpc_of(ctrl) is not None:
        return export_mpc(ctrl, out=out, name=name)
    if not isinstance(ctrl, LinearController):
        kind = "no controller" if ctrl is None else f"a {type(ctrl).__name__}"
        raise ValueError(f"design {design.name!r} cannot be exported to C: it has {kind}; C export covers "
                         f"discrete LTI controllers (hasctl.LinearController) and the linear MPCs")
    if not name.isidentifier():
        raise ValueError(f"export name {name!r} is not a C identifier: give name= (letters, digits, _)")
    return export_c(ctrl, out=out, name=name)
