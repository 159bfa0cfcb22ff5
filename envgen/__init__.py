"""Procedural indoor arena generator (McGuire et al. 2019, Appendix B) with MJCF/PNG/JSON/mesh writers.

Main entry points: ``envgen.spec.ArenaSpec`` (parameters), ``envgen.arena.Arena`` and
``envgen.arena.from_boxes`` (hand-made arenas), ``envgen.io_json`` (the arena JSON format),
``envgen.mjcf.arena_to_mjcf`` (MJCF with the robot). Errors are ``envgen.errors.ArenaError``.
"""

from envgen.arena import Arena, from_boxes, from_grid
from envgen.errors import ArenaError
from envgen.spec import ArenaSpec

__all__ = ["Arena", "ArenaError", "ArenaSpec", "from_boxes", "from_grid"]
