"""bugjax: bug algorithms for robot navigation on MuJoCo physics, vmapped in JAX."""

from bugjax._src import __version__

__all__ = ["__version__"]
