"""Why the bump costs the LQR on the 1 L car: python tools/bump_mechanism.py

``ACCEPTANCE["bump"]`` asks for a peak body acceleration on Alleyne's 5 cm bump of at most 0.6 x passive;
the ``upgraded`` set's LQR misses it.  This script shows why: the same LQR's bump ratio grows with the
bump's height (it meets the limit at 1 % of it), and it does not change when the supply pressure is kept
as a design state, because at the valve's null the linear model has no supply sensitivity: the supply's
droop during the bump's flow peak is a large-signal effect.  The hardware that meets the limit is a sizing
question (``hasctl size --vary accumulator_volume=... --limits iso-comfort,bump --objective
accumulator-volume``, docs/power.md), whose answer is ``hasctl.parameters.large_accumulator()``.
About a minute.
"""

import dataclasses
import sys
import warnings

warnings.filterwarnings("ignore", category=RuntimeWarning)

from hasctl import Design, HydraulicSuspension, evaluate, registry  # noqa: E402
from hasctl.model.parameters import upgraded  # noqa: E402
from hasctl.studies.evaluate import scenario_road  # noqa: E402
from hasctl.synthesis import bryson_lqr  # noqa: E402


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



if __name__ == "__main__":
    mechanism()
    sys.exit(0)
