"""Figures of the report as inline SVG strings (matplotlib, Agg), each with axis labels, units, legend.

Legends sit outside the axes (above the first axes or to the right), so that they cover no curve.
Each public function has a ``*_figure`` twin that returns the matplotlib figure (for tests).
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..linear.frequency import crossovers  # noqa: E402

__all__ = ["svg", "bode_road", "time_compare", "tradeoff", "pareto", "loop_shapes", "robustness", "crossovers",
           "legend_overlaps"]

plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "svg.fonttype": "none"})


def svg(fig) -> str:
    """The figure as an ``<svg>`` element (no XML prolog), closed afterwards."""
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight")
    plt.close(fig)
    text = buf.getvalue()
    return text[text.index("<svg"):]


_LABELS = {"road->body_acc": "|body acc / road| [1/s²]",
           "road->body_acc_wk": "|Wk · body acc / road| [1/s²]",
           "road->susp_travel": "|travel / road| [-]",
           "road->tyre_force_dyn": "|tyre load / road| [N/m]"}
_TITLES = {"road->body_acc": "road height -> body acceleration",
           "road->body_acc_wk": "road height -> ISO 2631-1 Wk-weighted body acceleration",
           "road->susp_travel": "road height -> suspension travel",
           "road->tyre_force_dyn": "road height -> dynamic tyre load"}


def legend_overlaps(fig) -> list[str]:
    """The legends of ``fig`` whose box overlaps an axes' box (empty when every legend sits outside)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    plot_axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    out = []
    for lg in legends:
        box = lg.get_window_extent(renderer)
        for ax in plot_axes:
            if box.overlaps(ax.get_window_extent(renderer)):
                out.append(f"legend {[t.get_text() for t in lg.get_texts()][:3]} over axes {ax.get_title()!r}")
    return out


def _legend_right(ax, handles, labels):
    """One legend for the figure, to the right of ``ax`` (outside every axes)."""
    ax.figure.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), bbox_transform=ax.transAxes,
                     fontsize=7, framealpha=0.9, borderaxespad=0.0)


def bode_road_figure(curves: dict[str, dict], *, invariant: tuple[float, float] | None = None):
    """The figure of :func:`bode_road`."""
    keys = [k for k in _LABELS if all(k in c for c in curves.values())]
    fig, axes = plt.subplots(len(keys), 2, figsize=(8.5, 2.2 * len(keys)), sharex=True, squeeze=False)
    for (ax, axp), key in zip(axes, keys):
        for label, fr in curves.items():
            f = fr[key].omega / (2 * np.pi)
            h = np.asarray(fr[key].complex).reshape(-1)
            ax.loglog(f, np.abs(h), label=label)
            axp.semilogx(f, np.degrees(np.unwrap(np.angle(h))), label=label)
        ax.set_ylabel(_LABELS[key], fontsize=8)
        axp.set_ylabel("phase [deg]", fontsize=8)
        ax.set_title(_TITLES[key] + ": magnitude", fontsize=8)
        axp.set_title(_TITLES[key] + ": phase", fontsize=8)
        if key == "road->body_acc" and invariant is not None:
            w1, level = invariant
            ax.plot([w1 / (2 * np.pi)], [level], "kx", ms=8, mew=2, label=f"invariant point {w1 / (2 * np.pi):.1f} Hz")
    for a in axes[-1]:
        a.set_xlabel("frequency [Hz]")
    fig.tight_layout()
    _legend_right(axes[0][1], *axes[0][0].get_legend_handles_labels())
    return fig


def bode_road(curves: dict[str, dict], *, invariant: tuple[float, float] | None = None) -> str:
    """Bode plots (magnitude and phase) of the road responses; ``curves`` maps a label to
    ``frequency_responses`` output.  The invariant point is marked on the body acceleration's magnitude."""
    return svg(bode_road_figure(curves, invariant=invariant))


