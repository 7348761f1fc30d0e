"""A design on every road a car drives: the acceptance grid of ISO 8608 classes x speeds, plus the bump.

A design tuned on one road can meet its limits there only because the hydraulics soften it at that
amplitude: on smoother roads the same gains spend more tyre load.  :class:`RoadGrid` is the set of
roads the acceptance is judged on (by default ISO 8608 classes A-D at 30, 60 and 100 km/h, 20 s each, a
seed per cell, and Alleyne's 5 cm bump); :func:`evaluate_grid` runs a design and the passive car on every
cell (one :func:`~hasctl.studies.evaluate.evaluate` per cell, or one batch of closed loops for an LTI
design) and returns a :class:`GridEvaluation`:

* ``limits`` hold in **every** cell: RMS travel at most 1.0 and RMS dynamic tyre load at most 1.2 x the
  passive car's on the same road (the ``iso-comfort`` criterion's limits), and no travel stop;
* comfort is judged on the mean over the ISO cells of the RMS body-acceleration ratio (``comfort``), and
  reported per cell (``table``); the bump cell's peak body acceleration is reported beside it (the
  ``bump`` criterion's 0.6 x passive).

The passive reference carries the hydraulic car's body mass (:data:`hasctl.studies.evaluate` uses the
passive car of :func:`hasctl.synthesis.designs.passive`, sprung mass plus the cylinder's piston and rod),
so no ratio is flattered by a lighter reference.

Examples
--------
>>> g = RoadGrid(classes=("B", "C"), speeds_kmh=(60,), duration=1.0, bump=False)
>>> [c.label for c in g.cells()]
['B-60', 'C-60']
>>> g.cells()[1].road.info["road_class"], round(g.cells()[1].road.speed * 3.6, 9)
('C', 60.0)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from ..model.parameters import Parameters
from ..model.roads import ISO8608_GD0, Road, bump, iso8608
from ..synthesis.design import Design
from .evaluate import Evaluation, evaluate, passive_run

__all__ = ["RoadGrid", "Cell", "GridEvaluation", "evaluate_grid", "GRID_LIMITS", "DEFAULT_GRID", "SELECTION_GRID"]

#: the limits every cell must meet (ratios to passive): the ``iso-comfort`` criterion's travel and tyre load,
#: which ``ACCEPTANCE["iso-grid"]`` holds in every cell
GRID_LIMITS = {"susp_travel_rms": 1.0, "tyre_load_rms_rel": 1.2}


@dataclass(frozen=True)
class Cell:
    """One road of the grid: ``label`` (``"C-60"``, ``"bump"``), the ``road``, and whether it is ``iso``."""

    label: str
    road: Road = field(repr=False)
    iso: bool = True


@dataclass(frozen=True)
class RoadGrid:
    """The roads of the acceptance (module docstring): ``classes`` x ``speeds_kmh`` ISO 8608 roads of
    ``duration`` s (cell ``i`` drawn with ``seed + i``), and with ``bump`` Alleyne's 5 cm bump at 60 km/h."""

    classes: tuple[str, ...] = ("A", "B", "C", "D")
    speeds_kmh: tuple[float, ...] = (30.0, 60.0, 100.0)
    duration: float = 20.0
    seed: int = 101
    bump: bool = True

    def __post_init__(self):
        object.__setattr__(self, "classes", tuple(self.classes))
        object.__setattr__(self, "speeds_kmh", tuple(float(v) for v in self.speeds_kmh))
        bad = [c for c in self.classes if c not in ISO8608_GD0]
        if bad or not self.classes:
            raise ValueError(f"RoadGrid.classes {self.classes!r}: each one of {', '.join(ISO8608_GD0)}")
        if not self.speeds_kmh or not all(math.isfinite(v) and 0 < v <= 250 for v in self.speeds_kmh):
            raise ValueError(f"RoadGrid.speeds_kmh {self.speeds_kmh!r}: speeds in (0, 250] km/h")
        if not (math.isfinite(self.duration) and 1.0 <= self.duration <= 600.0):
            raise ValueError(f"RoadGrid.duration {self.duration!r} s must be in [1, 600]")

    def _iso(self) -> list[tuple[str, str, float]]:
        return [(f"{c}-{v:g}", c, v) for c in self.classes for v in self.speeds_kmh]

    def iso_labels(self) -> list[str]:
        """The ISO cells' labels, ``"C-60"``, in the order of :meth:`cells` (no road is drawn)."""
        return [label for label, _, _ in self._iso()]

    def cells(self) -> list[Cell]:
        out = [Cell(label, iso8608(c, speed=v / 3.6, duration=self.duration, seed=self.seed + i))
               for i, (label, c, v) in enumerate(self._iso())]
        if self.bump:
            out.append(Cell("bump", bump(0.05, speed=60 / 3.6, duration=2.0), iso=False))
        return out


#: the acceptance grid: classes A-D at 30, 60 and 100 km/h, 20 s each, and the bump
DEFAULT_GRID = RoadGrid()
#: the grid weights are chosen on (``tools/lqr_pareto.py``, ``tools/hinf_ls.py``): the same cells on road
#: seeds of their own (1..12), so a choice is judged on roads it was not made on
SELECTION_GRID = RoadGrid(seed=1)


