"""Generate ``docs/identification_results.md``: what the identification recovers, how honest its intervals are,
what a fit is worth to a design, and what each excitation identifies, measured on this machine.

* The worked example (:func:`hasctl.identification.study.demonstration`): the upgraded car's model fitted to a
  rig whose valve (x0.8), piston leakage (x1.5), bulk modulus (x0.7) and damping (x1.2) differ, from a 2 s
  multisine and ramped doublets recorded by the CVODES reference with the LQG's sensor noise; the LQR made
  on the prior, the fitted and the true set, each on the true car.
* Coverage: the same four fields from ``--seeds`` independent noise records of a 1 s multisine (the test's
  record); how often each 95 % interval holds the truth, and the spread of the standardised errors.
* Identifiability: the valve's gradient with its stroke (one product).
* The excitations' sensitivity ranks, and the bias an ideal step causes.

Run from the repository root (about three minutes)::

    python tools/identification_study.py            # writes docs/identification_results.md
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import hasctl
from hasctl.identification import experiments, identify
from hasctl.identification.study import DEMO_FIT, DEMO_TRUTH, demonstration, rig

ROOT = Path(__file__).resolve().parents[1]


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


_true = rig


def demo_md(prior) -> list[str]:
    t0 = time.perf_counter()
    ident, chk = demonstration(prior)
    wall = time.perf_counter() - t0
    true = chk["true"]
    out = ["## The worked example", "",
           f"The `{prior.name}` model fitted to a rig whose {', '.join(f'`{k}` x{m:.4g}' for k, m in DEMO_TRUTH.items())} "
           f"differ from it: records {', '.join(r.name for r in ident.records)} ({', '.join(ident.records[0].measured)} "
           f"at 1 kHz), made by the CVODES reference with the LQG's sensor noise. ipopt: {ident.status} after "
           f"{ident.iterations} iterations; reduced chi-square {ident.chi2:.3f}; {wall:.1f} s with the design check.", "",
           "| field | prior | true | fitted | 95 % interval | holds the truth |", "|---|---|---|---|---|---|"]
    for f in ident.fit:
        lo, hi = ident.ci95[f]
        tv = getattr(true, f)
        out.append(f"| `{f}` | {getattr(prior, f):.5g} | {tv:.5g} | {ident.estimate[f]:.5g} | {lo:.5g} … {hi:.5g} | "
                   f"{'yes' if lo <= tv <= hi else 'no'} |")
    c = np.array(ident.correlation, float)
    np.fill_diagonal(c, 0.0)
    i, j = np.unravel_index(np.nanargmax(np.abs(c)), c.shape)
    out += ["", f"Each is a 95 % interval: over many records it misses the truth about once in twenty (the next "
                f"section counts it). The most correlated pair, `{ident.fit[i]}` and `{ident.fit[j]}` "
                f"(r = {c[i, j]:+.2f}), misses together when it misses.", ""]
    out += ["", f"The `lqr` design (the catalogue's weights) made on each set and run on the true car, "
                f"{chk['road']}, ratios to the passive true car:", "",
            "| designed on | body acc | travel | tyre load | deviation from the true set's design |", "|---|---|---|---|---|"]
    for lab, r in chk["ratios"].items():
        out.append(f"| {lab} | {r[0]:.4f} | {r[1]:.4f} | {r[2]:.4f} | {100 * chk['deviation'][lab]:.2f} % |")
    return out + [""]


def coverage_md(prior, seeds: int) -> list[str]:
    true = _true(prior)
    ex = experiments.multisine(duration=1.0, amplitude=0.2, seed=0)
    z = {f: [] for f in DEMO_FIT}
    covered = {f: 0 for f in DEMO_FIT}
    times = []
    for s in range(seeds):
        rec = experiments.synthesize(true, ex, seed=100 + s)
        t0 = time.perf_counter()
        r = identify(rec, prior, DEMO_FIT, noise=experiments.SENSOR_NOISE)
        times.append(time.perf_counter() - t0)
        for f in DEMO_FIT:
            lo, hi = r.ci95[f]
            covered[f] += lo <= getattr(true, f) <= hi
            z[f].append((r.estimate[f] - getattr(true, f)) / r.stderr[f])
        log(f"coverage seed {s}: {times[-1]:.1f} s")
    out = ["## Are the intervals honest?", "",
           f"The four fields fitted from {seeds} records of a 1 s multisine, each with its own sensor noise. A 95 % "
           f"interval should hold the truth in about {0.95 * seeds:.0f} of {seeds}; the standardised error "
           f"(estimate - truth) / stderr should have mean 0 and standard deviation 1. Median fit time "
           f"{statistics.median(times):.1f} s.", "",
           "| field | intervals holding the truth | mean standardised error | its standard deviation |",
           "|---|---|---|---|"]
    for f in DEMO_FIT:
        out.append(f"| `{f}` | {covered[f]} of {seeds} | {np.mean(z[f]):+.2f} | {np.std(z[f]):.2f} |")
    return out + [""]


def identifiability_md(prior) -> list[str]:
    true = _true(prior)
    rec = experiments.synthesize(true, experiments.multisine(duration=1.0, amplitude=0.2, seed=0), seed=5)
    r = identify(rec, prior, ["valve_area_gradient", "spool_stroke"], noise=experiments.SENSOR_NOISE)
    lam = r.information_eigenvalues
    msg = [w for w in r.warnings if "identifiable" in w]
    return ["## Identifiability", "",
            "`valve_area_gradient` and `spool_stroke` fitted together (only their product, the full-stroke orifice "
            f"area, enters the model): the unit-diagonal information's eigenvalues are {lam[0]:.3g} and {lam[1]:.3g}; "
            "the fit says:", "", *[f"> {m}" for m in msg], ""]


def excitations_md(prior) -> list[str]:
    fields = ["valve_area_gradient", "piston_clearance", "oil_bulk_modulus", "damping", "spool_time_constant",
              "valve_null_leakage"]
    out = ["## What each excitation identifies", "",
           "`experiments.sensitivity` on the prior with the rig's sensors (body acceleration, travel, both chamber "
           "pressures): the RMS sensitivity in noise standard deviations per sample for a 100 % change, the relative "
           "standard error a fit of all six on that excitation alone would reach, and the collinearity index of the "
           "fields up to each rank (above about 15: not identifiable together).", ""]
    for ex in (experiments.multisine(duration=2.0, amplitude=0.2), experiments.sine_sweep(duration=4.0, amplitude=0.15),
               experiments.steps(amplitude=0.1, hold=0.1, repeats=3)):
        peaks = experiments.check(prior, ex)
        out += [f"**{ex.name}** ({ex.t[-1]:g} s, travel peak {peaks['travel_peak'] * 1e3:.1f} mm, spool peak "
                f"{peaks['spool_peak']:.2f}):", "", "| rank | field | sensitivity | rel. std. error | collinearity |",
                "|---|---|---|---|---|"]
        for r in experiments.sensitivity(prior, ex, fields):
            out.append(f"| {r['rank']} | `{r['field']}` | {r['sensitivity']:.3g} | {r['stderr_rel']:.3g} | "
                       f"{r['collinearity']:.3g} |")
        out.append("")
    return out


def step_bias_md(prior, seeds: int = 3) -> list[str]:
    true = _true(prior)
    out = ["## Ideal steps bias the bulk modulus", "",
           "Doublets fitted alone, the four fields, three noise seeds: the standardised error of `oil_bulk_modulus` "
           "with ideal steps and with the default 10 ms raised-cosine ramps.", "",
           "| steps | standardised errors | reduced chi-square |", "|---|---|---|"]
    for ramp in (0.0, 0.01):
        zs, chis = [], []
        for s in range(seeds):
            rec = experiments.synthesize(true, experiments.steps(amplitude=0.1, hold=0.1, repeats=3, ramp=ramp), seed=s + 1)
            r = identify(rec, prior, DEMO_FIT, noise=experiments.SENSOR_NOISE)
            zs.append((r.estimate["oil_bulk_modulus"] - true.oil_bulk_modulus) / r.stderr["oil_bulk_modulus"])
            chis.append(r.chi2)
        out.append(f"| {'ideal' if ramp == 0 else f'{ramp * 1e3:g} ms ramp'} | {', '.join(f'{v:+.2f}' for v in zs)} | "
                   f"{', '.join(f'{c:.3f}' for c in chis)} |")
    return out + [""]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="generate docs/identification_results.md")
    ap.add_argument("--out", default=str(ROOT / "docs" / "identification_results.md"))
    ap.add_argument("--seeds", type=int, default=20, help="noise records for the coverage (default 20)")
    args = ap.parse_args(argv)
    prior = hasctl.parameters.upgraded()
    lines = ["# Identification: measured results", "",
             f"Generated by `python tools/identification_study.py` on {time.strftime('%Y-%m-%d')} (hasctl "
             f"{hasctl.__version__}). The method: [identification.md](identification.md).", ""]
    for part in (lambda: demo_md(prior), lambda: coverage_md(prior, args.seeds), lambda: identifiability_md(prior),
                 lambda: excitations_md(prior), lambda: step_bias_md(prior)):
        lines += part()
        log("section done")
    Path(args.out).write_text("\n".join(lines))
    log(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
