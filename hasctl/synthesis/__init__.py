"""Controller synthesis on the exact linear models (LQR; H-infinity loop shaping and MPC to come)."""

from .lqr import bryson_lqr

__all__ = ["bryson_lqr"]
