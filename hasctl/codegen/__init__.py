"""C code generation shared by the simulator's compiled loop and the C export."""

from .carrays import c_array, monitor_c
from .mpc import MPCSources, mpc_sources
from .nmpc import nmpc_sources

__all__ = ["c_array", "monitor_c", "MPCSources", "mpc_sources", "nmpc_sources"]
