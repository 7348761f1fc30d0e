"""From a rig to a design: excite, record, fit, and design on the fitted set.

Run: python designs/identify_rig.py [--out DIR]      (about half a minute)

A rig drives the valve of a quarter car whose ground stays still.  Here the "rig" is the upgraded car with a
smaller valve, more piston leakage, a softer oil column and a stiffer damper than the data sheet says
(:data:`hasctl.identification.study.DEMO_TRUTH`), recorded by the reference integrator with the LQG's sensor
noise; with a real rig, ``hasctl.load_record("rig.csv")`` reads its recording instead.  The script

1. checks the excitations on the prior model and ranks what each identifies,
2. fits the four fields to both records at once,
3. makes the catalogue's LQR on the prior and on the fitted set and runs both on the rig's car.
"""

import argparse

import hasctl
from hasctl.identification import experiments
from hasctl.identification.study import DEMO_FIT, design_check
from hasctl.identification.study import rig as demo_rig


def main(out=None):
    prior = hasctl.parameters.upgraded()
    rig = demo_rig(prior)
    excitations = [experiments.multisine(duration=1.0, amplitude=0.2, seed=1),
                   experiments.steps(amplitude=0.1, hold=0.1, repeats=3)]
    for ex in excitations:
        peak = experiments.check(prior, ex)["travel_peak"]
        ranks = ", ".join(f"{r['field']} ({r['stderr_rel']:.2%})" for r in experiments.sensitivity(prior, ex, DEMO_FIT))
        print(f"{ex.name}: travel peak {peak * 1e3:.1f} mm; identifies, best first (relative std. error): {ranks}")
    records = [experiments.synthesize(rig, ex, seed=k + 1, name=ex.name) for k, ex in enumerate(excitations)]
    fit = hasctl.identify(records, prior, DEMO_FIT, noise=experiments.SENSOR_NOISE)
    print(f"fit: {fit.status}, {fit.iterations} iterations, reduced chi-square {fit.chi2:.3f}")
    for f in DEMO_FIT:
        lo, hi = fit.ci95[f]
        print(f"  {f:22s} prior {getattr(prior, f):.4g}  fitted {fit.estimate[f]:.4g}  95 % [{lo:.4g}, {hi:.4g}]  "
              f"rig {getattr(rig, f):.4g}")
    chk = design_check(prior, fit.params, rig)
    for label, r in chk["ratios"].items():
        print(f"  lqr designed on {label:24s} on the rig's car: body acc {r[0]:.3f}, travel {r[1]:.3f}, "
              f"tyre load {r[2]:.3f} x passive ({100 * chk['deviation'][label]:.1f} % from the rig's own design)")
    if out:
        from hasctl.report.identify_page import write_identification
        for path in write_identification(fit, out, design_check=chk):
            print("wrote", path)
    assert fit.success and chk["deviation"][f"fitted ({fit.params.name})"] < 0.02


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write identification.json, params.json and identification.html here")
    main(ap.parse_args().out)
