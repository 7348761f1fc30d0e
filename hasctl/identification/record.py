"""Measured records: a rig's time series in the plant's signal names, checked and converted to SI on load.

A record file is a CSV whose first line names its columns as ``name [unit]``::

    time [s],valve_command [-],p_a [bar],susp_travel [mm],body_acc [m/s^2]

or an NPZ whose arrays are keyed the same way (``np.savez(path, **{"time [s]": t, "p_a [Pa]": p})``).
``time`` is required, as is ``valve_command`` (the command the valve was given: the fit needs the input);
every other column is a plant output (:attr:`HydraulicSuspension.output_names`) or the other input,
``road_velocity``.  A rig whose ground does not move records no ``road_velocity``: it is then taken as
zero, and the record says so in :attr:`Record.notes`.  Units are converted to SI by
:data:`hasctl.model.units.UNITS`; a unit of the wrong kind is an error.

The time grid must be strictly increasing and uniform (within 1 % of its median step): the fit holds the
inputs over each sample, as a data logger's zero-order hold does.  A NaN (a dropped sample) is an error
naming the signal and where the gap starts: cut the record or fill the gap before fitting.

Examples
--------
>>> import numpy as np, tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "rig.csv"
>>> t = np.arange(20) * 1e-3
>>> write_record(path, t, {"valve_command": np.zeros(20), "p_a": np.full(20, 5.5e6)}, units={"p_a": "bar"})
>>> rec = load_record(path)
>>> float(rec.signals["p_a"][0]), rec.dt, rec.measured
(5500000.0, 0.001, ('p_a',))
>>> rec.notes[0]
'road_velocity not recorded: taken as zero (a rig whose ground does not move)'
"""

from __future__ import annotations

import csv
import io
import math
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..files import write_atomic, write_atomic_with
from ..model.hydraulic import HydraulicSuspension
from ..model.units import si_factor, si_unit

__all__ = ["Record", "load_record", "write_record", "record_from_arrays", "SIGNALS_IN", "SIGNALS_OUT", "DEVIATION"]

#: the inputs a record may carry (``valve_command`` is required)
SIGNALS_IN: tuple[str, ...] = HydraulicSuspension.input_names
#: the outputs a record may carry (each a plant output)
SIGNALS_OUT: tuple[str, ...] = tuple(name for name, _, _ in HydraulicSuspension._outputs)
#: output -> whether the plant gives it as a deviation from its rest value (a sensor whose zero a rig sets)
DEVIATION: dict[str, bool] = {name: dev for name, _, dev in HydraulicSuspension._outputs}
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\[\s*([^\]]*?)\s*\]\s*$")


@dataclass(frozen=True)
class Record:
    """One experiment: a uniform time grid, the inputs and the measured outputs, all SI.

    Attributes
    ----------
    t : ndarray (N,)
        Time [s], uniform.
    signals : dict
        Signal name -> ndarray (N,) in SI: ``valve_command``, ``road_velocity`` and the measured outputs.
    measured : tuple of str
        The recorded plant outputs, in the order of :data:`SIGNALS_OUT`.
    name : str
        Where it came from (the file's stem).
    notes : tuple of str
        What the loader assumed (a signal taken as zero).
    """

    t: np.ndarray
    signals: dict
    measured: tuple[str, ...]
    name: str = "record"
    notes: tuple[str, ...] = field(default=())

    @property
    def dt(self) -> float:
        """The sample time [s]."""
        return float(np.round(np.median(np.diff(self.t)), 12))

    @property
    def inputs(self) -> np.ndarray:
        """``(N, 2)``: the plant's inputs in the order of :data:`SIGNALS_IN`."""
        return np.column_stack([self.signals[n] for n in SIGNALS_IN])

    @property
    def outputs(self) -> np.ndarray:
        """``(N, len(measured))``: the measured outputs."""
        return np.column_stack([self.signals[n] for n in self.measured])


