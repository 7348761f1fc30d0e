"""Issue 5's acceptance, measured on the nonlinear plant: python designs/acceptance.py

Prints, for the LQR and LQG on the three parameter sets, each criterion (ISO 8608 class C at 60 km/h,
60 s, seed 2: body acceleration <= 0.80 x passive, travel <= passive, tyre load <= 1.2 x passive;
Alleyne's 5 cm bump: peak body acceleration <= 0.6 x passive, no travel stop), why the thesis
hardware fails (valve saturation, supply pressure, relief flow), and the best bump peak of the
ideal-force car's LQR family among its designs that meet the ISO limits.
"""

import json
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import IdealForceSuspension, PassiveSuspension  # noqa: E402
from hasctl.closedloop import simulate  # noqa: E402
from hasctl.evaluation import ACCEPTANCE, evaluate, scenario_road  # noqa: E402
from hasctl.parameters import SETS, named  # noqa: E402
from hasctl.registry import choices  # noqa: E402
from hasctl.synthesis import bryson_lqr  # noqa: E402


def main():
    for design in ("lqr", "lqg"):
        for set_name in SETS:
            runs = {sc: evaluate(design, named(set_name), sc) for sc in ("iso-c-60", "bump5")}
            for sc, metric, bound in ACCEPTANCE:
                ratio = runs[sc]["ratios"][metric]
                print(f"{design:4s} {set_name:17s} {sc:9s} {metric:18s} x{ratio:.3f} (limit {bound}) "
                      f"{'met' if ratio <= bound else 'NOT met'}")
            stops = [w for w in runs["bump5"]["warnings"] if "stop" in w]
            print(f"{design:4s} {set_name:17s} bump5     travel stop        {'hit' if stops else 'not reached'}")
            m = runs["iso-c-60"]["metrics"]
            r = runs["iso-c-60"]["result"]
            print(f"     why: valve saturated {100 * m['spool_saturation_fraction']:.1f} % of the time, supply "
                  f"pressure min {np.min(r.output('p_supply')) / 1e6:.2f} MPa, below 9 MPa "
                  f"{100 * np.mean(r.output('p_supply') < 9e6):.1f} % of the time, mean relief flow "
                  f"{np.mean(r.signals['q_relief']) * 6e4:.1f} L/min of the pump's "
                  f"{named(set_name).pump_flow * 6e4:.0f}")
    # the ideal-force bound on the bump among designs that meet the ISO limits (linear, exact for this car)
    params = named("thesis")
    ideal, passive = IdealForceSuspension(params), PassiveSuspension(params)
    road = scenario_road("bump5")
    peak0 = simulate(passive, None, road).metrics["body_acc_peak"]
    feasible = [c for c in choices()["ideal"]["sweep"]
                if c["ratios"]["susp_travel"] <= 1.0 and c["ratios"]["tyre_force_dyn"] <= 1.2]
    best = min(simulate(ideal, bryson_lqr(ideal, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"]),
                        road).metrics["body_acc_peak"] / peak0 for c in feasible)
    print(f"ideal-force car, the registry's LQR family: least bump peak among its {len(feasible)} ISO-feasible designs "
          f"x{best:.3f} passive.  The hydraulic LQR is not bound by it: it also feeds back the spool and chamber "
          f"pressures, so seen from the mechanical car it is a dynamic controller (designs/bump_bound.py)")
    print(json.dumps({"ideal_iso_bound": choices()["ideal"]["bound"]["ratios"]}))


if __name__ == "__main__":
    main()
