"""The acceptance criteria, measured on the nonlinear plant: python tools/acceptance.py  (about 30 s)

Prints, for the catalogue's LQR and LQG on the three named parameter sets, each limit of
``ACCEPTANCE["iso-comfort"]`` (ISO 8608 class C at 60 km/h, 60 s, seed 2: body acceleration <= 0.80 x
passive, travel <= passive, tyre load <= 1.2 x passive) and ``ACCEPTANCE["bump"]`` (Alleyne's 5 cm
bump: peak body acceleration <= 0.6 x passive) and whether the bump reached a travel stop; why the
thesis hardware fails (valve saturation, supply pressure, relief flow); and the best bump peak of the
ideal-force car's LQR family among its designs that meet the ISO travel and tyre-load limits.
"""

import json
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl import ACCEPTANCE, evaluate, registry  # noqa: E402
from hasctl.model.parameters import SETS, named  # noqa: E402

CRITERIA = ("iso-comfort", "bump")


def main():
    scenarios = tuple(dict.fromkeys(sc for c in CRITERIA for sc in ACCEPTANCE[c].scenarios))
    for name in ("lqr", "lqg"):
        for set_name in SETS:
            d = registry.design(name, named(set_name))
            evs = {sc: evaluate(d, sc) for sc in scenarios}
            for c in CRITERIA:
                for lim in ACCEPTANCE[c].limits:
                    ratio = evs[lim.scenario].ratios[lim.metric]
                    print(f"{name:4s} {set_name:17s} {lim.scenario:9s} {lim.metric:18s} x{ratio:.3f} (limit "
                          f"{lim.bound}) {'met' if ratio <= lim.bound else 'NOT met'}")
                print(f"{name:4s} {set_name:17s} {c}: {'PASSED' if ACCEPTANCE[c].check(evs) else 'FAILED'}")
            stops = [w for w in evs["bump5"].warnings if "stop" in w]
            print(f"{name:4s} {set_name:17s} bump5     travel stop        {'hit' if stops else 'not reached'}")
            m, r = evs["iso-c-60"].metrics, evs["iso-c-60"].result
            print(f"     why: valve saturated {100 * m['spool_saturation_fraction']:.1f} % of the time, supply "
                  f"pressure min {np.min(r.output('p_supply')) / 1e6:.2f} MPa, below 9 MPa "
                  f"{100 * np.mean(r.output('p_supply') < 9e6):.1f} % of the time, mean relief flow "
                  f"{np.mean(r.signals['q_relief']) * 6e4:.1f} L/min of the pump's "
                  f"{named(set_name).pump_flow * 6e4:.0f}", flush=True)
    # the ideal-force bound on the bump among designs that meet the ISO limits (linear, exact for this car)
    params = named("thesis")
    feasible = [c for c in registry.choices()["ideal"]["sweep"]
                if c["ratios"]["susp_travel"] <= 1.0 and c["ratios"]["tyre_force_dyn"] <= 1.2]
    best = min(evaluate(hasctl.synthesis.ideal_lqr(params, limits=c["limits"], command_limit=c["command_limit"]),
                        "bump5").ratios["body_acc_peak"] for c in feasible)
    print(f"ideal-force car, the catalogue's LQR family: least bump peak among its {len(feasible)} ISO-feasible "
          f"designs x{best:.3f} passive.  The hydraulic LQR is not bound by it: it also feeds back the spool and "
          f"chamber pressures, so seen from the mechanical car it is a dynamic controller (tools/bump_bound.py)")
    print(json.dumps({"ideal_iso_bound": registry.choices()["ideal"]["bound"]["ratios"]}))


if __name__ == "__main__":
    main()
