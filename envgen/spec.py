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

# The rule names of the string fields; the first is the study's (the default).
CHOICES = {
    "edge": ("wrap", "turn"),
    "walk": ("cells", "agents"),
    "clear_centre": ("cell", "point"),
    "outline": ("inner", "outer"),
    "room_split": ("once", "halve"),
    "door_shape": ("square", "line"),
    "obstacle_yaw": ("axis", "any"),
}
# Upper bounds. A grid of MAX_GRID_CELLS^2 cells takes about 0.4 GB in the path search (MCP's
# float64 costs, cumulative costs and offsets); MAX_LENGTH is that many cells at the default
# 0.1 m. MAX_WALLS is ten times the default wall slots (the MJX ray cast grows with the slots);
# the walk and the redraws are Python loops of microseconds and milliseconds per step.
MAX_LENGTH = 200.0
MAX_GRID_CELLS = 2000
MAX_COUNTS = {"max_walls": 1024, "max_attempts": 10_000, "max_agent_ticks": 1_000_000}
# Free-standing obstacles per arena (each is one collider slot and one placement test).
MAX_OBSTACLES = 256
_LENGTHS = ("size", "cell_size", "resolution", "corridor_width", "clear_size", "room_max",
            "door_width", "border_width", "wall_thickness", "wall_height", "robot_radius",
            "box_min", "box_max", "pillar_min", "pillar_max", "obstacle_gap")


