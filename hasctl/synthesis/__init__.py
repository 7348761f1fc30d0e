"""Controller synthesis on the exact linear models, and linear analysis of a design."""

from .analysis import closed_loop, discretize
from .lqr import bryson_lqr

__all__ = ["bryson_lqr", "closed_loop", "discretize"]
