"""How the 'upgraded' parameter set was found: python tools/hardware_study.py [--quick]   (about 5 minutes)

For the thesis hardware, each single change of hasctl.parameters.UPGRADE, pairs, and all of them, the
LQR weights are chosen by the catalogue's procedure (linear Pareto sweep, screened on the nonlinear
plant: :func:`hasctl.studies.selection.select`) and the winner, a :func:`hasctl.synthesis.lqr` design, is
evaluated on ISO 8608 class C at 60 km/h (60 s, seed 2) and Alleyne's 5 cm bump and checked against
``ACCEPTANCE["iso-comfort"]``.  Printed: ratios to passive, valve saturation and the lowest supply
pressure.  Only the full set meets the ISO limits; no set meets the bump's 0.6.  The designs leave the
supply monitor out (as the selection does), so a collapsing supply shows in the ratios rather than as a
tripped monitor.  ``--quick``: the thesis car only, 4 candidates screened.
"""

import argparse
import dataclasses
import itertools
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl import ACCEPTANCE, HydraulicSuspension, PassiveSuspension, evaluate  # noqa: E402
from hasctl.model.parameters import UPGRADE, thesis, upgraded  # noqa: E402
from hasctl.studies.selection import select  # noqa: E402
from hasctl.synthesis import bryson_lqr  # noqa: E402
from hasctl.synthesis.tuning import sweep  # noqa: E402

GROUPS = {"valve": ("valve_area_gradient",), "pump": ("pump_displacement",),
          "accumulator": ("accumulator_bulk_modulus", "accumulator_volume")}


def variant(groups):
    base, full = thesis(), upgraded()
    changes = {f: getattr(full, f) for g in groups for f in GROUPS[g]}
    return dataclasses.replace(base, name="+".join(groups) or "thesis", **changes)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    assert set(f for fs in GROUPS.values() for f in fs) == set(UPGRADE)
    combos = [g for k in range(4) for g in itertools.combinations(GROUPS, k)]
    for groups in combos[:1] if a.quick else combos:
        p = variant(groups)
        plant, passive = HydraulicSuspension(p), PassiveSuspension(p)
        c = select(sweep(plant, passive), lambda c: bryson_lqr(plant, dt=1e-3, limits=c["limits"],
                                                               command_limit=c["command_limit"]),
                   plant, passive, screen=4 if a.quick else 40)
        d = hasctl.synthesis.lqr(p, limits=c["limits"], command_limit=c["command_limit"], monitor=False)
        iso, bump = evaluate(d, "iso-c-60"), evaluate(d, "bump5")
        r, m = iso.ratios, iso.metrics
        print(f"{p.name:26s} body acc x{r['body_acc_rms']:.3f} travel x{r['susp_travel_rms']:.3f} tyre "
              f"x{r['tyre_load_rms_rel']:.3f} | saturated {100 * m['spool_saturation_fraction']:4.1f} %, supply min "
              f"{np.min(iso.result.output('p_supply')) / 1e6:5.2f} MPa | bump peak x{bump.ratios['body_acc_peak']:.3f}"
              f" | ISO limits {'met' if ACCEPTANCE['iso-comfort'].check(iso) else 'not met'}", flush=True)


if __name__ == "__main__":
    main()
