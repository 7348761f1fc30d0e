"""The project's acceptance criteria, each defined once: limits on ratios to the passive car.

An :class:`Acceptance` is a set of :class:`Limit` s, each a bound on ``metric / passive`` on a standard
scenario (:data:`hasctl.studies.evaluate.SCENARIOS`).  ``check(evaluation)`` applies every limit to one
evaluation (whatever road it ran on: a user's own ISO road counts); ``check({scenario: evaluation})``
applies each limit to the evaluation on its own scenario; ``run(design)`` evaluates the design on the
criterion's scenarios and checks them.

=================  ==========================================================================  ==========
``iso-comfort``    body acc RMS <= 0.80, travel RMS <= 1.0, tyre load RMS <= 1.2 x passive        iso-c-60
``bump``           peak body acceleration <= 0.6 x passive on Alleyne's 5 cm bump                bump5
``hinf-ls``        body acc RMS <= 0.85, dynamic travel <= 1.0, tyre load <= 1.2 x passive       iso-c-60
``preview``        body acc RMS <= 0.6 x passive (what road preview buys)                       iso-c-60
``iso-grid``       travel RMS <= 1.0 and tyre load RMS <= 1.2 x passive in every cell of the    the grid
                   acceptance grid, body acc RMS <= 0.80 x passive on the grid's mean
=================  ==========================================================================  ==========

``iso-grid`` is judged on a :class:`~hasctl.studies.grid.GridEvaluation` (ISO 8608 classes A-D at 30, 60
and 100 km/h and the bump: :mod:`hasctl.studies.grid`): ``check(grid_evaluation)`` applies the travel
and tyre-load limits in every cell and the body-acceleration limit to the grid comfort, and ``run(design)``
evaluates the design on :data:`~hasctl.studies.grid.DEFAULT_GRID`.

The comfort limits follow the Alleyne & Hedrick benchmark's aims (REFERENCES.md: a body acceleration
clearly below passive without spending more travel or tyre load than the passive car); the bump limit is
their 5 cm, 0.25 s bump.

Examples
--------
>>> ACCEPTANCE["iso-comfort"].limits[0]
Limit(metric='body_acc_rms', bound=0.8, scenario='iso-c-60')
>>> v = ACCEPTANCE["bump"].check_ratios({"body_acc_peak": 0.7})
>>> v.passed, v.failures
(False, ('body_acc_peak 0.700 > 0.6 x passive on bump5',))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

from .evaluate import SCENARIOS, Evaluation, evaluate
from .grid import GRID_LIMITS, GridEvaluation, evaluate_grid

__all__ = ["Limit", "Acceptance", "Verdict", "ACCEPTANCE", "criteria"]


@dataclass(frozen=True)
class Limit:
    """``metric / passive <= bound`` on ``scenario``."""

    metric: str
    bound: float
    scenario: str

    def __post_init__(self):
        if self.scenario not in SCENARIOS:
            raise ValueError(f"limit on {self.metric!r}: unknown scenario {self.scenario!r}")
        if not (math.isfinite(self.bound) and self.bound > 0):
            raise ValueError(f"limit on {self.metric!r}: bound {self.bound!r} must be positive")


@dataclass(frozen=True)
class Verdict:
    """``passed``; ``failures`` one line each; ``values`` the checked ratios (metric -> ratio)."""

    passed: bool
    failures: tuple[str, ...] = ()
    values: tuple[tuple[str, float], ...] = ()

    def __bool__(self) -> bool:
        return self.passed


@dataclass(frozen=True)
class Acceptance:
    """A named acceptance criterion (module docstring)."""

    name: str
    description: str
    limits: tuple[Limit, ...]
    #: judged on the acceptance grid (module docstring) rather than on the limits' scenarios
    on_grid: bool = False

    @property
    def scenarios(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(lim.scenario for lim in self.limits))

    def check_ratios(self, ratios: Mapping[str, float], scenario: str | None = None, *,
                     road: str | None = None) -> Verdict:
        """Check ratios to passive (metric -> ratio) against the limits (those of ``scenario`` if given);
        ``road`` names where the ratios were measured (default: the limit's scenario)."""
        fails, vals = [], []
        for lim in self.limits:
            if scenario is not None and lim.scenario != scenario:
                continue
            r = ratios.get(lim.metric, math.nan)
            vals.append((lim.metric, float(r)))
            if not (r <= lim.bound):            # nan fails
                fails.append(f"{lim.metric} {r:.3f} > {lim.bound:g} x passive on {road or lim.scenario}")
        return Verdict(passed=not fails, failures=tuple(fails), values=tuple(vals))

    def check(self, evaluation) -> Verdict:
        """Check one :class:`Evaluation` against every limit, or a mapping ``{scenario: Evaluation}``
        against each limit on its scenario (missing scenarios fail)."""
        if isinstance(evaluation, GridEvaluation):
            return self._check_grid(evaluation)
        if isinstance(evaluation, Evaluation):
            return self.check_ratios(evaluation.ratios, road=evaluation.scenario or evaluation.road.name)
        if not isinstance(evaluation, Mapping):
            raise ValueError(f"{self.name}: check takes an Evaluation or {{scenario: Evaluation}}, "
                             f"not {type(evaluation).__name__}")
        fails, vals = [], []
        for sc in self.scenarios:
            if sc not in evaluation:
                fails.append(f"no evaluation on {sc}")
                continue
            v = self.check_ratios(evaluation[sc].ratios, scenario=sc)
            fails += v.failures
            vals += v.values
        return Verdict(passed=not fails, failures=tuple(fails), values=tuple(vals))

    def _check_grid(self, g) -> Verdict:
        """Body acceleration on the grid's mean, every other limit in every cell, and no travel stop."""
        fails, vals = [], []
        for lim in self.limits:
            if lim.metric == "body_acc_rms":
                r = g.comfort
                vals.append((lim.metric, r))
                if not r <= lim.bound:
                    fails.append(f"grid comfort (mean body_acc_rms) {r:.3f} > {lim.bound:g} x passive")
                continue
            worst = max(g.cells, key=lambda c: g.ratio(c, lim.metric))
            vals.append((lim.metric, g.ratio(worst, lim.metric)))
            fails += [f"{lim.metric} {g.ratio(c, lim.metric):.3f} > {lim.bound:g} x passive on {c}"
                      for c in g.cells if not g.ratio(c, lim.metric) <= lim.bound]
        fails += [f for f in g.failures if "travel stop" in f]
        return Verdict(passed=not fails, failures=tuple(fails), values=tuple(vals))

    def run(self, design, **kw) -> tuple[Verdict, dict[str, Evaluation]]:
        """Evaluate ``design`` on this criterion's scenarios (or on the acceptance grid) and check them;
        ``(verdict, evaluations)`` (``evaluations``: the grid's cells for a grid criterion)."""
        if self.on_grid:
            g = evaluate_grid(design, **kw)
            return self.check(g), dict(g.cells)
        evs = {sc: evaluate(design, sc, **kw) for sc in self.scenarios}
        return self.check(evs), evs


def _acc(name, description, *limits, on_grid: bool = False) -> Acceptance:
    return Acceptance(name=name, description=description, limits=tuple(Limit(*lim) for lim in limits),
                      on_grid=on_grid)


#: the project's criteria (module docstring)
ACCEPTANCE: dict[str, Acceptance] = {a.name: a for a in (
    _acc("iso-comfort", "ISO 8608 class C at 60 km/h: better comfort, no more travel, at most 20 % more tyre load",
         ("body_acc_rms", 0.80, "iso-c-60"), ("susp_travel_rms", 1.0, "iso-c-60"),
         ("tyre_load_rms_rel", 1.2, "iso-c-60")),
    _acc("bump", "Alleyne's 5 cm bump: peak body acceleration at most 0.6 x passive", ("body_acc_peak", 0.6, "bump5")),
    _acc("hinf-ls", "the loop-shaping target: body acc at most 0.85 x passive, dynamic travel and tyre load held",
         ("body_acc_rms", 0.85, "iso-c-60"), ("susp_travel_dyn", 1.0, "iso-c-60"),
         ("tyre_load_rms_rel", 1.2, "iso-c-60")),
    _acc("preview", "road preview: body acceleration at most 0.6 x passive on class C",
         ("body_acc_rms", 0.6, "iso-c-60")),
    # the limits' scenario is where a single-road check (check(evaluation)) reads them; on the grid they
    # hold in every cell and the body acceleration on the mean
    _acc("iso-grid", "every road: travel and tyre load held in every cell of the acceptance grid, body acc at "
                     "most 0.8 x passive on its mean",
         ("body_acc_rms", 0.80, "iso-c-60"), *((m, b, "iso-c-60") for m, b in GRID_LIMITS.items()), on_grid=True),
)}


def criteria(spec: str) -> list[Acceptance]:
    """``"iso-comfort,bump"`` -> the criteria; ValueError naming an unknown one."""
    out = []
    for name in (s.strip() for s in str(spec).split(",") if s.strip()):
        if name not in ACCEPTANCE:
            raise ValueError(f"unknown acceptance criterion {name!r}; criteria: {', '.join(ACCEPTANCE)}")
        out.append(ACCEPTANCE[name])
    if not out:
        raise ValueError(f"no acceptance criterion given; criteria: {', '.join(ACCEPTANCE)}")
    return out
