"""The sweep's page (``sweep.html`` from the rows of :func:`hasctl.studies.sweep.run_sweep`), and
:func:`sweep`, which runs a sweep and writes it."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from ..registry import resolve
from ..studies.sweep import SweepSpec, num, run_sweep, summarise
from . import plots
from ..files import write_atomic
from .pages import ENV

__all__ = ["write_report", "sweep"]


def write_report(rows: list[dict], spec: SweepSpec, out) -> str:
    """``out/sweep.html``: per design the distribution of each ratio (box plots), the fraction of runs
    meeting the sweep's acceptance criterion, the worst cases with their parameters, and the failed runs."""
    out = Path(out)
    limits = spec.limits
    keys = [("body_acc_rms", "RMS body acc"), ("susp_travel_dyn", "dynamic travel"),
            ("tyre_load_rms_rel", "RMS tyre load"), ("body_acc_peak", "peak body acc")]
    fig, axes = plt.subplots(1, len(keys), figsize=(11, 3.6))
    for ax, (k, lab) in zip(axes, keys):
        data = [[num(r[k + "_ratio"]) for r in rows if r["design"] == d and not r.get("error")] for d in spec.design_names]
        ax.boxplot(data, tick_labels=list(spec.design_names))
        if k in limits:
            ax.axhline(limits[k], color="r", ls="--", lw=0.8, label=f"limit {limits[k]}")
            ax.legend(fontsize=7, loc="best", framealpha=0.9)
        ax.set_title(lab, fontsize=9)
        ax.set_ylabel("ratio to passive [-]")
        ax.tick_params(axis="x", labelsize=7, rotation=30)
    fig.tight_layout()
    box = plots.svg(fig)
    html = ENV.get_template("sweep.html.j2").render(
        spec=spec, summary=summarise(rows, spec), box=box, accept=limits, n=len(rows),
        failed=[r for r in rows if r.get("error")], vary=list(spec.vary))
    path = out / "sweep.html"
    write_atomic(path, html)
    return str(path)


def sweep(designs, *, vary: dict, samples: int = 20, out, params=None, road_classes=("C",), speeds_kmh=(60.0,),
          road_seeds=(1,), seed: int = 0, duration: float = 10.0, acceptance: str = "hinf-ls",
          workers: int | None = None, scheduler: str | None = None, resume: bool = False, progress: bool = False,
          report: bool = True) -> dict:
    """Sweep ``designs`` (Design values, or catalogue names built for ``params``) over ``vary``; writes
    ``out/results.csv``, ``results.npz`` and (``report=True``) ``sweep.html``.  Returns :func:`run_sweep`'s
    dict plus ``summary`` and ``report`` (the page's path)."""
    spec = SweepSpec(designs=tuple(resolve(designs, params)), vary=dict(vary), samples=samples,
                     road_classes=tuple(road_classes), speeds_kmh=tuple(speeds_kmh), road_seeds=tuple(road_seeds),
                     seed=seed, duration=duration, acceptance=acceptance)
    res = run_sweep(spec, out=out, workers=workers, scheduler=scheduler, resume=resume, progress=progress)
    res["summary"] = summarise(res["rows"], spec)
    res["spec"] = spec
    if report:
        res["report"] = write_report(res["rows"], spec, out)
    return res
