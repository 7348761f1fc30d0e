"""The robustness study: a design's controller, fixed, on perturbed cars.

Each case multiplies :class:`~hasctl.parameters.Parameters` fields (:data:`ROBUSTNESS_CASES`); the
controller stays the one designed for the nominal car, and each run is compared with the passive car
*with the same perturbation* (:func:`hasctl.studies.evaluate.evaluate`).  Travel is judged by its
dynamic part (``susp_travel_dyn``, the standard deviation): a controller that holds the nominal ride
height of a heavier car carries a constant offset, which is levelling, not rattle.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..synthesis.design import Design
from .evaluate import evaluate

__all__ = ["ROBUSTNESS_CASES", "robustness", "perturbed"]

#: name -> multipliers of Parameters fields (the controller stays nominal)
ROBUSTNESS_CASES = {"nominal": {}, "sprung mass +30 %": {"sprung_mass": 1.3}, "sprung mass -30 %": {"sprung_mass": 0.7},
                    "bulk modulus / 2": {"oil_bulk_modulus": 0.5}}


def perturbed(params, multipliers: dict):
    """``params`` with each named field multiplied (a ValueError from Parameters names a bad result)."""
    if not multipliers:
        return params
    return dataclasses.replace(params, **{k: getattr(params, k) * m for k, m in multipliers.items()})


def robustness(design: Design, *, scenario: str = "iso-c-60", cases: dict | None = None) -> dict:
    """Per case: ratios to the equally perturbed passive car of RMS body acceleration, dynamic travel and
    relative tyre load, the travel offset [mm], whether the run stayed finite without a travel stop, and
    the warnings."""
    out = {}
    for case, mult in (ROBUSTNESS_CASES if cases is None else cases).items():
        ev = evaluate(design, scenario, params=perturbed(design.params, mult))
        tr, tr0 = ev.result.output("susp_travel"), ev.passive_result.output("susp_travel")
        r = ev.ratios
        out[case] = {"body_acc_rms": r["body_acc_rms"], "susp_travel_dyn": r["susp_travel_dyn"],
                     "tyre_load_rms_rel": r["tyre_load_rms_rel"],
                     "travel_offset_mm": float(1e3 * (np.mean(tr) - np.mean(tr0))),
                     "stable": bool(np.all(np.isfinite(ev.result.x)) and not any("stop" in w for w in ev.warnings)),
                     "warnings": ev.warnings}
    return out
