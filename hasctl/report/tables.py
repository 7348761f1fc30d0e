"""The tables of a design page as rows of strings: labelled, with units and sensible digits.

Nothing here prints a Python repr: a dict becomes a row per entry, a settings dataclass a row per
field, a number is shown with four significant digits, a missing value as "—" with the reason in
the cell's ``title`` (and a footnote), round-off in the operating point as 0.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..model.parameters import Parameters, changed_fields, field_info, show_value

__all__ = ["fmt", "state_unit", "param_rows", "op_rows", "mode_rows", "design_rows", "metric_cell",
           "SIGNAL_UNITS", "DASH"]

DASH = "—"
#: units of the signals that design data names (limits, noise levels)
SIGNAL_UNITS = {"body_acc": "m/s²", "susp_travel": "m", "tyre_force_dyn": "N", "p_a": "Pa", "p_b": "Pa",
                "p_supply": "Pa", "spool_pos": "-", "spool": "-", "susp_vel": "m/s", "body_vel": "m/s",
                "actuator_force": "N", "valve_command": "-"}
#: |x| below this fraction of the state's scale is round-off and shown as 0
ROUND_OFF = 1e-9


def fmt(v, digits: int = 4) -> str:
    """A value for a table cell: numbers with ``digits`` significant digits, "—" for NaN or None."""
    if v is None:
        return DASH
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return DASH if math.isnan(v) else f"{float(v):.{digits}g}"
    return str(v)


def state_unit(name: str) -> str:
    """The SI unit of a plant state, from its name (``*_ext`` m, ``v_*`` m/s, ``p_*`` Pa, ``q_*`` m^3/s)."""
    if name.endswith("_ext"):
        return "m"
    if name.startswith("v_"):
        return "m/s"
    if name.startswith("p_"):
        return "Pa"
    if name.startswith("q_"):
        return "m^3/s"
    return "-"


def param_rows(params: Parameters) -> list[dict]:
    """The parameter table: a row per field with the value's own source and note (for a field this set
    changed, where its value comes from, not the thesis source beside another value)."""
    changed = changed_fields(params)
    rows = []
    for f in dataclasses.fields(params):
        if f.name == "name":
            continue
        info = field_info(f.name, params)
        was = info.get("thesis_value")
        rows.append({"name": f.name, "value": show_value(getattr(params, f.name)), "unit": info["unit"],
                     "source": info["source"], "note": info["note"], "changed": f.name in changed,
                     "was": None if was is None else show_value(was)})
    return rows


def op_rows(plant) -> list[dict]:
    """The operating point: state, value (round-off below ``ROUND_OFF`` of the state's scale as 0), unit."""
    x = plant.reference.as_dict()["x"]
    scale = dict(zip(plant.state_names, plant.state_scale))
    rows = []
    for k, v in x.items():
        zero = abs(v) < ROUND_OFF * abs(scale.get(k, 1.0))
        rows.append({"name": k, "value": "0" if zero else f"{v:.6g}", "unit": state_unit(k)})
    return rows


def mode_rows(modes) -> list[dict]:
    """The modes of :func:`hasctl.modal_analysis` (complex pairs once), named as it names them."""
    rows = []
    for m in modes:
        if m.imag < 0:
            continue
        top = ", ".join(f"{k} {v:.2f}" for k, v in list(m.participation.items())[:2])
        pole = f"{m.real:.4g} ± {abs(m.imag):.4g}j" if m.imag else f"{m.real:.4g}"
        rows.append({"name": m.name, "f": f"{m.wn_hz:.4g}", "zeta": f"{m.zeta:.3g}" if m.imag else "1 (real)",
                     "pole": pole, "participation": top})
    return rows


_NAN_WHY = {"spool_saturation_fraction": "no valve", "min_chamber_pressure": "no hydraulic chambers"}


def metric_cell(key: str, value, ratio) -> dict:
    """A metric's value and ratio cells; a NaN is "—" with the reason as ``why``."""
    nan = isinstance(value, float) and math.isnan(value)
    why = (_NAN_WHY.get(key, "not defined for this run") if nan else "")
    return {"value": DASH if nan else fmt(value), "ratio": f"{ratio:.3f}" if ratio is not None and
            math.isfinite(ratio) else "", "why": why}


# --- power ---------------------------------------------------------------------------------------------
#: the power account's rows on a design's page (:mod:`hasctl.model.power`): metric stem, what it is
POWER_ACCOUNT = (
    ("pump_power", "pump: shaft power (what the relief dumps included)"),
    ("relief_loss", "relief valve: the pump flow the circuit does not take"),
    ("valve_loss", "spool valve: throttling at the metering edges"),
    ("leakage_loss", "piston seal and bypass leakage"),
    ("line_loss", "line friction"),
    ("hydraulic_storage_rate", "stored in the oil, the accumulator's gas and the lines"),
    ("actuator_power", "actuator: mechanical power into the car"),
)
#: the power metrics the account shows (the generic metrics table leaves them out)
POWER_METRICS = frozenset({f"{k}_{s}" for k, _ in POWER_ACCOUNT for s in ("mean", "peak")}
                          | {"accumulator_energy_in", "accumulator_energy_out", "relief_flow_mean",
                             "power_balance_error"}) - {"pump_power_mean", "actuator_power_mean"}


def power_rows(metrics: dict) -> list[dict]:
    """The account of one run's ``metrics``: mean and peak [kW] and the share of the pump's mean power."""
    def num(x: float, digits: int) -> str:          # no "-0.000" for a term that rounds to zero
        text = f"{x:.{digits}f}"
        return text[1:] if text.startswith("-") and float(text) == 0.0 else text

    pump = metrics["pump_power_mean"]
    rows = []
    for key, label in POWER_ACCOUNT:
        mean, peak = metrics[f"{key}_mean"], metrics.get(f"{key}_peak")
        rows.append({"key": key, "label": label, "mean": num(mean / 1e3, 3),
                     "peak": DASH if peak is None else num(peak / 1e3, 3),
                     "share": f"{num(100 * mean / pump, 1)} %" if pump else DASH})
    return rows


# --- design data -----------------------------------------------------------------------------------
#: what a key of ``controller.info`` / ``design.details`` is: (label, unit) -- unit "signal" takes the
#: unit of each entry's signal, "command" the unit of the plant's command
_KEYS = {
    "limits": ("Bryson scale (largest acceptable value)", "signal"),
    "command_limit": ("Bryson scale of the command", "command"),
    "closed_loop_spectral_radius": ("closed-loop spectral radius (discrete, below 1 is stable)", "-"),
    "design_states": ("states of the design model", ""),
    "sensor_noise": ("sensor noise std (added in simulations)", "signal"),
    "filter_noise": ("noise std the Kalman filter assumes", "signal"),
    "filter_model": ("model of the Kalman filter", ""),
    "road_class": ("design road: ISO 8608 class", ""),
    "design_speed": ("design speed", "km/h"),
    "c_sky": ("skyhook damping coefficient", "N s/m"),
    "force_gain": ("force-loop gain (command per newton of force error)", "1/N"),
    "flow_feedforward": ("flow feed-forward gain", "-"),
    "gamma_min": ("optimal H-infinity norm gamma_min", "-"),
    "gamma": ("gamma of the synthesis (factor x gamma_min)", "-"),
    "emax": ("largest possible stability margin 1/gamma_min", "-"),
    "eps_full": ("stability margin eps, full-order controller", "-"),
    "eps": ("stability margin eps, reduced controller", "-"),
    "order_full": ("controller order before reduction", "states"),
    "order": ("controller order", "states"),
    "crossover_hz": ("crossover of the achieved loop Gs Ks above f_low (none: it does not fall through 1 there)",
                     "Hz"),
    "shaped_crossover_hz": ("crossover of the shaped plant Gs above f_low", "Hz"),
    "ts": ("controller sample time", "s"),
    "horizon": ("prediction horizon", "samples"),
    "preview_s": ("road preview", "s"),
    "substeps": ("model substeps per sample", ""),
    "model": ("prediction model", ""),
}
#: counters a run updates (shown with the run's results, not as design data) and what the page plots
_SKIP = {"fallbacks", "solves", "solve_times", "iterations", "kkt_max", "active_travel", "tripped_at", "loop"}
_MARGINS = {"disk_margin": ("disk margin", "-"), "gain_margin_db": ("gain margin", "dB"),
            "phase_margin_deg": ("phase margin", "deg")}


def _setting_unit(name: str) -> str:
    if name.startswith("f_"):
        return "Hz"
    if name in ("ts", "time_budget", "preview_tail") or name.endswith("_s"):
        return "s"
    if name == "travel_budget":
        return "m"
    if name == "horizon":
        return "samples"
    return {"k_acc": "1/(m/s²)", "k_travel": "1/mm", "inner_command_limit": "-", "factor": "-",
            "tyre_margin": "-"}.get(name, "")


def _entries(label: str, value, unit: str, command_unit: str) -> tuple[list[dict], list[str]]:
    """Rows for one value, and what could not be shown."""
    u = command_unit if unit == "command" else unit
    if isinstance(value, dict):
        if value and all(isinstance(v, dict) for v in value.values()):   # margins per loop
            rows = []
            for loop, d in value.items():
                for k, v in d.items():
                    lab, un = _MARGINS.get(k, (k, ""))
                    rows.append({"label": f"{label}: {lab}, {loop}", "value": fmt(v, 3), "unit": un})
            return rows, []
        rows = []
        for k, v in value.items():
            un = SIGNAL_UNITS.get(k, "") if unit == "signal" else _setting_unit(k) if unit == "setting" else u
            rows.append({"label": f"{label}: {k}", "value": fmt(v), "unit": un})
        return rows, []
    if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
        return [{"label": label, "value": ", ".join(value), "unit": u}], []
    if isinstance(value, (list, tuple)) and len(value) <= 6 and all(isinstance(v, (int, float)) for v in value):
        return [{"label": label, "value": ", ".join(fmt(v) for v in value), "unit": u}], []
    if value is None:               # a setting that is off
        return [{"label": label, "value": "none", "unit": ""}], []
    if isinstance(value, (str, int, float, bool, np.integer, np.floating)):
        return [{"label": label, "value": fmt(value), "unit": u}], []
    return [], [label]


def design_rows(design, plant=None) -> dict:
    """The "Design data" table of a design: ``rows`` (label, value, unit) from ``controller.info`` and
    ``design.details`` (details win where both have a key), ``not_shown`` (matrices, models).

    Keys the catalogue uses get a label and unit; any other key is shown under its own name.
    """
    info = dict(getattr(design.controller, "info", None) or {})
    inner = getattr(design.controller, "inner", None)
    if inner is not None:           # a supervisor around a controller: the inner one's data too
        info = {**(getattr(inner, "info", None) or {}), **info}
    info.update(design.details)
    command = plant.input_names[0] if plant is not None and plant.input_names else ""
    command_unit = "N" if command == "actuator_force" else "-"
    rows, not_shown = [], []
    for key, value in info.items():
        if key in _SKIP:
            continue
        if key == "supervisor" and isinstance(value, dict):
            dt = design.controller.dt
            rows.append({"label": "supervisor: trips when the supply pressure stays below",
                         "value": fmt(value.get("supply_threshold_pa", 0.0) / 1e6), "unit": "MPa"})
            rows.append({"label": "supervisor: or the spool leaves its expected path by more than",
                         "value": fmt(value.get("spool_tolerance")), "unit": "of the stroke"})
            rows.append({"label": "supervisor: or the pump speed stays below",
                         "value": fmt(value.get("pump_threshold_rad_s", 0.0) * 30 / np.pi), "unit": "rpm"})
            rows.append({"label": "supervisor: for at least", "value": fmt(value.get("supply_confirm_samples", 0) * dt),
                         "unit": "s"})
            rows.append({"label": "supervisor: a motion sensor frozen for", "value":
                         fmt(value.get("frozen_samples", 0) * dt), "unit": "s"})
            rows.append({"label": "supervisor: then commands (valve centred, fail-safe valve released)",
                         "value": fmt(value.get("safe_command")), "unit": command_unit})
            continue
        if key == "design_speed" and isinstance(value, (int, float)):
            rows.append({"label": _KEYS[key][0], "value": fmt(value * 3.6, 3), "unit": "km/h"})
            continue
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            for f in dataclasses.fields(value):
                r, n = _entries(f"setting {f.name}", getattr(value, f.name), _setting_unit(f.name), command_unit)
                if isinstance(getattr(value, f.name), dict):
                    r, n = _entries(f"setting {f.name}", getattr(value, f.name), "signal", command_unit)
                rows += r
                not_shown += n
            continue
        label, unit = _KEYS.get(key, (key.replace("_", " "), ""))
        r, n = _entries(label, value, unit, command_unit)
        rows += r
        not_shown += [key] if n else []
    seen, unique = set(), []
    for r in rows:                  # info and details often repeat a value
        if r["label"] not in seen:
            seen.add(r["label"])
            unique.append(r)
    return {"rows": unique, "not_shown": not_shown}
