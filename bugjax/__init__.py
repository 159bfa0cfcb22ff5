"""bugjax: bug algorithms for robot navigation on MuJoCo physics, vmapped in JAX."""

__version__ = "0.1.0"
