"""Import an arena from an occupancy map in the ROS ``map_server`` format (YAML + PGM/PNG image).

The YAML holds ``image`` (path relative to the YAML file), ``resolution`` (m per pixel),
``origin`` ``[x, y, yaw]`` (world pose of the image's bottom-left pixel; yaw must be 0),
``negate`` (0/1), ``occupied_thresh``, ``free_thresh`` and optionally ``mode``
(``trinary`` (default), ``scale`` or ``raw``), as map_server reads them. A pixel of grey value
``x`` has occupancy ``p = (255 - x) / 255`` (``x / 255`` when negated; ``x / 100`` in raw mode):
``p > occupied_thresh`` is a wall, ``p < free_thresh`` is free, anything between (unknown) is
treated as wall so the robot stays in mapped space. If free cells touch the image edge, a one
cell wall ring is added around the image so the robot cannot leave the map.

Extra YAML keys give the episode: ``start: [x, y]``, ``start_heading: yaw`` (default 0) and
``target: [x, y]``; arguments override them. The map then goes through the same wall merging
and checks as a generated arena (wall limit, clearance, a collision-free start-target path).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import yaml
from PIL import Image, UnidentifiedImageError

from envgen.arena import Arena, from_grid
from envgen.errors import ArenaError
from envgen.spec import MAX_GRID_CELLS, ArenaSpec

MODES = ("trinary", "scale", "raw")


def occupancy(pixels: np.ndarray, negate: bool, occupied_thresh: float, free_thresh: float,
              mode: str = "trinary") -> np.ndarray:
    """Wall mask (True = occupied or unknown) of a grey image, rows as in the image (top first).

    Only cells known to be free (``p < free_thresh``) are free; ``occupied_thresh`` separates
    occupied from unknown, which both block the robot here.
    """
    pixels = np.asarray(pixels, dtype=np.float64)
    if mode == "raw":
        p = pixels / 100.0
        unknown = pixels > 100
    else:
        p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
        unknown = np.zeros(pixels.shape, dtype=bool)
    free = (p < free_thresh) & ~unknown
    return ~free


def load_map(path, start=None, target=None, heading: float | None = None, *,
             max_walls: int | None = None, spec: ArenaSpec | None = None) -> Arena:
    """Checked arena from a map_server YAML; start/target/heading override the YAML's keys."""
    path = Path(path)
    meta = _read_yaml(path)
    where = str(path)
    image_name = _require(meta, "image", where)
    if not isinstance(image_name, str):
        raise ArenaError(f"{where}: 'image' must be a file name, got {image_name!r}")
    resolution = _number(_require(meta, "resolution", where), "resolution", where)
    if resolution <= 0:
        raise ArenaError(f"{where}: 'resolution' must be > 0, got {resolution:g}")
    origin = _numbers(_require(meta, "origin", where), 3, "origin", where, "[x, y, yaw]")
    if abs(origin[2]) > 1e-9:
        raise ArenaError(f"{where}: rotated origins (yaw {origin[2]:g}) are not supported; "
                         "rotate the image and set yaw to 0")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise ArenaError(f"{where}: 'negate' must be 0 or 1, got {negate!r}")
    occupied_thresh = _number(meta.get("occupied_thresh", 0.65), "occupied_thresh", where)
    free_thresh = _number(meta.get("free_thresh", 0.196), "free_thresh", where)
    if not 0.0 <= free_thresh <= occupied_thresh <= 1.0:
        raise ArenaError(f"{where}: need 0 <= free_thresh <= occupied_thresh <= 1, got "
                         f"free_thresh {free_thresh:g}, occupied_thresh {occupied_thresh:g}")
    mode = meta.get("mode", "trinary")
    if mode not in MODES:
        raise ArenaError(f"{where}: 'mode' must be one of {', '.join(MODES)}, got {mode!r}")

    start = _point(start if start is not None else meta.get("start"), "start", where)
    target = _point(target if target is not None else meta.get("target"), "target", where)
    heading = _number(heading if heading is not None else meta.get("start_heading", 0.0),
                      "start_heading", where)

    image_path = (path.parent / image_name) if not Path(image_name).is_absolute() else Path(image_name)
    pixels = _read_image(image_path, where)
    grid = occupancy(pixels, bool(negate), occupied_thresh, free_thresh, mode)[::-1]
    xy0 = np.array(origin[:2])
    if (~grid[[0, -1], :]).any() or (~grid[:, [0, -1]]).any():
        grid = np.pad(grid, 1, constant_values=True)
        xy0 = xy0 - resolution

    h, w = grid.shape
    base = spec or ArenaSpec()
    spec = dataclasses.replace(
        base, size=max(h, w) * resolution, resolution=resolution, start=tuple(start),
        target=tuple(target), heading=heading,
        max_walls=base.max_walls if max_walls is None else max_walls)
    try:
        return from_grid(grid, xy0, resolution, start, target, heading, spec=spec, seed=None,
                         source=f"map:{image_path.name}")
    except ArenaError as exc:
        raise ArenaError(f"{where}: {exc}") from None


def _read_yaml(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ArenaError(f"cannot read map file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ArenaError(f"{path}: not text (a binary file?); expected a map_server map description (YAML)") from None
    try:
        meta = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ArenaError(f"{path}: invalid YAML{at}; expected a map_server map description") from None
    if not isinstance(meta, dict):
        raise ArenaError(f"{path}: must be a YAML mapping with image, resolution, origin, ...")
    return meta


def _read_image(path: Path, where: str) -> np.ndarray:
    try:
        with Image.open(path) as image:
            if max(image.size) > MAX_GRID_CELLS:
                raise ArenaError(f"{where}: map image {path.name} is {image.size[0]} x {image.size[1]} pixels, "
                                 f"more than {MAX_GRID_CELLS} per side; downsample it")
            if image.mode.startswith("I;16"):  # 16-bit grey: scale to 0..255
                return np.asarray(image, dtype=np.float64) * (255.0 / 65535.0)
            return np.asarray(image.convert("L"), dtype=np.float64)
    except FileNotFoundError:
        raise ArenaError(f"{where}: map image {path} not found") from None
    except (UnidentifiedImageError, OSError, Image.DecompressionBombError) as exc:
        raise ArenaError(f"{where}: cannot read map image {path} ({exc}); use PGM or PNG") from None


def _require(meta: dict, key: str, where: str):
    if key not in meta:
        raise ArenaError(f"{where}: missing required key {key!r} (map_server format)")
    return meta[key]


def _number(value, name: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ArenaError(f"{where}: {name!r} must be a finite number, got {value!r}")
    return float(value)


def _numbers(value, n: int, name: str, where: str, form: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ArenaError(f"{where}: {name!r} must be {form}, got {value!r}")
    return [_number(v, name, where) for v in value]


def _point(value, name: str, where: str) -> list[float]:
    if value is None:
        flag = "--start X Y" if name == "start" else "--target X Y"
        raise ArenaError(f"{where}: no {name}; add '{name}: [x, y]' to the YAML or pass {flag}")
    return _numbers(value, 2, name, where, "[x, y]")