@dataclass(frozen=True)
class ArenaSpec:
    """Parameters of one arena family (generated, hand-made or imported).

    Defaults are the study generator's (argos_bridge ``random_environment_generator.cpp``); the
    string fields name a rule, and their second choice is bugjax's earlier rule, kept selectable
    (``experiments/results/generator_diff.md`` measures each one).

    Generator geometry
        size: side of the square arena (m); the arena spans [-size/2, size/2] in x and y.
        cell_size: side of one corridor-agent cell (m); ``size / cell_size`` cells per side (7).
        resolution: side of one occupancy cell (m); ``size / resolution`` cells per side (140).
    Corridor agents (two, starting in the start and target cells with uniform random headings)
        p_straight, p_left, p_right: per-tick probabilities of going straight / turning left /
            turning right before moving one cell (must sum to 1).
        edge: "wrap" (an agent stepping off the grid comes back on the opposite side) or "turn"
            (it turns away from the edge instead).
        walk: "cells" (agents live in the cells: two that meet merge into one, a cell becomes
            corridor when an agent leaves it, the fraction is checked after each tick, and a walk
            still short of it after max_agent_ticks ticks is kept) or "agents" (independent
            agents mark the start cells and every cell they enter, the fraction is checked before
            every move, an unfinished walk is redrawn).
        corridor_fraction: agents walk until the corridor cells are more than this fraction of
            all cells.
        max_agent_ticks: most ticks of one walk.
    Walls, rooms and doors
        corridor_width: corridor width after widening (m); each corridor cell grows by
            ``(corridor_width - cell_size) / 2`` on every side.
        clear_size: side of the wall-free square around the start and the target (m).
        clear_centre: "cell" (the square is centred on the centre of the coarse cell holding the
            point, ends included) or "point" (centred on the point itself).
        outline: "inner" (walls are the free region's own edge cells) or "outer" (the cells just
            outside it).
        room_max: blocks between corridors at least this wide (tall) are split by one wall down
            the middle of their bounding box ("once", which also walls that box's first and, for
            an odd size, last column (row)), or halved repeatedly while wider than it ("halve").
        room_split: "once" or "halve", as above.
        door_fraction: probability that a corridor-outline cell becomes a door centre.
        door_width: side of the opening cut at a door centre (m).
        door_shape: "square" (every wall cell in the door_width square goes; outline cells in the
            first column may not be door centres) or "line" (only the outline wall line through
            the centre is cut; the border is never a centre).
        border_width: thickness of the border wall, drawn last, inside the arena square (m).
        wall_thickness: thickness of the interior walls (m): one grid cell, or more to grow every
            interior wall cell toward lower x and y (0.2 is the study's ARGoS wall boxes).
        wall_height: height of every wall box (m).
    Episode and checks
        start, target: world xy of the robot's start and of the target (m).
        heading: start yaw (rad, counter-clockwise from +x).
        robot_radius: clearance required around start and target, and the disc radius for which
            a collision-free start-target path must exist (m).
        max_walls: most wall boxes an arena may have (the physics backends' wall slots);
            an arena needing more raises ArenaError instead of dropping walls.
        max_attempts: redraws (from the same seed stream) before generation gives up.
    Free-standing obstacles in the rooms (not in the study; none by default, which draws nothing
    from the stream, so the study's arenas are unchanged)
        boxes: furniture boxes per arena, sides uniform in [box_min, box_max] (m). Counts are
            upper bounds: an obstacle with no clear spot in 50 position draws is left out.
        pillars: round pillars (upright cylinders) per arena, radii uniform in
            [pillar_min, pillar_max] (m).
        obstacle_yaw: "axis" (boxes axis-aligned) or "any" (each box turned by a uniform yaw).
        obstacle_gap: free gap kept between an obstacle and any wall or other obstacle (m), so
            the robot can pass around it.

    Every length is at most MAX_LENGTH, a grid at most MAX_GRID_CELLS cells per side, and the
    counts at most their MAX_* bounds, so a mistyped value fails here in one line instead of
    exhausting memory later.
    """

    size: float = 14.0
    cell_size: float = 2.0
    resolution: float = 0.1
    p_straight: float = 0.7
    p_left: float = 0.15
    p_right: float = 0.15
    edge: str = "wrap"
    walk: str = "cells"
    corridor_fraction: float = 0.4
    max_agent_ticks: int = 100
    corridor_width: float = 2.8
    clear_size: float = 4.0
    clear_centre: str = "cell"
    outline: str = "inner"
    room_max: float = 5.6
    room_split: str = "once"
    door_fraction: float = 10 / 999
    door_width: float = 2.7
    door_shape: str = "square"
    border_width: float = 0.3
    wall_thickness: float = 0.1
    wall_height: float = 0.5
    start: tuple[float, float] = (-5.5, -5.5)
    target: tuple[float, float] = (4.0, 4.0)
    heading: float = 0.0
    robot_radius: float = 0.085
    max_walls: int = 96
    max_attempts: int = 100
    boxes: int = 0
    box_min: float = 0.3
    box_max: float = 1.0
    pillars: int = 0
    pillar_min: float = 0.1
    pillar_max: float = 0.3
    obstacle_yaw: str = "axis"
    obstacle_gap: float = 0.4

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
            elif field.type == "str":
                if not isinstance(value, str) or value not in CHOICES[field.name]:
                    match = difflib.get_close_matches(str(value), CHOICES[field.name], n=1, cutoff=0.3)
                    hint = f" (did you mean {match[0]!r}?)" if match else ""
                    raise ArenaError(f"spec {field.name} must be one of {', '.join(CHOICES[field.name])}, "
                                     f"got {value!r}{hint}")
                continue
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
        for name in _LENGTHS + tuple(MAX_COUNTS):
            if getattr(self, name) <= 0:
                raise ArenaError(f"spec {name} must be > 0, got {getattr(self, name)}")
        for name in _LENGTHS:
            if getattr(self, name) > MAX_LENGTH:
                raise ArenaError(f"spec {name} must be <= {MAX_LENGTH:g} m, got {getattr(self, name):g}")
        for name, most in MAX_COUNTS.items():
            if getattr(self, name) > most:
                raise ArenaError(f"spec {name} must be <= {most}, got {getattr(self, name)}")
        for name in ("boxes", "pillars"):
            if not 0 <= getattr(self, name) <= MAX_OBSTACLES:
                raise ArenaError(f"spec {name} must be in [0, {MAX_OBSTACLES}], got {getattr(self, name)}")
        for lo, hi in (("box_min", "box_max"), ("pillar_min", "pillar_max")):
            if getattr(self, lo) > getattr(self, hi):
                raise ArenaError(f"spec {lo} {getattr(self, lo):g} must be <= {hi} {getattr(self, hi):g}")
        if self.size / self.resolution > MAX_GRID_CELLS + 1e-6:
            raise ArenaError(f"spec size {self.size:g} at resolution {self.resolution:g} is "
                             f"{self.size / self.resolution:.0f} grid cells per side, more than "
                             f"{MAX_GRID_CELLS}; raise resolution or lower size")
        for name in ("start", "target"):
            if max(abs(v) for v in getattr(self, name)) > MAX_LENGTH:
                raise ArenaError(f"spec {name} must lie within {MAX_LENGTH:g} m of the origin, "
                                 f"got {getattr(self, name)}")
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
        for name in ("border_width", "wall_thickness"):
            if not _divides(self.resolution, getattr(self, name)):
                raise ArenaError(f"spec {name} {getattr(self, name):g} must be a whole number of "
                                 f"resolution {self.resolution:g}")
        if 2 * self.border_width >= self.size:
            raise ArenaError(f"spec border_width {self.border_width:g} leaves no room in size {self.size:g}")
        half = self.size / 2 - self.border_width - self.robot_radius
        for name in ("start", "target"):
            x, y = getattr(self, name)
            if max(abs(x), abs(y)) > half:
                raise ArenaError(f"spec {name} ({x:g}, {y:g}) must lie inside the border wall, "
                                 f"|x|, |y| <= {half:g} for size {self.size:g}")

    @property
    def obstacles(self) -> bool:
        """Whether the generator places free-standing obstacles."""
        return self.boxes > 0 or self.pillars > 0

    @property
    def cells(self) -> int:
        """Corridor-agent cells per side."""
        return round(self.size / self.cell_size)

    def with_size(self, size: float) -> "ArenaSpec":
        """This spec for an arena of side ``size``: start, target and the clear squares scale with
        the side (the clear side rounded to whole grid cells), the wall limit with the area.

        Corridor width, cells, doors and walls keep their metric sizes (the robot does not grow),
        so a larger arena has more cells and more walls, not wider corridors.
        """
        scale = float(size) / self.size
        cells = max(1, round(self.clear_size * scale / self.resolution))
        walls = min(MAX_COUNTS["max_walls"], max(self.max_walls, math.ceil(self.max_walls * scale**2)))
        return dataclasses.replace(
            self, size=float(size), clear_size=round(cells * self.resolution, 10), max_walls=walls,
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


# The ArenaSpec overrides that give bugjax's generator before it followed the study code
# (``generate(ArenaSpec(**BUGJAX_V1), seed)`` reproduces those arenas cell for cell).
BUGJAX_V1 = {"edge": "turn", "walk": "agents", "max_agent_ticks": 10_000, "clear_centre": "point",
             "outline": "outer", "room_split": "halve", "door_fraction": 0.01, "door_shape": "line",
             "border_width": 0.1}
