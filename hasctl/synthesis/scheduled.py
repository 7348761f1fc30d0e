"""A static gain scheduled on how rough the road is, estimated from the measured suspension travel.

The hydraulics soften a linear design as the stroke grows (the valve's flow and the supply limit it), so a
gain that meets the tyre-load limit on class C spends too much of it on smooth roads, where the car is
nearly linear; a gain gentle enough for smooth roads gives comfort away on rough ones.
:class:`ScheduledGain` blends two static gains on the same measurements,

    u = clip(u0 + D(a) (m - m0), lower, upper),  D(a) = (1 - a) D_smooth + a D_rough,
    a = clip((s - s_lo) / (s_hi - s_lo), 0, 1),   s = sqrt(r),  r+ = r + (dt / tau) ((m_t - m0_t)^2 - r),

where ``m_t`` is the measured suspension travel (``spring_ext``), ``r`` its mean square over the last
``tau`` seconds (a first-order filter; with ``attack`` it rises with that shorter time constant and
decays with ``tau``, an envelope follower) and ``s`` its RMS estimate: the road's roughness as the car
feels it, whatever the class and speed that make it.  The estimate starts at ``s_lo`` (the gentle gain).
The blend's thresholds are chosen on the acceptance grid (``tools/lqr_pareto.py``).

Examples
--------
>>> import numpy as np
>>> K = ScheduledGain(D_smooth=[[-1.0, 0.0]], D_rough=[[-3.0, 0.0]], dt=1e-3, measurements=("spring_ext", "v"),
...                   m0=np.zeros(2), u0=np.zeros(1), travel_lo=0.001, travel_hi=0.002, tau=0.01)
>>> K.reset(); K.step(0.0, np.array([0.0, 0.0])).tolist(), K.blend
([0.0], 0.0)
>>> for k in range(200):
...     u = K.step(k * 1e-3, np.array([0.01, 0.0]))       # 10 mm of travel: rough
>>> round(K.blend, 6), u.tolist()
(1.0, [-0.03])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ScheduledGain", "RoughnessEstimate", "SCHEDULE_SIGNAL"]

#: the measurement the schedule reads: the suspension travel (spring extension)
SCHEDULE_SIGNAL = "spring_ext"


@dataclass
class RoughnessEstimate:
    """The road's roughness as the car feels it, and the blend it sets (module docstring): ``r``, the mean
    square of the travel deviation over the last ``tau`` seconds (rising with ``attack`` when given), and
    ``blend = clip((sqrt(r) - travel_lo) / (travel_hi - travel_lo), 0, 1)``.  Shared by
    :class:`ScheduledGain` and the scheduled NMPC (:class:`hasctl.synthesis.nonlinear_mpc.CostSchedule`).

    >>> e = RoughnessEstimate(travel_lo=0.001, travel_hi=0.002, dt=1e-3, tau=0.01)
    >>> e.blend
    0.0
    >>> for _ in range(200):
    ...     e.update(0.01)
    >>> e.blend
    1.0
    """

    travel_lo: float
    travel_hi: float
    dt: float
    tau: float = 1.0
    attack: float | None = None

    def __post_init__(self) -> None:
        if not (0 < self.travel_lo < self.travel_hi and math.isfinite(self.travel_hi)):
            raise ValueError(f"the schedule's travel thresholds {self.travel_lo!r} < {self.travel_hi!r} must be "
                             f"positive and increasing [m]")
        if not (self.tau > 0 and math.isfinite(self.tau) and self.dt > 0):
            raise ValueError(f"the schedule's tau {self.tau!r} s and dt {self.dt!r} s must be positive")
        if self.attack is not None and not (0 < self.attack <= self.tau):
            raise ValueError(f"the schedule's attack {self.attack!r} s must be in (0, tau]")
        #: the filter's gains per sample: falling (``dt / tau``) and rising (``dt / attack``)
        self.alpha = min(1.0, self.dt / self.tau)
        self.rise = min(1.0, self.dt / (self.tau if self.attack is None else self.attack))
        self.reset()

    @property
    def blend(self) -> float:
        """The weight of the rough-road setting now, 0..1."""
        return float(min(1.0, max(0.0, (math.sqrt(self.r) - self.travel_lo) / (self.travel_hi - self.travel_lo))))

    def reset(self) -> None:
        """Start at ``travel_lo``: the gentle setting."""
        self.r = self.travel_lo ** 2

    def update(self, travel: float) -> None:
        """One sample of the measured travel deviation [m]."""
        e2 = travel * travel
        self.r += (self.rise if e2 > self.r else self.alpha) * (e2 - self.r)


@dataclass
class ScheduledGain:
    """Two static gains blended on the RMS suspension travel (module docstring)."""

    D_smooth: np.ndarray
    D_rough: np.ndarray
    dt: float
    measurements: tuple[str, ...]
    m0: np.ndarray
    u0: np.ndarray
    travel_lo: float
    travel_hi: float
    tau: float = 1.0
    #: time constant of the estimate's rise [s] (None: ``tau``): shorter, the schedule meets a bump with the
    #: rough-road gain and still relaxes over ``tau``
    attack: float | None = None
    commands: tuple[str, ...] = ("valve_command",)
    lower: float = -1.0
    upper: float = 1.0
    name: str = "scheduled"
    info: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.measurements = tuple(self.measurements)
        self.D_smooth = np.atleast_2d(np.asarray(self.D_smooth, float))
        self.D_rough = np.atleast_2d(np.asarray(self.D_rough, float))
        nm, nu = len(self.measurements), len(self.commands)
        for key in ("D_smooth", "D_rough"):
            if getattr(self, key).shape != (nu, nm):
                raise ValueError(f"ScheduledGain.{key}: shape {getattr(self, key).shape}, expected {(nu, nm)}")
        if SCHEDULE_SIGNAL not in self.measurements:
            raise ValueError(f"ScheduledGain: the schedule reads {SCHEDULE_SIGNAL!r}, which is not measured")
        try:
            self.estimate = RoughnessEstimate(travel_lo=self.travel_lo, travel_hi=self.travel_hi, dt=self.dt,
                                              tau=self.tau, attack=self.attack)
        except ValueError as exc:
            raise ValueError(f"ScheduledGain: {exc}") from None
        self.m0 = np.asarray(self.m0, float).reshape(nm)
        self.u0 = np.asarray(self.u0, float).reshape(nu)
        self._i = self.measurements.index(SCHEDULE_SIGNAL)
        self.reset()

    @property
    def blend(self) -> float:
        """The weight of the rough-road gain now, 0..1."""
        return self.estimate.blend

    def reset(self) -> None:
        self.estimate.reset()
        self.info["blend_mean"] = None
        self._sum, self._n = 0.0, 0

    def step(self, t: float, m) -> np.ndarray:
        dm = np.asarray(m, float) - self.m0
        if not np.isfinite(dm).all():
            return self.u0.copy()
        a = self.blend
        u = self.u0 + ((1.0 - a) * self.D_smooth + a * self.D_rough) @ dm
        self.estimate.update(float(dm[self._i]))
        self._sum += a
        self._n += 1
        self.info["blend_mean"] = self._sum / self._n
        return np.clip(u, self.lower, self.upper)
