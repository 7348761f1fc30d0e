"""Reproduce the seed thesis' transients (Figs 21-26, 30-35 and 62-67).

The seed started its models from unstretched springs with the road at rest (its figures are
consistent with zero road input; Table 10's 60 km/h is a vehicle speed).  What it plotted is the
car settling under gravity: the sprung mass "drifts" to -m_s g / k_s - (m_s + m_u) g / k_t = -0.187 m,
the static deflection, which the seed read as an error for a controller to fix (8.1.2.1).  Here the
same release runs on the passive car, on the hydraulic plant (valve at null, supply charged, chambers
at their equilibrium pressures) and on the ideal-force car with a constant force inferred from the
seed's quoted numbers (seed 5.3).

Quoted numbers come from the seed's text, read off its plots to one or two digits, so a value
"reproduces" when it is within 25 % (or 0.01 in the quoted unit) of the quote.

Examples
--------
>>> out = reproduce_seed(duration=6.0)
>>> round(out["passive_drop"]["sprung_disp_final"], 3)      # the static deflection
-0.187
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.parameters import Parameters, thesis
from ..model import HydraulicSuspension, IdealForceSuspension, PassiveSuspension
from ..simulation.openloop import OpenLoopResult, simulate_open_loop

__all__ = ["SEED_QUOTES", "reproduce_seed", "drop_summary", "infer_seed_force", "format_report", "plot_runs"]

KEYS = ("sprung_disp_min", "sprung_disp_final", "unsprung_disp_min", "unsprung_disp_final",
        "sprung_acc_min", "sprung_acc_max", "sprung_vel_min", "sprung_vel_max",
        "unsprung_acc_min", "unsprung_acc_max", "unsprung_vel_min", "unsprung_vel_max")

#: What the seed's text says of each figure (SI, up positive), with the figure it describes.
SEED_QUOTES = {
    "passive_drop": {
        "sprung_acc_max": (6.0, "Fig 21"), "sprung_acc_min": (-10.0, "Fig 21"),
        "sprung_vel_min": (-1.0, "Fig 22"), "sprung_vel_max": (0.6, "Fig 22"),
        "sprung_disp_min": (-0.3, "Fig 23"), "sprung_disp_final": (-0.2, "Fig 23"),
        "unsprung_acc_min": (-10.0, "Fig 24"), "unsprung_acc_max": (5.0, "Fig 24"),
        "unsprung_vel_min": (-0.2, "Fig 25"), "unsprung_vel_max": (0.05, "Fig 25"),
        "unsprung_disp_min": (-0.03, "Fig 26"), "unsprung_disp_final": (-0.02, "Fig 26"),
    },
    "ideal_force": {
        "sprung_acc_max": (4.0, "Fig 30"), "sprung_acc_min": (-1.0, "Fig 30"),
        "sprung_vel_max": (0.25, "Fig 31"), "sprung_vel_min": (-0.15, "Fig 31"),
        "sprung_disp_max": (0.07, "Fig 32"), "sprung_disp_final": (0.045, "Fig 32"),
        "unsprung_acc_max": (50.0, "Fig 33"), "unsprung_acc_min": (-70.0, "Fig 33"),
        "unsprung_vel_max": (0.8, "Fig 34"), "unsprung_vel_min": (-1.1, "Fig 34"),
        "unsprung_disp_min": (-0.035, "Fig 35"), "unsprung_disp_final": (-0.02, "Fig 35"),
    },
    "hydraulic_drop": {
        "sprung_acc_max": (6.0, "Fig 62"), "sprung_acc_min": (-10.0, "Fig 62"),
        "sprung_vel_min": (-10.0, "Fig 63 (sic: '-10 m/sec')"),
        "sprung_disp_min": (-0.3, "Fig 64"), "sprung_disp_final": (-0.2, "Fig 64"),
        "unsprung_acc_max": (5.5, "Fig 65"), "unsprung_acc_min": (-10.0, "Fig 65"),
        "unsprung_vel_max": (0.05, "Fig 66"), "unsprung_vel_min": (-0.2, "Fig 66"),
    },
}


def drop_summary(res: OpenLoopResult, *, accelerations: tuple[np.ndarray, np.ndarray]) -> dict:
    """Extremes and final values of a release, positions from the unstretched configuration."""
    zu = res.state("tyre_ext")
    zs = zu + res.state("spring_ext")
    acc_s, acc_u = accelerations
    series = {"sprung_disp": zs, "unsprung_disp": zu, "sprung_acc": acc_s, "unsprung_acc": acc_u,
              "sprung_vel": res.state("v_body"), "unsprung_vel": res.state("v_wheel")}
    out = {}
    for k, v in series.items():
        out[f"{k}_min"], out[f"{k}_max"], out[f"{k}_final"] = float(v.min()), float(v.max()), float(v[-1])
    return out


def _release(plant, x0, duration, dt, u_const):
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    u = np.tile(np.asarray(u_const, float), (len(t), 1))
    res = simulate_open_loop(plant, t=t, u=u, x0=x0, rtol=1e-9, atol=1e-11)
    sig = plant.signals.map(len(t))(res.x.T, res.u.T)
    sig = np.asarray(sig)
    acc = (sig[plant.signal_names.index("body_acc")], sig[plant.signal_names.index("wheel_acc")])
    return res, acc


def infer_seed_force(params: Parameters) -> float:
    """The constant actuator force of seed 5.3 from its resting body position (Fig 32: +0.045 m).

    At rest ``k_s (z_s - z_u) = F - m_s g`` with ``z_u = -(m_s + m_u) g / k_t``.
    """
    z_s = SEED_QUOTES["ideal_force"]["sprung_disp_final"][0]
    z_u = -(params.sprung_mass + params.unsprung_mass) * params.gravity / params.tyre_stiffness
    return params.sprung_mass * params.gravity + params.spring_stiffness * (z_s - z_u)


def reproduce_seed(params: Parameters | None = None, *, duration: float = 10.0, dt: float = 1e-3,
                   keep: bool = False) -> dict:
    """Run the seed's three releases; return summaries, the inferred force and the comparison.

    With ``keep=True`` the trajectories are returned too, under ``"runs"`` (for plots).
    """
    params = params or thesis()
    # The seed's tyre is linear (it pulls as well as pushes): keep it so for the comparison.
    # The seed's passive and ideal-force cars (5.2, 5.3) have no cylinder: their body is the sprung mass alone.
    bare = replace(params, piston_mass=0.0)
    passive = PassiveSuspension(bare, tyre_contact="bilateral")
    hyd = HydraulicSuspension(params, tyre_contact="bilateral")
    ideal = IdealForceSuspension(bare, tyre_contact="bilateral")
    force = infer_seed_force(params)
    x_mech = np.zeros(4)
    runs = {
        "passive_drop": _release(passive, x_mech, duration, dt, [0.0]),
        "hydraulic_drop": _release(hyd, np.r_[x_mech, hyd.reference.x[4:]], duration, dt, [0.0, 0.0]),
        "ideal_force": _release(ideal, x_mech, duration, dt, [force, 0.0]),
    }
    out: dict = {k: drop_summary(r, accelerations=a) for k, (r, a) in runs.items()}
    out["ideal_force"]["force"] = force
    hres = runs["hydraulic_drop"][0]
    out["hydraulic_drop"]["p_a_max"] = float(hres.output("p_a").max())
    out["hydraulic_drop"]["p_b_min"] = float(hres.output("p_b").min())
    out["static_deflection"] = {
        "sprung_disp": passive.reference.state("spring_ext") + passive.reference.state("tyre_ext"),
        "unsprung_disp": passive.reference.state("tyre_ext"),
        "formula": "z_s = -m_s g/k_s - (m_s+m_u) g/k_t, z_u = -(m_s+m_u) g/k_t"}
    out["comparison"] = _compare(out)
    out["duration"] = duration
    if keep:
        out["runs"] = runs
    return out


def _compare(out: dict) -> list[dict]:
    rows = []
    for case, quotes in SEED_QUOTES.items():
        for key, (quoted, fig) in quotes.items():
            ours = out[case][key]
            ok = abs(ours - quoted) <= max(0.25 * abs(quoted), 0.01 * _unit_floor(key))
            rows.append({"case": case, "quantity": key, "figure": fig, "seed": quoted, "hasctl": ours,
                         "reproduced": bool(ok)})
    return rows


def _unit_floor(key: str) -> float:
    return 1.0 if "acc" in key else 0.1 if "vel" in key else 0.01


_WHY = {
    "passive_drop": "released from unstretched springs, the car settles at its static deflection",
    "hydraulic_drop": "a centred valve locks the oil in the cylinder: the car creeps down through "
                      "the leakage paths without the passive overshoot, to the same static deflection",
    "ideal_force": "a constant force of {force:.0f} N (inferred from Fig 32's rest at +0.045 m) "
                   "lifts the body above its free position",
}


def format_report(out: dict) -> str:
    """Human-readable comparison of the seed's quotes with hasctl's results."""
    lines = ["Seed thesis transients reproduced (release from unstretched springs, road at rest)", ""]
    for case in SEED_QUOTES:
        why = _WHY[case].format(force=out["ideal_force"]["force"])
        lines.append(f"{case}: {why}")
        lines.append(f"  {'quantity':22s} {'figure':28s} {'seed':>9s} {'hasctl':>9s}  reproduced")
        for r in (r for r in out["comparison"] if r["case"] == case):
            lines.append(f"  {r['quantity']:22s} {r['figure']:28s} {r['seed']:9.3g} {r['hasctl']:9.3g}  "
                         f"{'yes' if r['reproduced'] else 'NO'}")
        lines.append("")
    sd = out["static_deflection"]
    lines += [
        f"Why the seed saw an 'error' (8.1.2.1): the body's rest at {sd['sprung_disp']:.3f} m and the "
        f"wheel's at {sd['unsprung_disp']:.4f} m are the",
        f"static deflection under gravity, {sd['formula']}. Every model started from unstretched",
        "springs shows it; simulations in hasctl start from the equilibrium instead.",
        "The hydraulic model here has a working valve and a hydraulic lock, so its release differs from",
        "the seed's Figs 62-67, which repeat the passive transient (the seed's actuator never acted).",
    ]
    return "\n".join(lines)


def plot_runs(out: dict, directory) -> list[str]:
    """Write the seed's figure set (accelerations, velocities, displacements) as PNG files."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pathlib import Path

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    files = []
    labels = {"passive_drop": "passive (Figs 21-26)", "hydraulic_drop": "hydraulic, valve at null (Figs 62-67)",
              "ideal_force": f"ideal force {out['ideal_force']['force']:.0f} N (Figs 30-35)"}
    rows = [("sprung_acc", "body acceleration [m/s²]"), ("sprung_vel", "body velocity [m/s]"),
            ("sprung_disp", "body position [m]"), ("unsprung_acc", "wheel acceleration [m/s²]"),
            ("unsprung_vel", "wheel velocity [m/s]"), ("unsprung_disp", "wheel position [m]")]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for (case, (res, acc)) in out["runs"].items():
        zu = res.state("tyre_ext")
        data = {"sprung_acc": acc[0], "unsprung_acc": acc[1], "sprung_vel": res.state("v_body"),
                "unsprung_vel": res.state("v_wheel"), "sprung_disp": zu + res.state("spring_ext"),
                "unsprung_disp": zu}
        for k, (key, label) in enumerate(rows):
            ax = axes[k % 3, k // 3]
            ax.plot(res.t, data[key], label=labels[case])
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Release from unstretched springs under gravity, road at rest (seed scenario)")
    fig.tight_layout()
    path = directory / "seed_release.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    files.append(str(path))
    return files
