"""H-infinity loop shaping with weights of one's own: loop shapes, margins, robustness, a report page.

Run: python designs/hinf_ls.py [--quick]    (about 2 minutes; --quick: 10 s roads, no report)
or   hasctl report --designs designs/hinf_ls.py:make_designs,hinf-ls --out reports/my-hinf-ls

An inner road-holding LQR (Bryson limits: 30 mm travel, 3 kN tyre load) and around it a
Glover-McFarlane loop shaped on the accelerometer (gain 0.1, band 0.5-8 Hz: the body mode and above)
and a little on the travel (3e-3 per mm, below 0.3 Hz).  The script prints the robustness margin eps
(0.25 or more is the usual aim), the disk margins at the valve and the loop gains, then checks
``ACCEPTANCE["hinf-ls"]`` on the nonlinear plant and runs the fixed controller on perturbed cars.
The outer loop
stays a small correction to the inner LQR.
"""

import sys

import numpy as np

import hasctl
from hasctl.studies.robustness import robustness
from hasctl.synthesis.design import LoopShapes
from hasctl.synthesis.hinfls import HinfLSSettings

SETTINGS = HinfLSSettings(inner_limits={"body_acc": 1.0, "susp_travel": 0.03, "tyre_force_dyn": 3000.0},
                          k_acc=0.1, f_low=0.5, f_high=8.0, k_travel=3e-3, f_travel=0.3)


def make_designs(params):
    return hasctl.synthesis.hinf_ls(params, settings=SETTINGS, name="my-hinf-ls")


def main(quick=False):
    params = hasctl.parameters.upgraded()
    d = make_designs(params)
    ls, margins = d.find(LoopShapes), d.controller.info["input_margins"]     # the loop broken at the valve
    f, Gs, L = (np.asarray(ls.loop[k]) for k in ("f", "Gs", "L"))
    print(f"eps {ls.eps:.3f} (gamma_min {ls.gamma_min:.3f}), order {ls.order} of {ls.order_full}; largest "
          f"|Gs| {Gs.max():.2f} at {f[np.argmax(Gs)]:.2f} Hz, largest |L| {L.max():.2f}")
    for k, m in margins.items():
        print(f"  disk margins at the valve, {k}: {m['gain_margin_db']:.2f} dB, {m['phase_margin_deg']:.1f} deg")
    scenario = "iso-c-60-short" if quick else "iso-c-60"
    ev = hasctl.evaluate(d, scenario)
    print("ratios to passive:", {k: round(v, 3) for k, v in ev.ratios.items()}, *ev.warnings)
    print("hinf-ls criterion:", hasctl.ACCEPTANCE["hinf-ls"].check(ev).failures or "passed")
    for case, r in robustness(d, scenario=scenario).items():
        print(f"  {case:18s} acc x{r['body_acc_rms']:.3f} dyn. travel x{r['susp_travel_dyn']:.3f} "
              f"tyre x{r['tyre_load_rms_rel']:.3f}")
    if not quick:
        print(hasctl.report([d, "hinf-ls"], params=params, out="reports/my-hinf-ls", faults=False)[0])


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
