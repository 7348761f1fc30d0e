"""C code generation shared by the simulator's compiled loop and the C export."""

from .carrays import c_array
from .mpc import MPCSources, mpc_sources
from .nmpc import nmpc_sources

__all__ = ["c_array", "MPCSources", "mpc_sources", "nmpc_sources"]
