"""Skyhook through the valve, the force-loop gain chosen on the linear loop.

Run: python designs/skyhook.py [--quick]   (about a minute; --quick: a 10 s road, no report)
or   hasctl report --designs designs/skyhook.py:make_designs,skyhook --out reports/my-skyhook

Karnopp's sky damper ``F = -c_sky v_body`` needs a force, and the valve commands a flow: the force loop
``k_f (F - actuator_force)`` closes around the oil column.  The script screens ``k_f`` on the linear loop
(spectral RMS on ISO 8608 class C against the passive car; 3e-4 /N is already unstable), then runs the
chosen one on the nonlinear plant.  With this valve the force loop is too slow for the body
mode, and the skyhook rides worse than the passive car (less travel, more tyre load), as the
catalogue's ``skyhook`` does; the script prints the ratios.
"""

import sys

import hasctl
from hasctl.synthesis import closed_loop

C_SKY, K_F = 1000.0, 1e-4                   # N s/m, valve command per N of force error


def make_designs(params, force_gain=K_F):
    return hasctl.synthesis.skyhook(params, c_sky=C_SKY, force_gain=force_gain, name="my-skyhook")


def main(quick=False):
    params = hasctl.parameters.upgraded()
    outs, iso = ["body_acc", "susp_travel", "tyre_force_dyn"], {"road_class": "C", "speed": 60 / 3.6}
    ref = hasctl.spectral_rms(hasctl.synthesis.passive(params).build_plant().linearize(), outputs=outs, **iso)
    for kf in (3e-5, 1e-4, 3e-4):
        d = make_designs(params, kf)
        try:
            r = hasctl.spectral_rms(closed_loop(d.build_plant(), d.linear_equivalent), outputs=outs, **iso)
            print(f"k_f {kf:g}: linear ratios to passive", {k: round(r[k] / ref[k], 3) for k in outs})
        except ValueError as exc:
            print(f"k_f {kf:g}: {exc}")
    d = make_designs(params)
    ev = hasctl.evaluate(d, hasctl.roads.iso8608("C", speed=60 / 3.6, duration=10.0 if quick else 60.0, seed=2))
    print(f"k_f {K_F:g} nonlinear:", {k: round(v, 3) for k, v in ev.ratios.items()}, *ev.warnings)
    print("iso-comfort:", hasctl.ACCEPTANCE["iso-comfort"].check(ev).failures or "passed")
    if not quick:
        print(hasctl.report([d, "lqr"], params=params, out="reports/my-skyhook", faults=False)[0])


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
