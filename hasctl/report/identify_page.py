"""The identification page (``identification.html``) and the files ``hasctl identify --out`` writes.

The page shows what the fit found: each fitted field against its prior with the 95 % interval, the
correlation of the estimates, the warnings (fields the records do not identify), each record's measured
signals against the fitted and the prior model's responses, and the residuals' spectra (Welch,
:func:`scipy.signal.welch`) against the noise level the fit weighted them by: a residual spectrum that rises
above that floor at some frequency is dynamics the model does not have.  With a design check (a design made
on the prior, the fitted and the true set, each evaluated on the true car), it shows how far each is from
the design the true car would get.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import scipy.signal

from ..files import write_atomic
from ..model.parameters import field_info
from ..model.units import engineering_unit, scale_of
from . import plots
from .pages import ENV, stamp

__all__ = ["identification_html", "write_identification", "PAGE"]

#: the page's file name
PAGE = "identification.html"


def _response_figure(ident, k: int):
    rec = ident.records[k]
    sig = rec.measured
    fig, axes = plt.subplots(len(sig), 1, figsize=(10.5, 1.7 * len(sig) + 0.4), sharex=True, squeeze=False)
    for ax, s in zip(axes[:, 0], sig):
        f = scale_of(s)
        ax.plot(rec.t, rec.signals[s] / f, color="0.65", lw=0.8, label="measured")
        ax.plot(rec.t, ident.prior_response[k][s] / f, color="tab:red", lw=0.9, ls="--", label=f"prior ({ident.prior.name})")
        ax.plot(rec.t, ident.fitted[k][s] / f, color="tab:blue", lw=0.9, label=f"fitted ({ident.params.name})")
        ax.set_ylabel(f"{s} [{engineering_unit(s)}]", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    plots._legend_right(axes[0, 0], *axes[0, 0].get_legend_handles_labels())
    return fig


def _residual_figure(ident):
    sig = ident.records[0].measured
    fig, axes = plt.subplots(1, len(sig), figsize=(10.5, 2.8), squeeze=False)
    for ax, s in zip(axes[0], sig):
        f = scale_of(s)
        for k, rec in enumerate(ident.records):
            fs = 1.0 / rec.dt
            freq, p = scipy.signal.welch(ident.residuals[k][s] / f, fs=fs, nperseg=min(512, len(rec.t)))
            keep = freq > 0
            ax.loglog(freq[keep], p[keep], lw=0.9, label=rec.name)
        floor = (ident.noise[s] / f) ** 2 * 2.0 / fs           # one-sided white-noise PSD
        ax.axhline(floor, color="k", ls="--", lw=0.8, label="noise floor")
        ax.set_xlabel("frequency [Hz]", fontsize=8)
        ax.set_title(f"{s} [{engineering_unit(s)}²/Hz]", fontsize=8)
    fig.tight_layout()
    plots._legend_right(axes[0, -1], *axes[0, -1].get_legend_handles_labels())
    return fig


def identification_html(ident, *, design_check: dict | None = None, title: str | None = None,
                        index: bool = False) -> str:
    """The page for an :class:`~hasctl.identification.fit.Identification` (module docstring).

    ``design_check``: the :func:`hasctl.identification.study.design_check` of the same fit, or None;
    ``index``: the page sits beside a report's ``index.html`` and links back to it.
    """
    rows = []
    for f in ident.fit:
        lo, hi = ident.ci95[f]
        unit = field_info(f)["unit"]
        prior = getattr(ident.prior, f)
        rows.append({"field": f, "unit": unit, "prior": f"{prior:.5g}", "fitted": f"{ident.estimate[f]:.5g}",
                     "ratio": f"{ident.estimate[f] / prior:.4f}",
                     "ci": "not identifiable" if not math.isfinite(lo) else f"{lo:.5g} … {hi:.5g}",
                     "rel": "—" if not math.isfinite(ident.stderr[f]) else f"{100 * ident.stderr[f] / ident.estimate[f]:.2f} %",
                     "ok": ident.identifiable[f],
                     "truth": "" if design_check is None else f"{getattr(design_check['true'], f):.5g}",
                     "covered": "" if design_check is None or not math.isfinite(lo) else
                     ("yes" if lo <= getattr(design_check["true"], f) <= hi else "no")})
    corr = [[("" if not math.isfinite(v) else f"{v:+.3f}") for v in row] for row in np.asarray(ident.correlation)]
    figs = [{"caption": f"Record {rec.name}: measured, the prior model's and the fitted model's responses to its "
                        f"inputs", "svg": plots.svg(_response_figure(ident, k))} for k, rec in enumerate(ident.records)]
    resid = plots.svg(_residual_figure(ident))
    check = None
    if design_check is not None:
        check = {"design": design_check["design"], "road": design_check["road"],
                 "rows": [{"label": lab, "cells": [f"{v:.4f}" for v in design_check['ratios'][lab]],
                           "dev": f"{100 * design_check['deviation'][lab]:.2f} %"}
                          for lab in design_check["ratios"]],
                 "heads": design_check["keys"]}
    html = ENV.get_template("identification.html.j2").render(
        title=title or f"Identification: {ident.params.name}", ident=ident, index=index, rows=rows, corr=corr,
        fit=list(ident.fit), figs=figs, resid=resid, check=check, generated=stamp(),
        records=[{"name": r.name, "n": len(r.t), "duration": f"{r.t[-1] - r.t[0]:.3g}", "dt": f"{r.dt * 1e3:g}",
                  "signals": ", ".join(r.measured)} for r in ident.records],
        noise=[{"signal": s, "value": f"{v / scale_of(s):.4g} {engineering_unit(s)}"} for s, v in ident.noise.items()],
        offsets=[{"signal": s, "value": f"{v / scale_of(s):+.4g} {engineering_unit(s)}"} for s, v in ident.offsets.items()])
    plt.close("all")
    return html


def write_identification(ident, out, *, design_check: dict | None = None) -> list[str]:
    """Write ``identification.json`` (:meth:`Identification.to_json`), ``params.json`` (the fitted set, every
    field) and :data:`PAGE` into the folder ``out``; every file is built before the first is written."""
    out = Path(out)
    texts = {"identification.json": json.dumps(ident.to_json(), indent=1) + "\n",
             "params.json": json.dumps(dataclasses.asdict(ident.params), indent=1) + "\n",
             PAGE: identification_html(ident, design_check=design_check)}
    for name, text in texts.items():
        write_atomic(out / name, text)
    return [str(out / n) for n in texts]
