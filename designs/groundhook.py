"""A controller class of one's own: a skyhook-groundhook blend through the valve, taken through
evaluate, a report page and a small parameter sweep.

Run: python designs/groundhook.py [--quick]   (about 2 minutes; --quick: a 10 s road, no report, no sweep)
or   hasctl report --designs designs/groundhook.py:make_designs,skyhook --out reports/groundhook

The desired actuator force ``F = -c_sky v_body + c_ground v_wheel`` damps the body to the sky and the
wheel to the ground (``v_wheel = body_vel - susp_vel``); the valve tracks it as the catalogue's skyhook
does: flow feed-forward ``k_v susp_vel`` plus a force loop ``k_f (F - actuator_force)``.  Groundhook buys
road holding, not comfort: the script prints the ratios to passive and the ``iso-comfort`` verdict
(it fails on body acceleration); on a sharp bump the force loop through the valve is too slow.
"""

import sys
from dataclasses import dataclass

import numpy as np

import hasctl
from hasctl.synthesis.sky import flow_gain


@dataclass
class Groundhook:
    k_v: float                       # valve command per m/s of suspension velocity (flow feed-forward)
    c_sky: float = 1000.0            # N s/m
    c_ground: float = 1500.0         # N s/m
    k_f: float = 1e-4                # valve command per N of force error
    dt: float = 1e-3
    name: str = "groundhook"
    measurements: tuple = ("body_vel", "susp_vel", "actuator_force")
    commands: tuple = ("valve_command",)

    def reset(self):
        pass

    def step(self, t, m):
        v_body, v_susp, force = m
        target = -self.c_sky * v_body + self.c_ground * (v_body - v_susp)
        return np.array([np.clip(self.k_v * v_susp + self.k_f * (target - force), -1.0, 1.0)])


def make_designs(params):
    k_v = params.piston_area / flow_gain(hasctl.HydraulicSuspension(params))
    return hasctl.Design.custom("groundhook", Groundhook(k_v), params=params,
                                summary="skyhook-groundhook blend through the valve (a script's own class)")


def main(quick=False):
    params = hasctl.parameters.upgraded()
    gh = make_designs(params)
    ev = hasctl.evaluate(gh, hasctl.roads.iso8608("C", speed=60 / 3.6, duration=10.0 if quick else 60.0, seed=2))
    print("ratios to passive:", {k: round(v, 3) for k, v in ev.ratios.items()}, *ev.warnings)
    print("iso-comfort:", hasctl.ACCEPTANCE["iso-comfort"].check(ev).failures or "passed")
    if not quick:
        print(hasctl.report([gh, "skyhook"], params=params, out="reports/groundhook", faults=False)[0])
        res = hasctl.sweep([gh], vary={"sprung_mass": (0.8, 1.2)}, samples=4, duration=2.0,
                           out="reports/groundhook/sweep")
        print(res["report"], res["summary"])


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
