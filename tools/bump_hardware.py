"""The smallest hardware change that meets the bump criterion too: python tools/bump_hardware.py [--quick]

``ACCEPTANCE["iso-comfort"]`` asks for ISO 8608 class C at 60 km/h (RMS body acceleration <= 0.8,
travel <= 1.0, tyre load <= 1.2 x passive) and ``ACCEPTANCE["bump"]`` for a peak body acceleration on
Alleyne's 5 cm bump of at most 0.6 x passive.  The ``upgraded`` set meets the ISO limits only (bump
0.744).  First this script shows why (:func:`mechanism`): the same LQR's bump ratio grows with the bump's
height (0.491 at 1 %), and it does not change when the supply pressure is kept as a design state,
because at the valve's null the linear model has no supply sensitivity: the supply's droop during the
bump's flow peak is a large-signal effect.  Then it grows the accumulator (and the pump) from
``upgraded`` and, for each variant, chooses the LQR weights on class C with the bump as a fourth limit
(:func:`hasctl.studies.selection.select`; the catalogue keeps that choice as ``lqr-class-c``, its ``lqr``
being chosen on the acceptance grid), and evaluates the winner on
the acceptance roads (ISO class C 60 s seed 2, which is not the screening road, and the bump).  Printed:
the ratios, the lowest supply pressure, whether a travel stop was hit and whether both criteria are met.
The smallest accumulator that meets them, 16 L, is ``hasctl.parameters.large_accumulator()``.

Takes about 5 minutes on two cores (one variant per process).  ``--quick``: the mechanism at 1 % only
and the first variant with 4 candidates screened.
"""

import argparse
import dataclasses
import multiprocessing
import sys
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

import hasctl  # noqa: E402
from hasctl import ACCEPTANCE, Design, HydraulicSuspension, PassiveSuspension, evaluate, registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.studies.evaluate import scenario_road  # noqa: E402
from hasctl.studies.selection import select  # noqa: E402
from hasctl.synthesis import bryson_lqr  # noqa: E402
from hasctl.synthesis.tuning import sweep  # noqa: E402

#: (accumulator gas volume [L], pump displacement x upgraded)
VARIANTS = ((1.0, 1.0), (2.0, 1.0), (4.0, 1.0), (6.0, 1.0), (8.0, 1.0), (10.0, 1.0), (12.0, 1.0), (16.0, 1.0),
            (2.0, 1.5), (4.0, 2.0), (8.0, 2.0))
(BUMP,) = ACCEPTANCE["bump"].limits


def variant(acc_litres: float, pump: float):
    base = upgraded()
    return dataclasses.replace(base, name=f"acc {acc_litres:g} L, pump x{pump:g}",
                               accumulator_volume=acc_litres * 1e-3, pump_displacement=base.pump_displacement * pump)


def study(v, *, screen: int = 60) -> str:
    p = variant(*v)
    plant, passive = HydraulicSuspension(p), PassiveSuspension(p)
    c = select(sweep(plant, passive), lambda c: bryson_lqr(plant, dt=1e-3, limits=c["limits"],
                                                           command_limit=c["command_limit"]),
               plant, passive, screen=screen, peak_road=scenario_road(BUMP.scenario), peak_limit=BUMP.bound)
    d = hasctl.synthesis.lqr(p, limits=c["limits"], command_limit=c["command_limit"], monitor=False)
    iso, bump = evaluate(d, "iso-c-60"), evaluate(d, BUMP.scenario)
    r = iso.ratios
    ok = ACCEPTANCE["iso-comfort"].check(iso).passed and ACCEPTANCE["bump"].check(bump).passed
    return (f"{p.name:22s} | weights {c['limits']} u {c['command_limit']} | ISO acc x{r['body_acc_rms']:.3f} travel "
            f"x{r['susp_travel_rms']:.3f} tyre x{r['tyre_load_rms_rel']:.3f} | bump peak "
            f"x{bump.ratios['body_acc_peak']:.3f} | supply min ISO {np.min(iso.result.output('p_supply')) / 1e6:5.2f} "
            f"MPa, bump {np.min(bump.result.output('p_supply')) / 1e6:5.2f} MPa"
            f" | stops {'yes' if any('stop' in w for w in bump.warnings + iso.warnings) else 'no'}"
            f" | both criteria {'met' if ok else 'not met'}")


def mechanism(heights=(0.01, 0.3, 1.0)) -> None:
    """Why the bump costs the LQR on the 1 L car: its peak ratio against the bump's height, and the same
    with the supply pressure kept as a design state (not residualised)."""
    from hasctl.linear.reduction import FAST_HYDRAULIC_STATES

    p = upgraded()
    w = registry.design("lqr", p).details
    plant, bump = HydraulicSuspension(p), scenario_road("bump5")
    for kept in (False, True):
        fast = tuple(s for s in FAST_HYDRAULIC_STATES if not (kept and s == "p_supply"))
        K = bryson_lqr(plant, dt=1e-3, limits=w["limits"], command_limit=w["command_limit"], fast_states=fast)
        d = Design.custom("lqr" + (", supply kept" if kept else ""), K, params=p)
        peaks = [evaluate(d, dataclasses.replace(bump, height=a * bump.height, velocity=a * bump.velocity))
                 .ratios["body_acc_peak"] for a in heights]
        print(f"upgraded (1 L) LQR, supply pressure {'kept as a design state' if kept else 'residualised (catalogue)'}: "
              f"bump peak " + " / ".join(f"x{x:.3f}" for x in peaks) + " passive at "
              + " / ".join(f"{100 * a:g} %" for a in heights) + " of the bump's height", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    if a.quick:
        mechanism(heights=(0.01,))
        print(study(VARIANTS[0], screen=4), flush=True)
        return 0
    mechanism()
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        for line in pool.imap(study, VARIANTS):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
