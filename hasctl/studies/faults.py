"""The fault study: each design on the same road, healthy and with each fault of :mod:`hasctl.model.faults`.

Every run is an :func:`~hasctl.studies.evaluate.evaluate` on the same ISO 8608 class C road at 60 km/h;
a row has the supervisor's trip (time, latency after the fault, cause), the whole-run body acceleration
and travel against the healthy run (the degradation) and against the passive car on the same road (the
target: :data:`TARGET_ACC_VS_PASSIVE`, no travel stop), and over the last ``tail`` seconds the same
against the passive car (near 1 once the fail-safe valve has floated the cylinder).
"""

from __future__ import annotations

import numpy as np

from ..model.faults import SENSOR_FAULTS, parse_fault
from ..model.roads import iso8608
from ..simulation.closedloop import noisy_sensor_target
from .evaluate import evaluate, passive_run

__all__ = ["STUDY_FAULTS", "TARGET_ACC_VS_PASSIVE", "fault_study"]

#: every design under every fault: at most this RMS body acceleration against the passive car over the run
TARGET_ACC_VS_PASSIVE = 1.2

#: the faults of the fault study and the report's fault page
STUDY_FAULTS = ("pump-loss@2", "supply-leak@2", "valve-stuck@2", "seal-leak@2", "slow-spool@2", "gas-loss@2",
                "sensor-dropout@2", "noisy-sensor@2")


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def fault_study(designs, *, faults=STUDY_FAULTS, duration: float = 8.0, seed: int = 3, tail: float = 3.0) -> dict:
    """Each :class:`~hasctl.Design` healthy and with each fault; ``{"rows", "runs", "passive", "road", "tail"}``,
    ``runs`` keyed ``(design name, fault or "healthy")``."""
    designs = list(designs)
    if not designs:
        raise ValueError("fault_study needs at least one design")
    road = iso8608("C", speed=60 / 3.6, duration=duration, seed=seed)
    last = road.t >= duration - tail
    rows, runs, passives = [], {}, {}
    for d in designs:
        if d.params not in passives:
            passives[d.params] = passive_run(d.params, road)
        pas = passives[d.params]
        healthy = evaluate(d, road, passive=pas).result
        runs[(d.name, "healthy")] = healthy
        for f in faults:
            kind = parse_fault(f).kind
            if kind in SENSOR_FAULTS and not tuple(d.controller.measurements):
                continue                     # a design that measures nothing has no sensor to lose
            if kind == "noisy-sensor" and noisy_sensor_target(d.build_plant(), tuple(d.controller.measurements)) is None:
                continue                     # nor one with an operating value to be noisy about
            r = evaluate(d, road, fault=f, passive=pas).result
            runs[(d.name, f)] = r
            trip = r.info.get("tripped_at")
            stop = any(w.startswith("travel stop hit") for w in r.warnings)
            acc_pas = r.metrics["body_acc_rms"] / pas.metrics["body_acc_rms"]
            rows.append({
                "design": d.name, "fault": r.info["fault"], "tripped_at": trip,
                "trip_latency": trip - r.info["fault_time"] if trip is not None else None,
                "trip_cause": r.info.get("trip_cause"), "trip_signal": r.info.get("trip_signal"),
                "acc_vs_passive": acc_pas, "travel_stop": stop,
                "meets_target": bool(acc_pas <= TARGET_ACC_VS_PASSIVE and not stop),
                "acc_vs_healthy": r.metrics["body_acc_rms"] / healthy.metrics["body_acc_rms"],
                "travel_vs_healthy": r.metrics["susp_travel_rms"] / healthy.metrics["susp_travel_rms"],
                "acc_vs_passive_tail": _rms(r.output("body_acc")[last]) / _rms(pas.output("body_acc")[last]),
                "travel_vs_passive_tail": _rms(r.output("susp_travel")[last]) / _rms(pas.output("susp_travel")[last]),
                "warnings": list(r.warnings[1:])})
    return {"rows": rows, "runs": runs, "passive": passives[designs[0].params], "road": road, "tail": tail}
