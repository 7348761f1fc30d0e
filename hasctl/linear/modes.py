"""Modal analysis: poles with natural frequency and damping, each named by the mode it belongs to.

A mode is named by the group of states that participates most in it.  Participation factors
``p_ki = |l_ik r_ki|`` (left and right eigenvectors, ``l_i r_i = 1``) are dimensionless and do not
depend on how the states are scaled, so the naming is the same in SI or in scaled units.

Groups: ``body`` (v_body, spring_ext), ``wheel`` (v_wheel, tyre_ext), ``spool``, ``supply``
(p_supply), ``lines`` (port pressures and line flows), ``hydraulic`` (chamber pressures).

Examples
--------
>>> import hasctl
>>> modes = modal_analysis(hasctl.PassiveSuspension(hasctl.parameters.thesis()).linearize())
>>> [(m.name, round(m.wn_hz, 2)) for m in modes if m.imag >= 0]
[('body', 1.16), ('wheel', 9.36)]
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg

__all__ = ["Mode", "MODE_GROUPS", "modal_analysis", "format_modes"]

MODE_GROUPS: dict[str, tuple[str, ...]] = {
    "body": ("v_body", "spring_ext"),
    "wheel": ("v_wheel", "tyre_ext"),
    "spool": ("spool",),
    "supply": ("p_supply",),
    "lines": ("p_port_a", "p_port_b", "q_line_a", "q_line_b"),
    "hydraulic": ("p_a", "p_b"),
}


@dataclass(frozen=True)
class Mode:
    """One pole: ``real``, ``imag`` [rad/s], ``wn_hz``, ``zeta``, its ``name`` and participations."""

    real: float
    imag: float
    wn_hz: float
    zeta: float
    name: str
    participation: dict

    def as_dict(self) -> dict:
        return {"name": self.name, "real": self.real, "imag": self.imag, "wn_hz": self.wn_hz,
                "zeta": self.zeta, "participation": self.participation}


def _group_of(state: str) -> str:
    for g, members in MODE_GROUPS.items():
        if state in members:
            return g
    return "other"


def modal_analysis(G: control.StateSpace) -> list[Mode]:
    """Poles of ``G`` sorted by natural frequency, named by their dominant state group."""
    A = np.asarray(G.A, float)
    if A.size == 0:
        return []
    lam, L, R = scipy.linalg.eig(A, left=True, right=True)
    states = list(G.state_labels)
    modes = []
    for i, s in enumerate(lam):
        l, r = L[:, i].conj(), R[:, i]
        p = np.abs(l * r) / abs(l @ r)
        p = p / p.sum()
        groups: dict[str, float] = {}
        for k, name in enumerate(states):
            g = _group_of(name)
            groups[g] = groups.get(g, 0.0) + float(p[k])
        name = max(groups, key=groups.get)
        wn = abs(s)
        modes.append(Mode(real=float(s.real), imag=float(s.imag), wn_hz=float(wn / (2 * np.pi)),
                          zeta=float(-s.real / wn) if wn > 0 else 1.0, name=name,
                          participation={k: round(v, 4) for k, v in sorted(groups.items(),
                                                                          key=lambda kv: -kv[1])}))
    return sorted(modes, key=lambda m: (m.wn_hz, m.imag))


def format_modes(modes: list[Mode]) -> str:
    """A table of the modes, one line per pole (conjugate pairs once)."""
    lines = [f"{'mode':10s} {'pole [1/s]':>26s} {'f_n [Hz]':>10s} {'zeta':>7s}  participation"]
    for m in modes:
        if m.imag < 0:
            continue
        top = ", ".join(f"{k} {v:.2f}" for k, v in list(m.participation.items())[:2])
        pole = f"{m.real:.4g} {'+' if m.imag >= 0 else '-'} {abs(m.imag):.4g}j" if m.imag else f"{m.real:.4g}"
        lines.append(f"{m.name:10s} {pole:>26s} {m.wn_hz:10.4g} {m.zeta:7.3f}  {top}")
    return "\n".join(lines)
