"""Evaluate designs against the passive car on standard scenarios (used by designs/, tests, report).

A scenario is a named road; :func:`evaluate` runs a registered design and the passive car on the
same parameters and road and returns both runs' metrics and their ratios.  The design's stated sensor
noise (``controller.info["sensor_noise"]``, e.g. the LQG's) is applied.

Examples
--------
>>> from hasctl.parameters import thesis
>>> r = evaluate("valve-closed", thesis(), "bump5")
>>> r["ratios"]["body_acc_peak"] > 1.0          # a locked cylinder is worse than the passive car
True
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import registry
from .closedloop import simulate
from .parameters import Parameters
from .roads import bump, iso8608, step

__all__ = ["SCENARIOS", "scenario_road", "evaluate", "ACCEPTANCE", "robustness", "ROBUSTNESS_CASES"]

V60 = 60 / 3.6
#: name -> (description, road builder)
SCENARIOS = {
    "iso-c-60": ("ISO 8608 class C at 60 km/h, 60 s, seed 2", lambda: iso8608("C", speed=V60, duration=60.0, seed=2)),
    "iso-c-60-short": ("ISO 8608 class C at 60 km/h, 10 s, seed 7", lambda: iso8608("C", speed=V60, duration=10.0, seed=7)),
    "bump5": ("Alleyne's 5 cm 1 - cos bump (0.25 s) at 60 km/h", lambda: bump(0.05, speed=V60, duration=2.0)),
    "bump8-30": ("8 cm bump over 2 m at 30 km/h", lambda: bump(0.08, speed=30 / 3.6, length=2.0, duration=3.0)),
    "step5": ("the seed's road step, 5 cm at 60 km/h", lambda: step(0.05, speed=V60, duration=2.0)),
}

#: issue 5's acceptance: (scenario, metric, bound on the ratio to passive)
ACCEPTANCE = (("iso-c-60", "body_acc_rms", 0.80), ("iso-c-60", "susp_travel_rms", 1.0),
              ("iso-c-60", "tyre_load_rms_rel", 1.2), ("bump5", "body_acc_peak", 0.6))

RATIO_METRICS = ("body_acc_rms", "body_acc_wk_rms", "body_acc_peak", "susp_travel_rms", "susp_travel_peak",
                 "tyre_load_rms_rel", "tyre_load_peak_rel")


def scenario_road(name: str):
    try:
        return SCENARIOS[name][1]()
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; scenarios: {', '.join(SCENARIOS)}") from None


def evaluate(design: str, params: Parameters, scenario: str, *, dt: float = 1e-3) -> dict:
    """Metrics of ``design`` and of the passive car on ``scenario``, and their ratios."""
    road = scenario_road(scenario)
    plant, ctrl = registry.build(design, params, dt=dt)
    noise = dict(getattr(ctrl, "info", {}).get("sensor_noise", {})) if ctrl is not None else {}
    res = simulate(plant, ctrl, road, noise=noise, name=design)
    pas_plant, _ = registry.build("passive", params, dt=dt)
    pas = simulate(pas_plant, None, road, name="passive")
    ratios = {k: res.metrics[k] / pas.metrics[k] for k in RATIO_METRICS if pas.metrics[k]}
    return {"design": design, "params": params.name, "scenario": scenario, "metrics": res.metrics,
            "passive": pas.metrics, "ratios": ratios, "warnings": res.warnings, "result": res}


#: issue 6's robustness cases: name -> multipliers of Parameters fields (the controller stays nominal)
ROBUSTNESS_CASES = {"nominal": {}, "sprung mass +30 %": {"sprung_mass": 1.3}, "sprung mass -30 %": {"sprung_mass": 0.7},
                    "bulk modulus / 2": {"oil_bulk_modulus": 0.5}}


def robustness(params: Parameters, *, design: str = "hinf-ls", scenario: str = "iso-c-60", dt: float = 1e-3) -> dict:
    """The design built for ``params``, run on perturbed cars (:data:`ROBUSTNESS_CASES`).

    Per case: ratios to the passive car *with the same perturbation* of RMS body acceleration,
    dynamic travel (the standard deviation: a controller that holds the nominal ride height of a
    heavier car carries a constant offset, which is levelling, not rattle) and relative tyre load,
    whether the run stayed finite without a travel stop, and the warnings.

    """
    road = scenario_road(scenario)
    _, ctrl = registry.build(design, params, dt=dt)
    noise = dict(getattr(ctrl, "info", {}).get("sensor_noise", {}))
    out = {}
    for case, mult in ROBUSTNESS_CASES.items():
        p = dataclasses.replace(params, **{k: getattr(params, k) * m for k, m in mult.items()}) if mult else params
        plant = registry.plant(design, p)
        pas = simulate(registry.plant("passive", p), None, road)
        res = simulate(plant, ctrl, road, noise=noise, name=design)
        tr, tr0 = res.output("susp_travel"), pas.output("susp_travel")
        out[case] = {"body_acc_rms": res.metrics["body_acc_rms"] / pas.metrics["body_acc_rms"],
                     "susp_travel_dyn": float(np.std(tr) / np.std(tr0)),
                     "tyre_load_rms_rel": res.metrics["tyre_load_rms_rel"] / pas.metrics["tyre_load_rms_rel"],
                     "travel_offset_mm": float(1e3 * (np.mean(tr) - np.mean(tr0))),
                     "stable": bool(np.all(np.isfinite(res.x)) and not any("stop" in w for w in res.warnings)),
                     "warnings": list(res.warnings)}
    return out
