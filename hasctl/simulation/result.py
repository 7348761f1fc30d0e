"""The result of a closed-loop simulation: arrays, metrics, warnings; CSV, NPZ and JSON writers."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..files import write_atomic_with

__all__ = ["SimulationResult"]


def _plain(obj):
    """A JSON-ready copy: numpy arrays and scalars to lists and floats, non-finite floats to None."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, (np.floating, np.integer)):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


@dataclass(frozen=True)
class SimulationResult:
    """A run: ``t`` (N+1), states ``x`` (N+1, n), plant inputs ``u`` (N+1, m; ``u[k]`` held on
    ``[t_k, t_k+1)``), outputs ``y`` (N+1, p); ``metrics`` (:mod:`hasctl.metrics`), ``warnings``
    (numerical or physical trouble met) and ``info`` (engine, timings, seed)."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    y: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    metrics: dict
    warnings: list
    info: dict
    design: str = ""
    road: object = None
    signals: dict = field(default_factory=dict, repr=False)

    def output(self, name: str) -> np.ndarray:
        """One output's samples."""
        return self.y[:, self.output_names.index(name)]

    def state(self, name: str) -> np.ndarray:
        """One state's samples."""
        return self.x[:, self.state_names.index(name)]

    def summary(self) -> dict:
        """JSON-ready metrics, warnings and run information."""
        road = self.road
        return _plain({"design": self.design, "road": getattr(road, "name", None),
                       "speed_kmh": getattr(road, "speed", math.nan) * 3.6,
                       "duration": float(self.t[-1] - self.t[0]), "metrics": self.metrics,
                       "warnings": list(self.warnings), "info": self.info})

    def save(self, directory, *, stem: str = "run") -> list[str]:
        """Write ``STEM.csv`` (time series), ``STEM.npz`` (arrays) and ``STEM.json`` (summary)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        cols = ["t", *self.state_names, *(f"u:{n}" for n in self.input_names), *(f"y:{n}" for n in self.output_names)]
        table = np.column_stack([self.t, self.x, self.u, self.y])
        written = []
        for suffix, writer in ((".csv", lambda p: np.savetxt(p, table, delimiter=",", header=",".join(cols),
                                                             comments="", fmt="%.10g")),
                               (".npz", lambda p: np.savez_compressed(p, t=self.t, x=self.x, u=self.u, y=self.y,
                                                                      state_names=self.state_names,
                                                                      input_names=self.input_names,
                                                                      output_names=self.output_names)),
                               (".json", lambda p: Path(p).write_text(json.dumps(self.summary(), indent=1)))):
            target = d / f"{stem}{suffix}"
            write_atomic_with(target, writer)
            written.append(str(target))
        return written