def time_compare_figure(runs: dict[str, object], signals: list[tuple[str, str, float]], *, title: str, t_max=None,
                        limits: dict | None = None):
    """The figure of :func:`time_compare`."""
    fig, axes = plt.subplots(len(signals), 1, figsize=(8.5, 1.9 * len(signals)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (name, label, scale) in zip(axes, signals):
        for run_label, res in runs.items():
            if name in res.output_names:
                sel = slice(None) if t_max is None else res.t <= t_max
                ax.plot(res.t[sel], res.output(name)[sel] * scale, label=run_label, lw=1)
        if limits and name in limits:
            for sgn in (1, -1):
                ax.axhline(sgn * limits[name], color="k", ls="--", lw=0.8)
        ax.set_ylabel(label, fontsize=8)
    handles = {}
    for ax in axes:                      # every run once, in the order of ``runs``
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    axes[0].set_title(title, fontsize=9)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    _legend_right(axes[0], list(handles.values()), list(handles))
    return fig


def time_compare(runs: dict[str, object], signals: list[tuple[str, str, float]], *, title: str, t_max=None,
                 limits: dict | None = None) -> str:
    """Time responses of several runs; ``signals`` are (output name, axis label, scale); ``limits``
    draws dashed +-bounds (in the plotted units) on the named signals."""
    return svg(time_compare_figure(runs, signals, title=title, t_max=t_max, limits=limits))


#: the power flows plotted (signal, label): the pump and where its power goes
POWER_FLOWS = (("pump_power", "pump"), ("relief_loss", "relief"), ("valve_loss", "valve throttling"),
               ("accumulator_power", "into the accumulator"), ("actuator_power", "actuator into the car"))


def power_flows_figure(res, *, title: str, t_max=None):
    """The figure of :func:`power_flows`."""
    fig, ax = plt.subplots(figsize=(8.5, 3.2))
    sel = slice(None) if t_max is None else res.t <= t_max
    for name, label in POWER_FLOWS:
        ax.plot(res.t[sel], res.signals[name][sel] / 1e3, lw=1, label=label)
    ax.axhline(0.0, color="grey", lw=0.6)
    ax.set_ylabel("power [kW]")
    ax.set_xlabel("time [s]")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    _legend_right(ax, *ax.get_legend_handles_labels())
    return fig


def power_flows(res, *, title: str, t_max=None) -> str:
    """Where the pump's power goes over a run (:mod:`hasctl.model.power`), in kW."""
    return svg(power_flows_figure(res, title=title, t_max=t_max))


def tradeoff_figure(rows: list[dict], *, y_max: float = 1.8, box: tuple[float, float] | None = None):
    """The figure of :func:`tradeoff`."""
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    tyre = [r["tyre"] for r in rows]
    norm = matplotlib.colors.Normalize(vmin=min(tyre + [0.8]), vmax=max(tyre + [1.4]))
    markers = "osDvPXh*p<>"
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.axvline(1.0, color="grey", lw=0.8)
    if box is not None:
        travel, acc = box
        ax.add_patch(matplotlib.patches.Rectangle((0, 0), travel, acc, facecolor="#0a7d2c", alpha=0.08,
                                                  edgecolor="#0a7d2c", ls="--", lw=1.0, zorder=1,
                                                  label=f"iso-comfort limits: travel ≤ {travel:g}, body acc ≤ {acc:g}"))
    ax.plot([1.0], [1.0], "k+", ms=14, mew=2, zorder=4, label="passive (1, 1)")
    for i, r in enumerate(rows):
        off = r["acc"] > y_max
        label = f"{r['name']} (body acc {r['acc']:.2f}, off the chart)" if off else r["name"]
        ax.scatter([r["travel"]], [min(r["acc"], y_max)], c=[r["tyre"]], cmap="viridis", norm=norm, s=90,
                   edgecolor="k", marker="^" if off else markers[i % len(markers)], zorder=3, label=label)
    xs = [r["travel"] for r in rows] + [1.0, box[0] if box else 1.0]
    ax.set_xlim(0.0, max(xs) * 1.1)
    ax.set_ylim(0.0, y_max * 1.05)
    ax.set_xlabel("RMS suspension travel / passive [-]")
    ax.set_ylabel("RMS body acceleration / passive [-]")
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax,
                 label="RMS dynamic tyre load / passive [-]")
    ax.set_title("ISO 8608 class C at 60 km/h, nonlinear plant", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, framealpha=0.9)
    return fig


def tradeoff(rows: list[dict], *, y_max: float = 1.8, box: tuple[float, float] | None = None) -> str:
    """Body acceleration against travel (ratios to passive); marker colour is the tyre-load ratio; the
    passive car is the cross at (1, 1) and ``box`` = (travel, body acc) bounds is the acceptance region.

    Designs above ``y_max`` are drawn at the top edge as triangles with their value in the label.
    """
    return svg(tradeoff_figure(rows, y_max=y_max, box=box))


def comfort_power_figure(rows: list[dict]):
    """The figure of :func:`comfort_power`."""
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    markers = "osDvPXh*p<>"
    for i, r in enumerate(rows):
        ax.scatter([r["power"] / 1e3], [r["acc"]], s=70, edgecolor="k", marker=markers[i % len(markers)], zorder=3,
                   label=r["name"])
        ax.scatter([r["valve_loss"] / 1e3], [r["acc"]], s=30, facecolor="none", edgecolor="grey",
                   marker=markers[i % len(markers)], zorder=2)
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xlim(left=0.0)
    ax.set_xlabel("mean power [kW]: pump (filled), valve throttling (open)")
    ax.set_ylabel("RMS body acceleration / passive [-]")
    ax.set_title("Comfort against power, ISO 8608 class C at 60 km/h, nonlinear plant", fontsize=9)
    fig.tight_layout()
    _legend_right(ax, *ax.get_legend_handles_labels())
    return fig


def comfort_power(rows: list[dict]) -> str:
    """Each design's body-acceleration ratio against its mean pump power and valve loss (index rows)."""
    return svg(comfort_power_figure(rows))


def pareto_figure(sweep: list[dict], choice: dict, *, title: str):
    """The figure of :func:`pareto`."""
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    acc = np.array([d["ratios"]["body_acc"] for d in sweep])
    trav = np.array([d["ratios"]["susp_travel"] for d in sweep])
    tyre = np.array([d["ratios"]["tyre_force_dyn"] for d in sweep])
    sel = (acc < 3) & (trav < 3)
    sc = ax.scatter(trav[sel], acc[sel], c=tyre[sel], cmap="viridis", s=14, label="designs of the sweep (linear)")
    ax.plot(choice["ratios"]["susp_travel"], choice["ratios"]["body_acc"], "r*", ms=14, label="chosen (linear)")
    if "nonlinear" in choice:
        ax.plot(choice["nonlinear"]["susp_travel"], choice["nonlinear"]["body_acc"], "rs", ms=8, mfc="none",
                label="chosen, on the nonlinear plant")
    ax.set_xlabel("RMS suspension travel / passive [-]")
    ax.set_ylabel("RMS body acceleration / passive [-]")
    fig.colorbar(sc, ax=ax, label="RMS dynamic tyre load / passive [-]")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3, framealpha=0.9)
    ax.set_title(title, fontsize=9)
    return fig


