"""PNG writer: the occupancy grid drawn top-down (y up) with the start and the target marked.

Pillow draws it directly from the grid (one block of ``scale`` pixels per cell), which keeps
writing hundreds of arenas fast. Walls are dark grey, free space white, the start a green disc
with a line along the heading, the target a red disc; light lines mark the generator's coarse
cells.
"""

from __future__ import annotations

import io
import math

import numpy as np
from PIL import Image, ImageDraw

from envgen.arena import Arena

WALL = (60, 60, 70)
FREE = (255, 255, 255)
CELL_LINE = (225, 228, 235)
START = (30, 160, 60)
TARGET = (210, 40, 40)


def render(arena: Arena, scale: int = 4) -> Image.Image:
    """RGB image of the arena, north (+y) up, ``scale`` pixels per grid cell."""
    h, w = arena.grid.shape
    rgb = np.where(arena.grid[::-1, :, None], np.array(WALL, np.uint8), np.array(FREE, np.uint8))
    image = Image.fromarray(rgb.astype(np.uint8), "RGB").resize((w * scale, h * scale), Image.NEAREST)
    draw = ImageDraw.Draw(image)
    x0, _, y0, _ = arena.extent
    px_per_m = scale / arena.resolution

    def pixel(x, y):
        return (x - x0) * px_per_m, h * scale - (y - y0) * px_per_m

    step = arena.spec.cell_size
    if arena.source == "generated":
        for i in range(1, arena.spec.cells):
            u, v = pixel(x0 + i * step, y0 + i * step)
            draw.line([(u, 0), (u, h * scale)], fill=CELL_LINE)
            draw.line([(0, v), (w * scale, v)], fill=CELL_LINE)
        # Keep the walls on top of the cell lines.
        walls = Image.fromarray(np.where(arena.grid[::-1], 255, 0).astype(np.uint8), "L")
        image.paste(WALL, mask=walls.resize(image.size, Image.NEAREST))
    radius = max(3.0, 0.15 * px_per_m)
    sx, sy = pixel(*arena.start)
    draw.ellipse([sx - radius, sy - radius, sx + radius, sy + radius], fill=START)
    ex, ey = sx + 2 * radius * math.cos(arena.heading), sy - 2 * radius * math.sin(arena.heading)
    draw.line([(sx, sy), (ex, ey)], fill=START, width=max(1, scale // 2))
    tx, ty = pixel(*arena.target)
    draw.ellipse([tx - radius, ty - radius, tx + radius, ty + radius], fill=TARGET)
    return image


def png_bytes(arena: Arena, scale: int = 4) -> bytes:
    """PNG file content of ``render(arena, scale)``."""
    buffer = io.BytesIO()
    render(arena, scale).save(buffer, format="PNG")
    return buffer.getvalue()
