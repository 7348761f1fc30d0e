"""Figures of the report as inline SVG strings (matplotlib, Agg), each with axis labels, units, legend."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["svg", "bode_road", "time_compare", "tradeoff", "pareto", "loop_shapes", "robustness"]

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


def bode_road(curves: dict[str, dict], *, invariant: tuple[float, float] | None = None) -> str:
    """Magnitude of the road responses; ``curves`` maps a label to ``frequency_responses`` output."""
    keys = [k for k in _LABELS if all(k in c for c in curves.values())]
    fig, axes = plt.subplots(len(keys), 1, figsize=(8.5, 2.4 * len(keys)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, key in zip(axes, keys):
        for label, fr in curves.items():
            f = fr[key].omega / (2 * np.pi)
            ax.loglog(f, np.abs(fr[key].complex), label=label)
        ax.set_ylabel(_LABELS[key], fontsize=8)
        ax.set_title({"road->body_acc": "road height -> body acceleration",
                      "road->body_acc_wk": "road height -> ISO 2631-1 Wk-weighted body acceleration",
                      "road->susp_travel":
                      "road height -> suspension travel", "road->tyre_force_dyn": "road height -> dynamic tyre load"}[key],
                     fontsize=8)
        if key == "road->body_acc" and invariant is not None:
            w1, level = invariant
            ax.plot([w1 / (2 * np.pi)], [level], "kx", ms=8, mew=2, label=f"invariant point {w1 / (2 * np.pi):.1f} Hz")
        ax.legend(fontsize=7, loc="lower left")
    axes[-1].set_xlabel("frequency [Hz]")
    return svg(fig)


def time_compare(runs: dict[str, object], signals: list[tuple[str, str, float]], *, title: str, t_max=None,
                 limits: dict | None = None) -> str:
    """Time responses of several runs; ``signals`` are (output name, axis label, scale); ``limits``
    draws dashed +-bounds (in the plotted units) on the named signals."""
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
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title(title, fontsize=9)
    axes[-1].set_xlabel("time [s]")
    return svg(fig)


def tradeoff(rows: list[dict], *, y_max: float = 1.8) -> str:
    """Body acceleration against travel (ratios to passive); marker colour is the tyre-load ratio.

    Designs above ``y_max`` are drawn at the top edge as triangles with their value in the label.
    """
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    tyre = [r["tyre"] for r in rows]
    norm = matplotlib.colors.Normalize(vmin=min(tyre + [0.8]), vmax=max(tyre + [1.4]))
    markers = "osDvPXh*p<>"
    for i, r in enumerate(rows):
        off = r["acc"] > y_max
        label = f"{r['name']} (body acc {r['acc']:.2f}, off the chart)" if off else r["name"]
        ax.scatter([r["travel"]], [min(r["acc"], y_max)], c=[r["tyre"]], cmap="viridis", norm=norm, s=90,
                   edgecolor="k", marker="^" if off else markers[i % len(markers)], zorder=3, label=label)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.axvline(1.0, color="grey", lw=0.8)
    ax.set_ylim(top=y_max * 1.05)
    ax.set_xlabel("RMS suspension travel / passive [-]")
    ax.set_ylabel("RMS body acceleration / passive [-]")
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax,
                 label="RMS dynamic tyre load / passive [-]")
    ax.set_title("ISO 8608 class C at 60 km/h, nonlinear plant (passive at 1, 1)", fontsize=9)
    return svg(fig)


def pareto(sweep: list[dict], choice: dict, *, title: str) -> str:
    """The LQR weight sweep on the linear model (body acc vs travel, colour tyre load), choice marked."""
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
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    return svg(fig)


def loop_shapes(loop: dict, *, eps: float) -> str:
    """``hinf-ls``: gains of the plant G (inner loop closed, v -> body acc), the shaped plant Gs and the
    achieved loop Gs Ks against frequency (SISO, so the singular values are the magnitudes)."""
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    f = loop["f"]
    ax.loglog(f, loop["G"], label="G: inner LQR loop closed, v -> body acc (scaled)")
    ax.loglog(f, loop["Gs"], label="Gs = W2 G W1 (shaped)")
    ax.loglog(f, loop["L"], "--", label=f"achieved loop Gs Ks (eps = {eps:.2f})")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("gain [-]")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("H-infinity loop shaping of the outer loop, 1 kHz sampled (w-plane)", fontsize=9)
    return svg(fig)


def robustness(rob: dict) -> str:
    """Grouped bars: ratios to the (equally perturbed) passive car per robustness case."""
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
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("same controller, perturbed car, against the passive car with the same perturbation", fontsize=9)
    return svg(fig)