def pareto(sweep: list[dict], choice: dict, *, title: str) -> str:
    """The LQR weight sweep on the linear model (body acc vs travel, colour tyre load), choice marked."""
    return svg(pareto_figure(sweep, choice, title=title))


def loop_shapes_figure(loop: dict, *, eps: float):
    """The figure of :func:`loop_shapes`."""
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    f = np.asarray(loop["f"], float)
    ax.loglog(f, loop["G"], label="G: inner LQR loop closed, v -> body acc (scaled)")
    ax.loglog(f, loop["Gs"], label="Gs = W2 G W1 (shaped)")
    ax.loglog(f, loop["L"], "--", label=f"achieved loop Gs Ks (eps = {eps:.2f})")
    ax.axhline(1.0, color="k", lw=0.8, label="gain 1")
    fc = crossovers(f, loop["L"])
    for i, x in enumerate(fc):
        ax.axvline(x, color="r", ls=":", lw=1.0, label="crossover |Gs Ks| = 1" if i == 0 else None)
        ax.plot([x], [1.0], "o", color="r", ms=6)
        ax.annotate(f"{x:.2g} Hz", (x, 1.0), textcoords="offset points", xytext=(4, 6), fontsize=7, color="r")
    if not fc:
        k = int(np.argmax(loop["L"]))
        ax.plot([f[k]], [loop["L"][k]], "v", color="r", ms=6,
                label=f"no crossover: |Gs Ks| ≤ {loop['L'][k]:.2g} (at {f[k]:.2g} Hz)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("gain [-]")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=2, framealpha=0.9)
    ax.set_title("H-infinity loop shaping of the outer loop, 1 kHz sampled (w-plane)", fontsize=9)
    return fig


def loop_shapes(loop: dict, *, eps: float) -> str:
    """``hinf-ls``: gains of the plant G (inner loop closed, v -> body acc), the shaped plant Gs and the
    achieved loop Gs Ks against frequency (SISO, so the singular values are the magnitudes); where
    |Gs Ks| crosses 1 is marked (:func:`crossovers`), and its peak when it never does."""
    return svg(loop_shapes_figure(loop, eps=eps))


def robustness_figure(rob: dict):
    """The figure of :func:`robustness`."""
    keys = [("body_acc_rms", "RMS body acc"), ("susp_travel_dyn", "dyn. travel (std)"),
            ("tyre_load_rms_rel", "RMS tyre load")]
    fig, ax = plt.subplots(figsize=(7.5, 3.4))
    cases = list(rob)
    x = np.arange(len(keys))
    width = 0.8 / len(cases)
    for i, c in enumerate(cases):
        ax.bar(x + (i - (len(cases) - 1) / 2) * width, [rob[c][k] for k, _ in keys], width, label=c)
    ax.set_xticks(x, [lab for _, lab in keys])
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_ylabel("ratio to the passive car [-]")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9, borderaxespad=0.0)
    ax.set_title("same controller, perturbed car, against the passive car with the same perturbation", fontsize=9)
    return fig


def robustness(rob: dict) -> str:
    """Grouped bars: ratios to the (equally perturbed) passive car per robustness case."""
    return svg(robustness_figure(rob))
