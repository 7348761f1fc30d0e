"""What a fit is worth to a design: a design made on the prior, the fitted and the true set, each on the true car.

:func:`design_check` makes the same design (the catalogue's LQR weights for the prior set) on each of the three
sets and evaluates every one on the *true* car (:func:`hasctl.studies.evaluate.evaluate` with ``params``: the
controller stays the one designed for its set), against the passive true car on the same road.  The
deviation of each is the largest relative difference of its three ratios (body acceleration, travel, tyre
load) from the design made on the true set.

:func:`demonstration` is the report's worked example: a rig on a car whose valve, piston leakage, bulk modulus
and damping are not what the prior says (:data:`DEMO_TRUTH`), recorded with a multisine and doublets at the
LQG's sensor noise, fitted, and checked by :func:`design_check`.
"""

from __future__ import annotations

import dataclasses

from ..model.parameters import Parameters
from ..registry import design as catalogue_design
from ..studies.evaluate import evaluate, scenario_road
from ..studies.robustness import perturbed
from ..synthesis.designs import lqr
from . import experiments
from .fit import Identification, identify

__all__ = ["design_check", "demonstration", "rig", "DEMO_TRUTH", "DEMO_FIT", "CHECK_KEYS"]

#: the ratios a design check compares
CHECK_KEYS = ("body_acc_rms", "susp_travel_rms", "tyre_load_rms_rel")
#: how the demonstration's "true" car differs from the prior: field -> multiplier (the piston leakage x 1.5
#: is its clearance x 1.5^(1/3): the annulus conducts as the clearance cubed)
DEMO_TRUTH = {"valve_area_gradient": 0.8, "piston_clearance": 1.5 ** (1.0 / 3.0), "oil_bulk_modulus": 0.7,
              "damping": 1.2}
#: the fields the demonstration fits
DEMO_FIT = tuple(DEMO_TRUTH)


def rig(prior: Parameters) -> Parameters:
    """The demonstration's "true" car: ``prior`` with :data:`DEMO_TRUTH`'s multipliers, named ``<prior>-rig``."""
    return dataclasses.replace(perturbed(prior, DEMO_TRUTH), name=f"{prior.name}-rig")


def design_check(prior: Parameters, fitted: Parameters, true: Parameters, *, scenario: str = "iso-c-60-short",
                 design: str = "lqr") -> dict:
    """The design made on each set, evaluated on ``true`` (module docstring).

    Returns ``{"design", "road", "keys", "ratios": {label: [3 ratios]}, "deviation": {label: float}, "true"}``
    with labels ``"prior (<name>)"``, ``"fitted (<name>)"`` and ``"true"``.
    """
    if design != "lqr":
        raise ValueError(f"design_check: design {design!r}; the check makes the LQR ('lqr')")
    base = catalogue_design("lqr", prior)
    limits, command_limit = dict(base.details["limits"]), base.details["command_limit"]
    road = scenario_road(scenario)
    ratios = {}
    for label, p in ((f"prior ({prior.name})", prior), (f"fitted ({fitted.name})", fitted), ("true", true)):
        d = lqr(p, limits=limits, command_limit=command_limit, name=f"lqr on {p.name}")
        ev = evaluate(d, road, params=true)
        ratios[label] = [float(ev.ratios[k]) for k in CHECK_KEYS]
    ref = ratios["true"]
    dev = {lab: max(abs(a - b) / abs(b) for a, b in zip(r, ref)) for lab, r in ratios.items()}
    return {"design": design, "road": scenario, "keys": CHECK_KEYS, "ratios": ratios, "deviation": dev, "true": true}


def demonstration(prior: Parameters, *, seed: int = 1, duration: float = 1.0) -> tuple[Identification, dict]:
    """The report's worked example (module docstring): ``(identification, design_check)``."""
    true = rig(prior)
    records = [experiments.synthesize(true, experiments.multisine(duration=duration, amplitude=0.2, seed=seed),
                                      seed=seed, name="multisine"),
               experiments.synthesize(true, experiments.steps(amplitude=0.1, hold=0.1, repeats=3), seed=seed + 1,
                                      name="doublets")]
    ident = identify(records, prior, DEMO_FIT, noise=experiments.SENSOR_NOISE)
    return ident, design_check(prior, ident.params, true)
