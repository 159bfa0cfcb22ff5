"""ArenaSpec: every parameter of the corridor-agent arena generator, with the study's defaults.

Defaults follow McGuire et al. 2019, Appendix B, and the study code as summarised in DESIGN.md
section 2. Lengths are metres, the world frame is x right, y up, and the arena square is centred
on the world origin.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass

from envgen.errors import ArenaError

_EPS = 1e-9


@dataclass(frozen=True)
class ArenaSpec:
    """Parameters of one arena family (generated, hand-made or imported).

    Generator geometry
        size: side of the square arena (m); the arena spans [-size/2, size/2] in x and y.
        cell_size: side of one corridor-agent cell (m); ``size / cell_size`` cells per side (7).
        resolution: side of one occupancy cell (m); ``size / resolution`` cells per side (140).
    Corridor agents (two, starting in the start and target cells with uniform random headings)
        p_straight, p_left, p_right: per-tick probabilities of going straight / turning left /
            turning right before moving one cell (must sum to 1). An agent facing the arena edge
            turns instead (left or right with equal odds, or back in a corner).
        corridor_fraction: agents walk until the corridor cells are more than this fraction of
            all cells.
        max_agent_ticks: ticks after which an unfinished walk is redrawn.
    Walls, rooms and doors
        corridor_width: corridor width after widening (m); each corridor cell grows by
            ``(corridor_width - cell_size) / 2`` on every side.
        clear_size: side of the wall-free square centred on the start and on the target (m).
        room_max: blocks between corridors are halved (with an interior wall) while wider or
            taller than this (m).
        door_fraction: probability that a corridor-outline wall cell becomes a door centre.
        door_width: width of the opening cut along the corridor wall at a door centre (m);
            the border wall stays closed.
        wall_height: height of every wall box (m).
    Episode and checks
        start, target: world xy of the robot's start and of the target (m).
        heading: start yaw (rad, counter-clockwise from +x).
        robot_radius: clearance required around start and target, and the disc radius for which
            a collision-free start-target path must exist (m).
        max_walls: most wall boxes an arena may have (the physics backends' wall slots);
            an arena needing more raises ArenaError instead of dropping walls.
        max_attempts: redraws (from the same seed stream) before generation gives up.
    """

    size: float = 14.0
    cell_size: float = 2.0
    resolution: float = 0.1
    p_straight: float = 0.7
    p_left: float = 0.15
    p_right: float = 0.15
    corridor_fraction: float = 0.4
    max_agent_ticks: int = 10_000
    corridor_width: float = 2.8
    clear_size: float = 4.0
    room_max: float = 5.6
    door_fraction: float = 0.01
    door_width: float = 2.7
    wall_height: float = 0.5
    start: tuple[float, float] = (-5.5, -5.5)
    target: tuple[float, float] = (4.0, 4.0)
    heading: float = 0.0
    robot_radius: float = 0.085
    max_walls: int = 96
    max_attempts: int = 100

    def __post_init__(self):
        for name in ("start", "target"):
            value = getattr(self, name)
            try:
                pair = tuple(float(v) for v in value)
            except (TypeError, ValueError):
                pair = ()
            if len(pair) != 2:
                raise ArenaError(f"spec {name} must be two numbers (x, y), got {value!r}")
            object.__setattr__(self, name, pair)
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name in ("start", "target"):
                bad = not all(math.isfinite(v) for v in value)
            elif field.type == "int":
                bad = isinstance(value, bool) or not isinstance(value, int)
            else:
                bad = isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                if not bad:
                    object.__setattr__(self, field.name, float(value))
            if bad:
                raise ArenaError(f"spec {field.name} must be a finite {field.type}, got {value!r}")
        self._check()

    def _check(self):
        positive = ("size", "cell_size", "resolution", "corridor_width", "clear_size", "room_max",
                    "door_width", "wall_height", "robot_radius", "max_walls", "max_attempts",
                    "max_agent_ticks")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ArenaError(f"spec {name} must be > 0, got {getattr(self, name)}")
        for name in ("p_straight", "p_left", "p_right", "corridor_fraction", "door_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ArenaError(f"spec {name} must be in [0, 1], got {getattr(self, name)}")
        if abs(self.p_straight + self.p_left + self.p_right - 1.0) > 1e-6:
            raise ArenaError("spec p_straight + p_left + p_right must be 1, got "
                             f"{self.p_straight + self.p_left + self.p_right:g}")
        if self.corridor_fraction >= 1.0:
            raise ArenaError("spec corridor_fraction must be < 1 (the walk stops once it is exceeded)")

    def check_generator(self):
        """Raise ArenaError unless the generator can lay out this spec (grids nest, points fit)."""
        if not _divides(self.cell_size, self.size):
            raise ArenaError(f"spec size {self.size:g} must be a whole number of cell_size {self.cell_size:g}; "
                             f"use a multiple such as {max(1, round(self.size / self.cell_size)) * self.cell_size:g}")
        if not _divides(self.resolution, self.cell_size):
            raise ArenaError(f"spec cell_size {self.cell_size:g} must be a whole number of "
                             f"resolution {self.resolution:g}")
        if self.corridor_width < self.cell_size:
            raise ArenaError(f"spec corridor_width {self.corridor_width:g} must be >= cell_size "
                             f"{self.cell_size:g}")
        half = self.size / 2 - self.resolution - self.robot_radius
        for name in ("start", "target"):
            x, y = getattr(self, name)
            if max(abs(x), abs(y)) > half:
                raise ArenaError(f"spec {name} ({x:g}, {y:g}) must lie inside the border wall, "
                                 f"|x|, |y| <= {half:g} for size {self.size:g}")

    @property
    def cells(self) -> int:
        """Corridor-agent cells per side."""
        return round(self.size / self.cell_size)

    @property
    def grid_cells(self) -> int:
        """Occupancy cells per side."""
        return round(self.size / self.resolution)

    def with_size(self, size: float) -> "ArenaSpec":
        """This spec for an arena of side ``size``, start and target scaled with the arena."""
        scale = float(size) / self.size
        return dataclasses.replace(
            self, size=float(size),
            start=(self.start[0] * scale, self.start[1] * scale),
            target=(self.target[0] * scale, self.target[1] * scale))

    def to_dict(self) -> dict:
        """Plain JSON-able dict of every field."""
        out = dataclasses.asdict(self)
        out["start"], out["target"] = list(self.start), list(self.target)
        return out

    @classmethod
    def from_dict(cls, data: dict, where: str = "spec") -> "ArenaSpec":
        """Spec from a (possibly partial) dict; unknown keys are an error naming the closest field."""
        if not isinstance(data, dict):
            raise ArenaError(f"{where} must be an object of ArenaSpec fields, got {type(data).__name__}")
        names = [f.name for f in dataclasses.fields(cls)]
        for key in data:
            if key not in names:
                match = difflib.get_close_matches(str(key), names, n=1, cutoff=0.5)
                hint = f" (did you mean {match[0]!r}?)" if match else ""
                raise ArenaError(f"{where} has unknown field {key!r}{hint}; known: {', '.join(names)}")
        return cls(**data)


def _divides(step: float, length: float) -> bool:
    ratio = length / step
    return ratio >= 1 - _EPS and abs(ratio - round(ratio)) < 1e-6
