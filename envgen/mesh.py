"""Mesh writer: the arena's wall boxes as one triangle mesh (trimesh), for other simulators.

Each wall box (and each free-standing box, turned by its yaw, and each round pillar, a
64-sided cylinder) becomes a closed mesh from the floor (z = 0) to the wall height, in world
metres; the boxes are concatenated into one mesh and exported as OBJ, STL or GLB. OBJ and STL
keep the world frame (z up); GLB follows the glTF convention (+Y up): world (x, y, z) is
written as (x, z, -y).
"""

from __future__ import annotations

import numpy as np
import trimesh

from envgen.arena import Arena
from envgen.errors import ArenaError

FORMATS = ("obj", "stl", "glb")
# World z-up to glTF y-up: a -90 degree turn about x, (x, y, z) -> (x, z, -y).
Y_UP = trimesh.transformations.rotation_matrix(-np.pi / 2, [1.0, 0.0, 0.0])


def walls_mesh(arena: Arena) -> trimesh.Trimesh:
    """One mesh holding a box per wall (empty mesh for an arena without walls)."""
    parts = []
    for cx, cy, hx, hy in arena.walls:
        transform = trimesh.transformations.translation_matrix([cx, cy, arena.wall_height / 2])
        parts.append(trimesh.creation.box(extents=[2 * hx, 2 * hy, arena.wall_height], transform=transform))
    for cx, cy, hx, hy, yaw in arena.obstacles:
        transform = trimesh.transformations.compose_matrix(angles=[0.0, 0.0, yaw],
                                                           translate=[cx, cy, arena.wall_height / 2])
        parts.append(trimesh.creation.box(extents=[2 * hx, 2 * hy, arena.wall_height], transform=transform))
    for cx, cy, r in arena.pillars:
        transform = trimesh.transformations.translation_matrix([cx, cy, arena.wall_height / 2])
        parts.append(trimesh.creation.cylinder(radius=r, height=arena.wall_height, sections=64,
                                               transform=transform))
    if not parts:
        return trimesh.Trimesh(vertices=np.zeros((0, 3)), faces=np.zeros((0, 3), dtype=np.int64))
    return trimesh.util.concatenate(parts)


def mesh_bytes(arena: Arena, file_type: str) -> bytes:
    """File content of the walls mesh in ``file_type`` (obj, stl or glb)."""
    if file_type not in FORMATS:
        raise ArenaError(f"unknown mesh format {file_type!r}; choose one of {', '.join(FORMATS)}")
    mesh = walls_mesh(arena)
    if file_type == "glb":
        mesh.apply_transform(Y_UP)
    data = mesh.export(file_type=file_type)
    return data.encode("utf-8") if isinstance(data, str) else bytes(data)
