"""Errors that hasctl raises for numerical trouble (bad input raises ValueError)."""

from __future__ import annotations

import numpy as np

__all__ = ["SimulationError", "ArgumentError"]


class ArgumentError(ValueError, TypeError):
    """An argument of the wrong kind or value, named in the message (a ValueError, and a TypeError for
    code that catches that for a wrong type)."""


class SimulationError(RuntimeError):
    """An integration failed; carries the simulation ``time`` [s] and the last good ``state``."""

    def __init__(self, message: str, *, time: float, state) -> None:
        super().__init__(f"{message} (t = {time:.6g} s)")
        self.time = time
        self.state = np.asarray(state, float)