def record_from_arrays(t, signals: dict, *, name: str = "record") -> Record:
    """A checked :class:`Record` from arrays already in SI (module docstring: what is checked)."""
    t = np.asarray(t, float)
    if t.ndim != 1 or len(t) < 10:
        raise ValueError(f"record {name}: time must be one column of at least 10 samples, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"record {name}: time has NaN or infinite values")
    d = np.diff(t)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise ValueError(f"record {name}: time is not strictly increasing at sample {k + 1} "
                         f"(t = {t[k + 1]:.6g} s after {t[k]:.6g} s)")
    med = float(np.median(d))
    if np.max(np.abs(d - med)) > 0.01 * med:
        raise ValueError(f"record {name}: the time steps vary from {d.min() * 1e3:.4g} ms to {d.max() * 1e3:.4g} ms; "
                         f"resample to a uniform rate")
    unknown = [k for k in signals if k not in SIGNALS_IN + SIGNALS_OUT]
    if unknown:
        raise ValueError(f"record {name}: {unknown[0]!r} is not a signal of the plant; allowed: "
                         f"{', '.join(SIGNALS_IN + SIGNALS_OUT)}")
    if "valve_command" not in signals:
        raise ValueError(f"record {name}: no valve_command column; the fit needs the command the valve was given")
    out, notes = {}, []
    for key, v in signals.items():
        v = np.asarray(v, float)
        if v.shape != t.shape:
            raise ValueError(f"record {name}: {key} has {v.size} samples, time has {t.size}")
        bad = ~np.isfinite(v)
        if bad.any():
            k = int(np.argmax(bad))
            raise ValueError(f"record {name}: {key} has {int(bad.sum())} NaN or infinite samples, the first at "
                             f"t = {t[k]:.6g} s; cut the record or fill the gap")
        out[key] = v
    if np.max(np.abs(out["valve_command"])) > 1.0 + 1e-12:
        raise ValueError(f"record {name}: valve_command reaches {np.max(np.abs(out['valve_command'])):.4g}; "
                         f"the command is a fraction of the spool stroke, within [-1, 1]")
    if "road_velocity" not in out:
        out["road_velocity"] = np.zeros_like(t)
        notes.append("road_velocity not recorded: taken as zero (a rig whose ground does not move)")
    measured = tuple(n for n in SIGNALS_OUT if n in out)
    if not measured:
        raise ValueError(f"record {name}: no measured output; record at least one of {', '.join(SIGNALS_OUT)}")
    return Record(t=t, signals=out, measured=measured, name=name, notes=tuple(notes))


def _columns(header: list[str], name: str) -> list[tuple[str, str]]:
    cols = []
    for i, h in enumerate(header):
        m = _HEADER.match(h)
        if not m:
            raise ValueError(f"record {name}: column {i + 1} {h.strip()!r} has no unit; write it as 'name [unit]', "
                             f"e.g. 'p_a [Pa]'")
        cols.append((m.group(1), m.group(2)))
    names = [c for c, _ in cols]
    dup = [c for c in names if names.count(c) > 1]
    if dup:
        raise ValueError(f"record {name}: column {dup[0]!r} appears twice")
    if "time" not in names:
        raise ValueError(f"record {name}: no 'time [s]' column")
    if "valve_command" not in names:
        raise ValueError(f"record {name}: no valve_command column; the fit needs the command the valve was given")
    for c, u in cols:
        if c != "time" and c not in SIGNALS_IN + SIGNALS_OUT:
            raise ValueError(f"record {name}: {c!r} is not a signal of the plant; allowed: "
                             f"{', '.join(SIGNALS_IN + SIGNALS_OUT)}")
        try:
            si_factor(c, u)
        except ValueError as exc:
            raise ValueError(f"record {name}: {exc}") from None
    return cols


def load_record(path) -> Record:
    """Read a CSV or NPZ record (module docstring), check it and convert it to SI.

    Raises
    ------
    ValueError
        One line naming what is wrong: an unreadable file, a column without a unit, an unknown signal or
        unit, a missing ``time`` or ``valve_command``, a non-numeric cell, NaN, time that is not strictly
        increasing or not uniform.
    """
    path = Path(path)
    name = path.stem
    if not path.is_file():
        raise ValueError(f"record {path}: no such file")
    if path.suffix.lower() == ".npz":
        try:
            z = np.load(path, allow_pickle=False)
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise ValueError("one array, not an archive of named columns")
            with z:
                raw = {k: np.asarray(z[k], float).ravel() for k in z.files}
        except (OSError, ValueError, EOFError, TypeError, zipfile.BadZipFile) as exc:
            raise ValueError(f"record {path}: not a readable NPZ of numeric arrays ({str(exc).splitlines()[0]})") \
                from None
        cols = _columns(list(raw), name)
        data = {c: raw[k] for (c, _), k in zip(cols, raw)}
    elif path.suffix.lower() == ".csv":
        try:
            text = path.read_text(encoding="utf-8-sig", errors="replace")
        except OSError as exc:
            raise ValueError(f"record {path}: cannot read it ({exc.strerror or exc})") from None
        rows = list(csv.reader(io.StringIO(text)))
        rows = [r for r in rows if r and any(cell.strip() for cell in r)]
        if len(rows) < 2:
            raise ValueError(f"record {path}: no data rows under the header")
        cols = _columns(rows[0], name)
        values = np.empty((len(rows) - 1, len(cols)))
        for i, r in enumerate(rows[1:]):
            if len(r) != len(cols):
                raise ValueError(f"record {path}: line {i + 2} has {len(r)} cells, the header {len(cols)}")
            for j, cell in enumerate(r):
                try:
                    values[i, j] = float(cell) if cell.strip() else math.nan
                except ValueError:
                    raise ValueError(f"record {path}: line {i + 2}, column {cols[j][0]}: {cell.strip()!r} is not a "
                                     f"number") from None
        data = {c: values[:, j] for j, (c, _) in enumerate(cols)}
    else:
        raise ValueError(f"record {path}: the suffix {path.suffix!r} is not one of .csv, .npz")
    si = {c: data[c] * si_factor(c, u) for c, u in cols}
    t = si.pop("time")
    return record_from_arrays(t, si, name=name)


def write_record(path, t, signals: dict, *, units: dict | None = None) -> None:
    """Write a record as CSV (or NPZ, by the suffix) with ``name [unit]`` columns, atomically.

    ``signals`` are SI; ``units`` (name -> unit) writes a column in another unit of its kind.
    """
    path = Path(path)
    units = dict(units or {})
    unknown = [k for k in signals if k not in SIGNALS_IN + SIGNALS_OUT]
    if unknown:
        raise ValueError(f"write_record: {unknown[0]!r} is not a signal of the plant; allowed: "
                         f"{', '.join(SIGNALS_IN + SIGNALS_OUT)}")
    names = ["time", *signals]
    cols = [np.asarray(t, float)] + [np.asarray(v, float) for v in signals.values()]
    unit = [units.get(n, "s" if n == "time" else si_unit(n)) for n in names]
    cols = [c / si_factor(n, u) for c, n, u in zip(cols, names, unit)]
    header = [f"{n} [{u}]" for n, u in zip(names, unit)]
    if path.suffix.lower() == ".npz":
        write_atomic_with(path, lambda tmp: np.savez(tmp, **dict(zip(header, cols))))
        return
    if path.suffix.lower() != ".csv":
        raise ValueError(f"record {path}: the suffix {path.suffix!r} is not one of .csv, .npz")
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    np.savetxt(buf, np.column_stack(cols), delimiter=",", fmt="%.10g")
    write_atomic(path, buf.getvalue())
