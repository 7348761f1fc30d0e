"""The smallest hardware change that meets issue 5's bump criterion too: python designs/bump_hardware.py

Issue 5 asks for ISO 8608 class C at 60 km/h (RMS body acceleration <= 0.8, travel <= 1.0, tyre load
<= 1.2 x passive) *and* a peak body acceleration on Alleyne's 5 cm bump of at most 0.6 x passive.
The ``upgraded`` set meets the ISO limits only (bump 0.739).  First this script shows why
(:func:`mechanism`): the same LQR's bump ratio grows with the bump's height (0.487 at 1 %), and it
does not change when the supply pressure is kept as a design state, because at the valve's null the
linear model has no supply sensitivity: the supply's droop during the bump's flow peak is a
large-signal effect.  Then it grows the accumulator (and the pump) from ``upgraded`` and, for each
variant, chooses the LQR weights by the registry's procedure (:func:`hasctl.synthesis.selection.select`,
with the bump as a fourth limit), and runs the winner on the acceptance roads (ISO class C 60 s seed 2,
which is not the screening road, and the bump).  Printed: the ratios, the lowest supply pressure,
whether a travel stop was hit and whether all four limits are met.  The smallest accumulator that
meets them, 12 L, is ``hasctl.parameters.large_accumulator()``.

Takes about 5 minutes on two cores (one variant per process).
"""

import dataclasses
import multiprocessing
import sys
import warnings

import numpy as np

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import HydraulicSuspension, PassiveSuspension
from hasctl.closedloop import simulate
from hasctl.evaluation import scenario_road
from hasctl.parameters import upgraded
from hasctl.synthesis import bryson_lqr
from hasctl.synthesis.selection import select
from hasctl.synthesis.tuning import sweep

#: (accumulator gas volume [L], pump displacement x upgraded)
VARIANTS = ((1.0, 1.0), (2.0, 1.0), (4.0, 1.0), (6.0, 1.0), (8.0, 1.0), (10.0, 1.0), (12.0, 1.0), (16.0, 1.0),
            (2.0, 1.5), (4.0, 2.0), (8.0, 2.0))
BUMP_LIMIT = 0.6


def variant(acc_litres: float, pump: float):
    base = upgraded()
    return dataclasses.replace(base, name=f"acc {acc_litres:g} L, pump x{pump:g}",
                               accumulator_volume=acc_litres * 1e-3, pump_displacement=base.pump_displacement * pump)


def study(v) -> str:
    p = variant(*v)
    plant, passive = HydraulicSuspension(p), PassiveSuspension(p)
    bump, iso = scenario_road("bump5"), scenario_road("iso-c-60")

    def build(c):
        return bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"])

    c = select(sweep(plant, passive), build, plant, passive, screen=60, peak_road=bump, peak_limit=BUMP_LIMIT)
    K = build(c)
    r, rp = simulate(plant, K, iso), simulate(passive, None, iso)
    b, bp = simulate(plant, K, bump), simulate(passive, None, bump)
    m, mp = r.metrics, rp.metrics
    ratios = (m["body_acc_rms"] / mp["body_acc_rms"], m["susp_travel_rms"] / mp["susp_travel_rms"],
              m["tyre_load_rms_rel"] / mp["tyre_load_rms_rel"], b.metrics["body_acc_peak"] / bp.metrics["body_acc_peak"])
    ok = all(x <= lim for x, lim in zip(ratios, (0.8, 1.0, 1.2, BUMP_LIMIT)))
    return (f"{p.name:22s} | weights {c['limits']} u {c['command_limit']} | ISO acc x{ratios[0]:.3f} travel "
            f"x{ratios[1]:.3f} tyre x{ratios[2]:.3f} | bump peak x{ratios[3]:.3f} | supply min ISO "
            f"{np.min(r.output('p_supply')) / 1e6:5.2f} MPa, bump {np.min(b.output('p_supply')) / 1e6:5.2f} MPa"
            f" | stops {'yes' if any('stop' in w for w in b.warnings + r.warnings) else 'no'}"
            f" | all four limits {'met' if ok else 'not met'}")


def mechanism() -> None:
    """Why the bump costs the LQR on the 1 L car: its peak ratio against the bump's height, and the same
    with the supply pressure kept as a design state (not residualised)."""
    import dataclasses as dc

    from hasctl import registry
    from hasctl.reduction import FAST_HYDRAULIC_STATES

    p = upgraded()
    plant, passive = HydraulicSuspension(p), PassiveSuspension(p)
    c = registry.choices()["sets"]["upgraded"]["lqr"]
    bump = scenario_road("bump5")
    for kept in (False, True):
        fast = tuple(s for s in FAST_HYDRAULIC_STATES if not (kept and s == "p_supply"))
        K = bryson_lqr(plant, dt=1e-3, limits=c["limits"], command_limit=c["command_limit"], fast_states=fast)
        peaks = []
        for a in (0.01, 0.3, 1.0):
            road = dc.replace(bump, height=a * bump.height, velocity=a * bump.velocity)
            peaks.append(simulate(plant, K, road).metrics["body_acc_peak"]
                         / simulate(passive, None, road).metrics["body_acc_peak"])
        print(f"upgraded (1 L) LQR, supply pressure {'kept as a design state' if kept else 'residualised (registry)'}: "
              f"bump peak x{peaks[0]:.3f} / x{peaks[1]:.3f} / x{peaks[2]:.3f} passive at 1 % / 30 % / 100 % of "
              f"the bump's height", flush=True)


def main() -> int:
    mechanism()
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        for line in pool.imap(study, VARIANTS):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
