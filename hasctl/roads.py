"""Road profiles.  ISO 8608 classes and their spectra (generators come with the simulation engine).

ISO 8608: one-sided displacement PSD ``G_d(n) = G_d(n0) (n/n0)^-w``, ``n0 = 0.1`` cycles/m, ``w = 2``,
geometric-mean ``G_d(n0)`` per class A-H (REFERENCES.md).  At vehicle speed V the road *velocity* of
a w = 2 road is white: one-sided PSD ``(2 pi n0)^2 G_d(n0) V`` [(m/s)^2/Hz].

Examples
--------
>>> round(ISO8608_GD0["C"] * 1e6)
256
>>> abs(velocity_psd("C", speed=20.0) - (2 * 3.141592653589793 * 0.1) ** 2 * 256e-6 * 20.0) < 1e-15
True
"""

from __future__ import annotations

import math

__all__ = ["ISO8608_GD0", "N0", "velocity_psd"]

N0 = 0.1  #: reference spatial frequency [cycles/m]
#: geometric-mean G_d(n0) [m^3] per ISO 8608 class (class limits are x1/2 and x2)
ISO8608_GD0 = {c: 16e-6 * 4 ** k for k, c in enumerate("ABCDEFGH")}


def _gd0(road_class: str) -> float:
    try:
        return ISO8608_GD0[road_class.upper()]
    except (KeyError, AttributeError):
        raise ValueError(f"road class {road_class!r} is not one of {', '.join(ISO8608_GD0)}") from None


def velocity_psd(road_class: str, *, speed: float) -> float:
    """One-sided PSD of the vertical road velocity of an ISO 8608 class at ``speed`` [m/s]."""
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed: {speed!r} m/s must be positive and finite")
    return (2 * math.pi * N0) ** 2 * _gd0(road_class) * speed
