"""How the 'upgraded' parameter set was found: python designs/hardware_study.py   (about 3 minutes)

For the thesis hardware, each single change of hasctl.parameters.UPGRADE, pairs, and all of them,
the LQR weights are chosen by the same procedure as the registry's (linear Pareto sweep, screened on
the nonlinear plant: hasctl.synthesis.selection) and the winner is run on ISO 8608 class C at 60 km/h
(60 s, seed 2) and Alleyne's 5 cm bump.  Printed: ratios to passive, valve saturation and the lowest
supply pressure.  Only the full set meets the ISO limits; no set meets the bump's 0.6.
"""

import dataclasses
import itertools
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import HydraulicSuspension, PassiveSuspension  # noqa: E402
from hasctl.closedloop import simulate  # noqa: E402
from hasctl.evaluation import scenario_road  # noqa: E402
from hasctl.parameters import UPGRADE, thesis, upgraded  # noqa: E402
from hasctl.synthesis import bryson_lqr  # noqa: E402
from hasctl.synthesis.selection import select  # noqa: E402
from hasctl.synthesis.tuning import sweep  # noqa: E402

GROUPS = {"valve": ("valve_area_gradient",), "pump": ("pump_displacement",),
          "accumulator": ("accumulator_bulk_modulus", "accumulator_volume")}


def variant(groups):
    base, full = thesis(), upgraded()
    changes = {f: getattr(full, f) for g in groups for f in GROUPS[g]}
    return dataclasses.replace(base, name="+".join(groups) or "thesis", **changes)


def main():
    assert set(f for fs in GROUPS.values() for f in fs) == set(UPGRADE)
    iso, bump = scenario_road("iso-c-60"), scenario_road("bump5")
    for k in range(0, 4):
        for groups in itertools.combinations(GROUPS, k):
            p = variant(groups)
            plant, passive = HydraulicSuspension(p), PassiveSuspension(p)
            sw = sweep(plant, passive)
            c = select(sw, lambda c: bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"]),
                       plant, passive)
            K = bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])
            r, rp = simulate(plant, K, iso), simulate(passive, None, iso)
            b, bp = simulate(plant, K, bump), simulate(passive, None, bump)
            m, mp = r.metrics, rp.metrics
            ok = (m["body_acc_rms"] / mp["body_acc_rms"] <= 0.8 and m["susp_travel_rms"] <= mp["susp_travel_rms"]
                  and m["tyre_load_rms_rel"] <= 1.2 * mp["tyre_load_rms_rel"])
            print(f"{p.name:26s} body acc x{m['body_acc_rms'] / mp['body_acc_rms']:.3f} travel "
                  f"x{m['susp_travel_rms'] / mp['susp_travel_rms']:.3f} tyre x{m['tyre_load_rms_rel'] / mp['tyre_load_rms_rel']:.3f}"
                  f" | saturated {100 * m['spool_saturation_fraction']:4.1f} %, supply min "
                  f"{np.min(r.output('p_supply')) / 1e6:5.2f} MPa | bump peak x{b.metrics['body_acc_peak'] / bp.metrics['body_acc_peak']:.3f}"
                  f" | ISO limits {'met' if ok else 'not met'}", flush=True)


if __name__ == "__main__":
    main()