@dataclass(frozen=True, eq=False)
class GridEvaluation:
    """A design on every cell of a :class:`RoadGrid` (module docstring): ``cells`` maps a cell's label to
    its :class:`~hasctl.studies.evaluate.Evaluation`."""

    design: Design
    grid: RoadGrid
    cells: dict = field(repr=False)
    limits: dict = field(default_factory=lambda: dict(GRID_LIMITS))

    def ratio(self, label: str, metric: str) -> float:
        return float(self.cells[label].ratios.get(metric, math.nan))

    @property
    def iso_labels(self) -> list[str]:
        return self.grid.iso_labels()

    @property
    def comfort(self) -> float:
        """Mean over the ISO cells of the RMS body-acceleration ratio to passive."""
        return float(np.mean([self.ratio(k, "body_acc_rms") for k in self.iso_labels]))

    @property
    def comfort_wk(self) -> float:
        """Mean over the ISO cells of the ISO 2631-1 weighted RMS body-acceleration ratio."""
        return float(np.mean([self.ratio(k, "body_acc_wk_rms") for k in self.iso_labels]))

    @property
    def pump_power(self) -> float:
        """Mean over the ISO cells of the pump's mean shaft power [W] (:mod:`hasctl.model.power`)."""
        return float(np.mean([self.cells[k].metrics["pump_power_mean"] for k in self.iso_labels]))

    def worst(self, metric: str) -> tuple[str, float]:
        """The cell with the largest ``metric`` ratio and that ratio."""
        k = max(self.cells, key=lambda c: self.ratio(c, metric))
        return k, self.ratio(k, metric)

    @property
    def failures(self) -> list[str]:
        """One line per broken limit: ``"A-100: tyre_load_rms_rel 1.233 > 1.2"``, a travel stop, a failed run."""
        out = []
        for label, ev in self.cells.items():
            for m, bound in self.limits.items():
                r = self.ratio(label, m)
                if not (r <= bound):
                    out.append(f"{label}: {m} {r:.3f} > {bound:g}")
            if any(w.startswith("travel stop hit") for w in ev.warnings):
                out.append(f"{label}: travel stop hit")
        return out

    @property
    def passed(self) -> bool:
        return not self.failures

    @property
    def cells_held(self) -> int:
        """How many cells meet the limits (of ``len(cells)``)."""
        failures = self.failures
        return sum(not any(f.startswith(label + ":") for f in failures) for label in self.cells)

    def table(self) -> list[dict]:
        """One row per cell: label, the body acc, weighted body acc, travel and tyre-load ratios, the peak
        body-acceleration ratio, and whether the cell meets the limits."""
        rows, failures = [], self.failures
        for label in self.cells:
            r = self.cells[label].ratios
            rows.append({"cell": label, **{k: float(r.get(k, math.nan)) for k in
                                           ("body_acc_rms", "body_acc_wk_rms", "susp_travel_rms",
                                            "tyre_load_rms_rel", "body_acc_peak")},
                         "meets": not any(f.startswith(label + ":") for f in failures)})
        return rows

    def summary(self) -> dict:
        """Plain values (JSON-ready)."""
        failures = self.failures
        return {"design": self.design.name, "params": self.design.params.name, "comfort": self.comfort,
                "comfort_wk": self.comfort_wk, "pump_power_mean": self.pump_power, "passed": not failures,
                "failures": failures,
                "limits": dict(self.limits), "cells": self.table(),
                "grid": {"classes": list(self.grid.classes), "speeds_kmh": list(self.grid.speeds_kmh),
                         "duration": self.grid.duration, "seed": self.grid.seed, "bump": self.grid.bump}}


@functools.lru_cache(maxsize=16)
def _passive_runs(params: Parameters, grid: RoadGrid) -> dict:
    """The passive car on every cell, made once per car and grid in a process."""
    return {c.label: passive_run(params, c.road) for c in grid.cells()}


def evaluate_grid(design: Design, grid: RoadGrid | None = None, *, params: Parameters | None = None,
                  seed: int = 0) -> GridEvaluation:
    """Run ``design`` and the passive car on every cell of ``grid`` (default :data:`DEFAULT_GRID`).

    ``params``: the car to run on (default the design's own); ``seed``: the sensor noise's.  An LTI
    design's ISO cells run as one batch of closed loops (:func:`hasctl.simulate_many`); other designs
    cell by cell.
    """
    from ..simulation.batch import simulate_many
    from ..synthesis.controllers import LinearController

    if not isinstance(design, Design):
        raise ValueError(f"evaluate_grid needs a hasctl.Design, not {type(design).__name__}")
    grid = DEFAULT_GRID if grid is None else grid
    if not isinstance(grid, RoadGrid):
        raise ValueError(f"grid must be a RoadGrid, not {type(grid).__name__}")
    car = design.params if params is None else params
    pas = _passive_runs(car, grid)
    cells = grid.cells()
    out: dict[str, Evaluation] = {}
    iso = [c for c in cells if c.iso]
    if isinstance(design.controller, LinearController) and design.controller.supervision is None and iso:
        # every cell draws its sensor noise with the same seed, as evaluate does
        runs = simulate_many(design, [c.road for c in iso], params=car, seed=[seed] * len(iso))
        for c, res in zip(iso, runs):
            out[c.label] = Evaluation(design=design, road=c.road, params=car, result=res,
                                      passive_result=pas[c.label])
    for c in cells:
        if c.label not in out:
            out[c.label] = evaluate(design, c.road, params=car, seed=seed, passive=pas[c.label])
    out = {c.label: out[c.label] for c in cells}
    return GridEvaluation(design=design, grid=grid, cells=out)
