"""An LQR designed by hand: Bryson limits, the linear loop, the nonlinear car, a report page.

Run: python designs/lqr.py [--quick]      (about a minute; --quick: a 10 s road and no report)
or   hasctl report --designs designs/lqr.py:make_designs,lqr --out reports/my-lqr

Bryson's rule: each output's weight is 1 / (largest acceptable value)^2.  Comfort is the aim, so body
acceleration gets the reference limit of 1 m/s^2; the 30 mm travel and 3 kN of dynamic tyre load say
how much the car may spend on it.  The loop is checked on the linear model (closed-loop poles, spectral
RMS on ISO 8608 class C) and then on the nonlinear plant against the passive car.  The nonlinear car
gives less than the linear loop promises (the valve's orifice law and the supply's droop); the script
prints both and the ``iso-comfort`` verdict.
"""

import sys

import numpy as np

import hasctl
from hasctl.synthesis import closed_loop

LIMITS = {"body_acc": 1.0, "susp_travel": 0.03, "tyre_force_dyn": 3000.0}


def make_designs(params):
    return hasctl.synthesis.lqr(params, limits=LIMITS, name="my-lqr")


def main(quick=False):
    params = hasctl.parameters.upgraded()
    d = make_designs(params)
    plant = d.build_plant()
    CL = closed_loop(plant, d.linear_equivalent)
    passive = hasctl.synthesis.passive(params).build_plant().linearize()
    acc = {k: hasctl.spectral_rms(G, road_class="C", speed=60 / 3.6, outputs=["body_acc"])["body_acc"]
           for k, G in (("lqr", CL), ("passive", passive))}
    print(f"linear loop: largest pole |z| = {np.max(np.abs(CL.poles())):.4f}; body acc RMS on ISO C at 60 km/h "
          f"{acc['lqr']:.3f} m/s^2, passive {acc['passive']:.3f} (x{acc['lqr'] / acc['passive']:.3f})")
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=10.0 if quick else 60.0, seed=2)
    ev = hasctl.evaluate(d, road)
    print("nonlinear, ratios to passive:", {k: round(v, 3) for k, v in ev.ratios.items()}, *ev.warnings)
    verdict = hasctl.ACCEPTANCE["iso-comfort"].check(ev)
    print("iso-comfort:", "passed" if verdict else "failed: " + "; ".join(verdict.failures))
    if not quick:
        print(hasctl.report([d, "lqr"], params=params, out="reports/my-lqr")[0])


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
