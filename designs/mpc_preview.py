"""What half a second of road preview buys a linear MPC: the same MPC with and without it.

Run: python designs/mpc_preview.py [--quick]   (5 to 7 minutes, most of it the report's
     MPC pages; --quick: a 10 s road, no report, under a minute)
or   hasctl report --designs designs/mpc_preview.py:make_designs --out reports/my-mpc-preview

Both MPCs move every 2 ms with a horizon of 20 moves and the Bryson cost of ``designs/lqr.py``; the
valve stroke is a hard constraint, travel, tyre contact and pressures soft.  With ``preview=0.5`` a
sensor ahead of the wheel gives 0.5 s of road: the first 0.04 s enter the constrained prediction, the
rest the terminal cost (LQ preview).  Each runs on the nonlinear plant against passive and against
``ACCEPTANCE["preview"]`` (body acceleration at most 0.6 x passive on class C).  The script prints
both verdicts: the criterion fails without preview and passes with it.
"""

import sys

import hasctl

LIMITS = {"body_acc": 1.0, "susp_travel": 0.03, "tyre_force_dyn": 3000.0}


def make_designs(params):
    return [hasctl.synthesis.mpc(params, limits=LIMITS, name="my-mpc"),
            hasctl.synthesis.mpc(params, limits=LIMITS, preview=0.5, name="my-mpc-preview")]


def main(quick=False):
    params = hasctl.parameters.upgraded()
    designs = make_designs(params)
    road = hasctl.roads.iso8608("C", speed=60 / 3.6, duration=10.0 if quick else 60.0, seed=2)
    passive = None
    for d in designs:
        ev = hasctl.evaluate(d, road, passive=passive)
        passive = ev.passive_result
        r, info = ev.ratios, ev.result.info
        print(f"{d.name:15s} acc x{r['body_acc_rms']:.3f} travel x{r['susp_travel_rms']:.3f} tyre "
              f"x{r['tyre_load_rms_rel']:.3f} | {info.get('mpc_solves')} QPs, {info.get('mpc_fallbacks')} fallbacks, "
              f"{info['realtime_factor']:.1f}x real time | preview criterion: "
              f"{hasctl.ACCEPTANCE['preview'].check(ev).failures or 'passed'}", *ev.warnings)
    if not quick:
        print(hasctl.report(designs, params=params, out="reports/my-mpc-preview", faults=False)[0])


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
