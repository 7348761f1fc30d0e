"""Issue 9's faults on the shipped designs: python designs/fault_study.py

Upgraded parameter set, ISO 8608 class C at 60 km/h, 8 s, seed 3; the fault at 2 s.  For each design
and fault: when the supply monitor tripped, the whole-run body-acceleration and travel RMS against the
healthy run of the same design (degradation), and over the last 3 s the body acceleration and travel
against the passive car on the same road (after a supply fault the car should ride on its spring and
damper: ratios near 1), and the warnings the user sees.
"""

import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import registry  # noqa: E402
from hasctl.closedloop import simulate  # noqa: E402
from hasctl.parameters import named  # noqa: E402
from hasctl.roads import iso8608  # noqa: E402

FAULTS = ("pump-loss@2", "supply-leak@2", "valve-stuck@2", "sensor-dropout@2")
DESIGNS = ("lqr", "lqg", "skyhook", "mpc")


def _rms(x):
    return float(np.sqrt(np.mean(x ** 2)))


def main():
    params = named("upgraded")
    road = iso8608("C", speed=60 / 3.6, duration=8.0, seed=3)
    last = road.t >= 5.0
    pas_plant, _ = registry.build("passive", params)
    pas = simulate(pas_plant, None, road)
    print(f"{'design':8s} {'fault':17s} {'trip [s]':>8s} {'acc/healthy':>11s} {'trav/healthy':>12s} "
          f"{'acc/passive (last 3 s)':>22s} {'trav/passive':>12s}  first warnings")
    for d in DESIGNS:
        plant, ctrl = registry.build(d, params)
        noise = ctrl.info.get("sensor_noise")
        healthy = simulate(plant, ctrl, road, noise=noise)
        for f in FAULTS:
            r = simulate(plant, ctrl, road, fault=f, noise=noise)
            trip = r.info.get("supply_monitor_tripped_at")
            acc = r.metrics["body_acc_rms"] / healthy.metrics["body_acc_rms"]
            trav = r.metrics["susp_travel_rms"] / healthy.metrics["susp_travel_rms"]
            acc_p = _rms(r.output("body_acc")[last]) / _rms(pas.output("body_acc")[last])
            trav_p = _rms(r.output("susp_travel")[last]) / _rms(pas.output("susp_travel")[last])
            trip_txt = f"{trip:.3f}" if trip is not None else "-"
            print(f"{d:8s} {str(r.info['fault']):17s} {trip_txt:>8s} {acc:11.3f} {trav:12.3f} {acc_p:22.3f} "
                  f"{trav_p:12.3f}  {'; '.join(w[:60] for w in r.warnings[1:3])}", flush=True)


if __name__ == "__main__":
    main()
