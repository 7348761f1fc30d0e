"""An LQG with the sensors one can buy: the LQR of ``designs/lqr.py`` and a Kalman filter on an
accelerometer, a travel sensor and two chamber pressure transducers (no spool LVDT; the supply
pressure it also measures is the supply monitor's).

Run: python designs/lqg.py [--quick]     (about a minute; --quick: a 10 s road, no report)
or   hasctl report --designs designs/lqg.py:make_designs,lqg --out reports/my-lqg

The filter is designed for more noise on the accelerometer and the pressures than their data sheets
give (:data:`FILTER`: they also see oil-column and line dynamics the design model leaves out); the
simulation adds the sensors' real noise (:data:`SENSORS`).  The script prints the estimator's and the
linear loop's slowest poles, then runs the car, with that noise, against passive.  The estimate costs
tyre load: like the catalogue's ``lqg`` this one beats passive on body acceleration but fails the
iso-comfort tyre-load limit (the script prints both).
"""

import sys

import numpy as np

import hasctl
from hasctl.synthesis import closed_loop

LIMITS = {"body_acc": 1.0, "susp_travel": 0.03, "tyre_force_dyn": 3000.0}
SENSORS = {"body_acc": 0.05, "susp_travel": 2e-4, "p_a": 2e4, "p_b": 2e4}        # noise std per sample, SI
FILTER = {"body_acc": 1.0, "susp_travel": 2e-4, "p_a": 2e5, "p_b": 2e5}


def make_designs(params):
    d = hasctl.synthesis.lqg(params, limits=LIMITS, sensors=FILTER, name="my-lqg")
    return d.with_(sensor_noise=SENSORS)


def main(quick=False):
    params = hasctl.parameters.upgraded()
    d = make_designs(params)
    est = np.abs(d.controller.info["estimator_poles"]).max()
    loop = np.abs(closed_loop(d.build_plant(), d.linear_equivalent).poles()).max()
    print(f"measures {', '.join(d.controller.measurements)}; slowest estimator pole |z| {est:.4f}, "
          f"linear loop {loop:.4f}")
    ev = hasctl.evaluate(d, hasctl.roads.iso8608("C", speed=60 / 3.6, duration=10.0 if quick else 60.0, seed=2))
    print("ratios to passive:", {k: round(v, 3) for k, v in ev.ratios.items()}, *ev.warnings)
    print("iso-comfort:", hasctl.ACCEPTANCE["iso-comfort"].check(ev).failures or "passed")
    if not quick:
        print(hasctl.report([d, "lqg"], params=params, out="reports/my-lqg", faults=False)[0])


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
