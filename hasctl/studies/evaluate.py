"""Where a design meets a road and the passive car: :func:`evaluate`, the one place ratios are formed.

``evaluate(design, road)`` runs the design's controller on its plant (or on a perturbed car, ``params=``)
over the road, with the design's sensor noise, and the passive car with the same parameters on the same
road; the :class:`Evaluation` holds both runs' metrics and their ratios.  The report, sweeps, the fault
study, weight selection, the robustness study and the acceptance criteria all call it.

A road is a :class:`~hasctl.roads.Road` or the name of a standard scenario (:data:`SCENARIOS`).

Examples
--------
>>> import hasctl
>>> ev = evaluate(hasctl.registry.design("valve-closed", hasctl.parameters.thesis()), "bump5")
>>> ev.ratios["body_acc_peak"] > 1.0          # a locked cylinder is worse than the passive car
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from ..model.parameters import Parameters, VehicleParameters
from ..model.roads import Road, VehicleRoad, both_tracks, bump, iso8608, step, two_track
from ..simulation.metrics import VEHICLE_METRICS
from ..simulation.closedloop import simulate
from ..simulation.result import SimulationResult
from ..synthesis.design import Design
from ..synthesis.designs import passive as _passive

__all__ = ["Scenario", "SCENARIOS", "scenario_road", "vehicle_road", "Evaluation", "evaluate", "ratios", "passive_run",
           "RATIO_METRICS"]

V60 = 60 / 3.6


@dataclass(frozen=True)
class Scenario:
    """A named standard road."""

    name: str
    description: str
    build: Callable[[], Road] = field(repr=False)

    def road(self) -> Road:
        return self.build()


#: the standard roads of the acceptance criteria, the report and the tests
SCENARIOS: dict[str, Scenario] = {s.name: s for s in (
    Scenario("iso-c-60", "ISO 8608 class C at 60 km/h, 60 s, seed 2",
             lambda: iso8608("C", speed=V60, duration=60.0, seed=2)),
    Scenario("iso-c-60-short", "ISO 8608 class C at 60 km/h, 10 s, seed 7",
             lambda: iso8608("C", speed=V60, duration=10.0, seed=7)),
    Scenario("bump5", "Alleyne's 5 cm 1 - cos bump (0.25 s) at 60 km/h",
             lambda: bump(0.05, speed=V60, duration=2.0)),
    Scenario("bump8-30", "8 cm bump over 2 m at 30 km/h",
             lambda: bump(0.08, speed=30 / 3.6, length=2.0, duration=3.0)),
    Scenario("bump15-30", "15 cm bump over 1 m at 30 km/h",
             lambda: bump(0.15, speed=30 / 3.6, length=1.0, duration=3.0)),
    Scenario("step5", "the seed's road step, 5 cm at 60 km/h", lambda: step(0.05, speed=V60, duration=2.0)),
)}

#: the metrics whose ratio to the passive car an Evaluation carries
RATIO_METRICS = ("body_acc_rms", "body_acc_wk_rms", "body_acc_peak", "susp_travel_rms", "susp_travel_dyn",
                 "susp_travel_peak", "tyre_load_rms_rel", "tyre_load_peak_rel", *VEHICLE_METRICS)


def scenario_road(name: str, *, vehicle: VehicleParameters | None = None) -> Road | VehicleRoad:
    """The road of the standard scenario ``name``; with ``vehicle``, under the full vehicle's four wheels
    (:func:`vehicle_road`)."""
    try:
        road = SCENARIOS[name].road()
    except (KeyError, TypeError):
        raise ValueError(f"unknown scenario {name!r}; scenarios: {', '.join(SCENARIOS)}") from None
    return road if vehicle is None else vehicle_road(road, vehicle)


def vehicle_road(road: Road, vehicle: VehicleParameters) -> VehicleRoad:
    """A quarter-car road under the full vehicle: an ISO 8608 road becomes its two-track road (the left track
    the same profile, the right with the isotropic coherence: :func:`hasctl.roads.two_track`), any other the
    same profile under both tracks; the rear wheels follow the front by the wheelbase."""
    if "road_class" in road.info and "seed" in road.info:
        return two_track(road.info["road_class"], speed=road.speed, duration=road.duration, seed=road.info["seed"],
                         dt=road.dt, track=vehicle.track_front, wheelbase=vehicle.wheelbase)
    return both_tracks(road, wheelbase=vehicle.wheelbase)


#: the full vehicle's per-corner ratios whose worst is the car's (:func:`ratios`)
_CORNER_RATIOS = ("susp_travel_rms", "susp_travel_peak", "tyre_load_rms_rel")


def ratios(metrics: Mapping[str, float], passive: Mapping[str, float], keys=RATIO_METRICS) -> dict[str, float]:
    """``metrics[k] / passive[k]`` for each ratio metric both have (nan where the passive value is 0).

    On the full vehicle the car's travel and tyre-load ratios (``susp_travel_rms``, ``susp_travel_peak``,
    ``tyre_load_rms_rel``) are the worst corner's ratio, each corner against the passive car's same corner: the
    limits hold per corner."""
    out = {}
    for k in keys:
        if k in metrics and k in passive:
            v, p = metrics[k], passive[k]
            out[k] = float(v) / float(p) if p and math.isfinite(p) else math.nan
    for k in _CORNER_RATIOS:
        per = [out[f"{k}_{c}"] for c in ("fl", "fr", "rl", "rr") if f"{k}_{c}" in out]
        if k in out and len(per) == 4:
            out[k] = float(np.max(per))                 # nan when any corner's ratio is
    return out


@dataclass(frozen=True, eq=False)
class Evaluation:
    """A design on a road against the passive car on the same car and road.

    ``metrics`` and ``passive`` are the runs' metrics (:func:`hasctl.metrics.time_metrics`), ``ratios``
    their quotients (:data:`RATIO_METRICS`), ``warnings`` the design run's; ``result`` and
    ``passive_result`` the runs themselves; ``scenario`` the standard scenario's name if it was one.
    """

    design: Design
    road: Road | VehicleRoad
    params: Parameters | VehicleParameters
    result: SimulationResult
    passive_result: SimulationResult
    scenario: str | None = None

    @property
    def metrics(self) -> dict:
        return self.result.metrics

    @property
    def passive(self) -> dict:
        return self.passive_result.metrics

    @property
    def ratios(self) -> dict[str, float]:
        return ratios(self.result.metrics, self.passive_result.metrics)

    @property
    def warnings(self) -> list[str]:
        return list(self.result.warnings)

    def summary(self) -> dict:
        """Plain values (JSON-ready): design, car, road, metrics, passive, ratios, warnings."""
        return {"design": self.design.name, "params": self.params.name, "road": self.road.name,
                "scenario": self.scenario, "metrics": dict(self.metrics), "passive": dict(self.passive),
                "ratios": self.ratios, "warnings": self.warnings}


def passive_run(params: Parameters | VehicleParameters, road: Road | VehicleRoad) -> SimulationResult:
    """The passive car with ``params`` on ``road`` (the passive full vehicle for VehicleParameters)."""
    if isinstance(params, VehicleParameters):
        from ..synthesis.vehicle import vehicle_passive

        return simulate(vehicle_passive(params).build_plant(), None, road, name="passive")
    return simulate(_passive(params).build_plant(), None, road, name="passive")


def evaluate(design: Design, road, *, params: Parameters | None = None, fault=None, noise: dict | None = None,
             seed: int = 0, engine: str = "auto", passive: SimulationResult | None = None,
             name: str | None = None) -> Evaluation:
    """Run ``design`` and the passive car on ``road``; return an :class:`Evaluation`.

    Parameters
    ----------
    design : Design
    road : Road or str
        A road, or the name of a standard scenario (:data:`SCENARIOS`).
    params : Parameters, optional
        The car to run on (default: the design's own); the controller stays the one designed for the
        design's car, so a perturbed ``params`` asks how a fixed controller copes with another car.
    fault : str or Fault, optional
        A fault from its time on (:mod:`hasctl.model.faults`).
    noise : dict, optional
        Measurement noise per signal (default: the design's ``sensor_noise``).
    seed : int
        Seed of the noise.
    engine : str
        Simulation engine (:func:`hasctl.simulate`).
    passive : SimulationResult, optional
        The passive car's run on the same car and road, when the caller already has it.
    """
    if not isinstance(design, Design):
        raise ValueError(f"evaluate needs a hasctl.Design (e.g. hasctl.registry.design('lqr', params)), "
                         f"not {type(design).__name__}")
    scenario = None
    car = design.params if params is None else params
    if isinstance(road, str):
        scenario, road = road, scenario_road(road, vehicle=car if design.vehicle else None)
    kind = VehicleRoad if design.vehicle else Road
    if not isinstance(road, kind):
        raise ValueError(f"road must be a hasctl.roads.{kind.__name__} or a scenario name ({', '.join(SCENARIOS)}) "
                         f"for the design {design.name!r}, not {type(road).__name__}"
                         + (" (hasctl.studies.evaluate.vehicle_road puts a quarter-car road under the full vehicle)"
                            if design.vehicle else ""))
    params_kind = VehicleParameters if design.vehicle else Parameters
    if not isinstance(car, params_kind):
        raise ValueError(f"params must be hasctl.parameters.{params_kind.__name__} for the design {design.name!r}, "
                         f"not {type(car).__name__}")
    plant = design.build_plant(car)
    res = simulate(plant, design.controller, road, noise=design.sensor_noise if noise is None else noise,
                   seed=seed, engine=engine, fault=fault, name=name or design.name)
    pas = passive_run(car, road) if passive is None else passive
    return Evaluation(design=design, road=road, params=car, result=res, passive_result=pas, scenario=scenario)
