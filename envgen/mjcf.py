"""MJCF writer: the FootBot-like robot model from ``bugjax.models`` merged with an arena.

The robot model (``models/footbot.xml``, read as the ``bugjax.models`` package resource) holds
the robot as ``worldbody/body[@name="robot"]``, a ``<default class="wall">`` with the walls'
physics and a ``wall`` material. ``arena_to_mjcf`` places the robot at the arena's start and
heading, adds a visual floor and one ``<geom class="wall" type="box" name="wall_<i>">`` per wall
box. With ``wall_slots=K`` there are exactly K wall geoms, ``wall_0`` .. ``wall_{K-1}`` in order;
the unused ones are parked far below the floor with a tiny size, so a batched backend can give
each arena its own wall positions and sizes in one model structure. Free-standing obstacles
follow the walls: ``obstacle_<i>`` boxes turned by their yaw (``euler="0 0 yaw"``) and
``pillar_<i>`` cylinders, all of class ``wall`` (same contact physics) and full wall height.
"""

from __future__ import annotations

import copy
import functools
import importlib.resources
import xml.etree.ElementTree as ET

import numpy as np

from envgen.arena import Arena
from envgen.errors import ArenaError

ROBOT_RESOURCE = ("bugjax.models", "footbot.xml")
PARK_Z = -100.0  # m, height of unused wall slots
PARK_HALF = 1e-3  # m, half size of unused wall slots


@functools.lru_cache(maxsize=4)
def _robot_tree(text: str) -> ET.Element:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ArenaError(f"robot MJCF does not parse: {exc}") from None
    if root.tag != "mujoco" or root.find("worldbody/body[@name='robot']") is None:
        raise ArenaError("robot MJCF must be a <mujoco> model with worldbody/body[@name='robot']")
    return root


def robot_xml() -> str:
    """Text of the packaged robot model (``bugjax.models/footbot.xml``)."""
    package, name = ROBOT_RESOURCE
    try:
        return importlib.resources.files(package).joinpath(name).read_text(encoding="utf-8")
    except (ModuleNotFoundError, FileNotFoundError) as exc:
        raise ArenaError(f"robot model {package}/{name} not found ({exc}); reinstall bugjax") from None


def _num(value: float) -> str:
    return repr(float(value))


def _vec(*values: float) -> str:
    return " ".join(_num(v) for v in values)


def arena_to_mjcf(arena: Arena, wall_slots: int | None = None, robot: str | None = None) -> str:
    """Complete MJCF text: robot at the arena's start and heading, floor, walls (see module doc).

    ``robot`` overrides the packaged robot model's XML text. Raises ArenaError when the arena has
    more walls than ``wall_slots``.
    """
    walls = arena.walls
    obstacles = getattr(arena, "obstacles", np.zeros((0, 5)))
    pillars = getattr(arena, "pillars", np.zeros((0, 3)))
    if wall_slots is not None:
        if isinstance(wall_slots, bool) or not isinstance(wall_slots, int) or wall_slots < 0:
            raise ArenaError(f"wall_slots must be a non-negative integer, got {wall_slots!r}")
        if len(walls) > wall_slots:
            raise ArenaError(f"arena has {len(walls)} wall boxes but the model has {wall_slots} wall "
                             "slots; raise wall_slots (or max_walls) to at least the wall count")
    root = copy.deepcopy(_robot_tree(robot if robot is not None else robot_xml()))
    name = f"arena-{arena.seed}" if arena.seed is not None else f"arena-{arena.source}"
    root.set("model", name)

    xmin, xmax, ymin, ymax = arena.extent
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    statistic = root.find("statistic")
    if statistic is None:
        statistic = ET.Element("statistic")
        root.insert(1, statistic)
    statistic.set("center", _vec(cx, cy, arena.wall_height / 2))
    statistic.set("extent", _num(max(xmax - xmin, ymax - ymin)))

    worldbody = root.find("worldbody")
    body = worldbody.find("body[@name='robot']")
    z = float(body.get("pos", "0 0 0").split()[2])
    body.set("pos", _vec(arena.start[0], arena.start[1], z))
    for key in ("quat", "axisangle", "xyaxes", "zaxis"):
        body.attrib.pop(key, None)
    body.set("euler", _vec(0.0, 0.0, arena.heading))

    floor = ET.Element("geom", {
        "name": "floor", "type": "plane", "pos": _vec(cx, cy, 0.0),
        "size": _vec((xmax - xmin) / 2, (ymax - ymin) / 2, 0.05),
        "contype": "0", "conaffinity": "0", "group": "2",
    })
    if root.find("asset/material[@name='floor']") is not None:
        floor.set("material", "floor")
    children = list(worldbody)
    worldbody.insert(children.index(body), floor)

    half_z = arena.wall_height / 2
    count = len(walls) if wall_slots is None else wall_slots
    for i in range(count):
        if i < len(walls):
            wx, wy, hx, hy = walls[i]
            pos, size = _vec(wx, wy, half_z), _vec(hx, hy, half_z)
        else:
            pos, size = _vec(0.0, 0.0, PARK_Z), _vec(PARK_HALF, PARK_HALF, PARK_HALF)
        ET.SubElement(worldbody, "geom", {"name": f"wall_{i}", "class": "wall", "type": "box",
                                          "pos": pos, "size": size})
    for i, (ox, oy, hx, hy, yaw) in enumerate(obstacles):
        ET.SubElement(worldbody, "geom", {"name": f"obstacle_{i}", "class": "wall", "type": "box",
                                          "pos": _vec(ox, oy, half_z), "size": _vec(hx, hy, half_z),
                                          "euler": _vec(0.0, 0.0, yaw)})
    for i, (px, py, r) in enumerate(pillars):
        ET.SubElement(worldbody, "geom", {"name": f"pillar_{i}", "class": "wall", "type": "cylinder",
                                          "pos": _vec(px, py, half_z), "size": _vec(r, half_z)})
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"
