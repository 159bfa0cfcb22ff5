"""The arena JSON format: what envgen writes and what users hand-write, validated on load.

A file is one JSON object (units: metres, radians; world x right, y up)::

    {
      "format": "bugjax-arena",        # required, this exact string
      "version": 2,                    # optional, default 1: files without it are version 1
                                       #   (no obstacles); envgen writes 2 and reads 1 and 2
      "walls": [[cx, cy, hx, hy], ...],# required: box centres and half sizes
      "start": [x, y],                 # required
      "target": [x, y],                # required
      "heading": 0.0,                  # optional start yaw, default 0
      "size": 14.0,                    # optional side of the square arena centred on the origin,
                                       #   default spec.size; or give "origin" and "shape" instead:
      "origin": [x0, y0],              # optional grid lower-left corner
      "shape": [rows, cols],           # optional grid shape (rows along y)
      "resolution": 0.1,               # optional grid cell (m), default spec.resolution
      "seed": 1,                       # optional generator seed, null for hand-made arenas
      "source": "generated",           # optional provenance
      "spec": {...},                   # optional ArenaSpec fields (partial is fine; exactly the
                                       #   fields of envgen before its rule fields reads as
                                       #   envgen.spec.BUGJAX_V1 for those rules)
      "optimal_length": 17.2,          # written for reference; always recomputed on load
      "obstacles": [[cx, cy, hx, hy, yaw], ...],  # version 2, optional: free-standing boxes
                                       #   turned by yaw (rad) about z
      "pillars": [[cx, cy, r], ...]    # version 2, optional: round pillars (upright cylinders)
    }

Loading rasterises the walls into the grid (the cells whose interior a box overlaps) and runs
the arena checks (clearance, connectivity, wall limit). Walls written by envgen are merged from
grid cells, so a written arena loads back identical.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from envgen import boxes
from envgen.arena import Arena, _wall_array, from_grid
from envgen.errors import ArenaError
from envgen.spec import BUGJAX_V1, MAX_GRID_CELLS, ArenaSpec

FORMAT = "bugjax-arena"
VERSION = 2
VERSIONS = (1, 2)  # readable: 1 (walls only) and 2 (obstacles and pillars)
_V2_KEYS = ("obstacles", "pillars")
# The spec fields envgen wrote before its rule fields existed.
_V1_SPEC_FIELDS = {"size", "cell_size", "resolution", "p_straight", "p_left", "p_right", "corridor_fraction",
                   "max_agent_ticks", "corridor_width", "clear_size", "room_max", "door_fraction",
                   "door_width", "wall_height", "start", "target", "heading", "robot_radius", "max_walls",
                   "max_attempts"}
_KEYS = ("format", "version", "walls", "start", "target", "heading", "size", "origin", "shape",
         "resolution", "seed", "source", "spec", "optimal_length", "wall_height", *_V2_KEYS)


def to_dict(arena: Arena) -> dict:
    """The JSON object of an arena (floats written exactly, so it reloads identical)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "seed": arena.seed,
        "source": arena.source,
        "spec": arena.spec.to_dict(),
        "resolution": arena.resolution,
        "origin": arena.origin.tolist(),
        "shape": list(arena.grid.shape),
        "wall_height": arena.wall_height,
        "start": arena.start.tolist(),
        "heading": arena.heading,
        "target": arena.target.tolist(),
        "optimal_length": arena.optimal_length,
        "walls": arena.walls.tolist(),
        "obstacles": arena.obstacles.tolist(),
        "pillars": arena.pillars.tolist(),
    }


def dumps(arena: Arena) -> str:
    """JSON text of an arena: one key per line, one wall per line."""
    data = to_dict(arena)
    listed = {key: data.pop(key) for key in ("walls", *_V2_KEYS)}
    lines = [f" {json.dumps(k)}: {json.dumps(v)}" for k, v in data.items()]
    for key, values in listed.items():
        rows = ",\n  ".join(json.dumps(w) for w in values)
        lines.append(f' "{key}": [\n  {rows}\n ]' if values else f' "{key}": []')
    return "{\n" + ",\n".join(lines) + "\n}\n"


def save(arena: Arena, path) -> None:
    """Write an arena's JSON atomically (temporary file, then rename)."""
    write_text_atomic(Path(path), dumps(arena))


def write_text_atomic(path: Path, text: str) -> None:
    write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def load(path) -> Arena:
    """Arena from a JSON file; any problem raises a one-line ArenaError naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ArenaError(f"cannot read arena file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ArenaError(f"arena file {path} is not UTF-8 text") from None
    return loads(text, where=str(path))


def loads(text: str, where: str = "arena JSON") -> Arena:
    """Arena from JSON text (see the module docstring for the format)."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ArenaError(f"{where}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    return from_dict(data, where)


def from_dict(data, where: str = "arena JSON") -> Arena:
    """Arena from a parsed JSON object, validated field by field."""
    if not isinstance(data, dict):
        raise ArenaError(f"{where}: top level must be a JSON object, got {type(data).__name__}")
    for key in data:
        if key not in _KEYS:
            match = difflib.get_close_matches(str(key), _KEYS, n=1, cutoff=0.5)
            hint = f" (did you mean {match[0]!r}?)" if match else ""
            raise ArenaError(f"{where}: unknown key {key!r}{hint}")
    if data.get("format") != FORMAT:
        raise ArenaError(f"{where}: 'format' must be {FORMAT!r}, got {data.get('format')!r}")
    version = data.get("version", 1)
    if isinstance(version, bool) or version not in VERSIONS:
        raise ArenaError(f"{where}: unsupported version {version!r}; this envgen reads "
                         f"{', '.join(map(str, VERSIONS))}")
    for key in _V2_KEYS:
        if key in data and version < 2:
            raise ArenaError(f"{where}: {key!r} needs \"version\": 2 (version 1 files hold walls only)")
    for key in ("walls", "start", "target"):
        if key not in data:
            raise ArenaError(f"{where}: missing required key {key!r}")
    spec_data = data.get("spec", {})
    if isinstance(spec_data, dict) and set(spec_data) == _V1_SPEC_FIELDS:
        # Written by envgen before the study's generator rules: it was made with bugjax_v1's.
        spec_data = {**BUGJAX_V1, **spec_data}
    try:
        spec = ArenaSpec.from_dict(spec_data, where=f"{where}: 'spec'")
    except TypeError as exc:
        raise ArenaError(f"{where}: 'spec': {exc}") from None
    except ArenaError as exc:
        raise ArenaError(str(exc) if str(exc).startswith(where) else f"{where}: {exc}") from None
    walls = _walls(data["walls"], where)
    start = _numbers(data["start"], 2, "start", where)
    target = _numbers(data["target"], 2, "target", where)
    heading = _numbers([data.get("heading", spec.heading)], 1, "heading", where)[0]
    res = _numbers([data.get("resolution", spec.resolution)], 1, "resolution", where)[0]
    if res <= 0:
        raise ArenaError(f"{where}: 'resolution' must be > 0, got {res:g}")
    if "wall_height" in data:
        h = _numbers([data.get("wall_height", spec.wall_height)], 1, "wall_height", where)[0]
        if h != spec.wall_height:
            raise ArenaError(f"{where}: 'wall_height' {h:g} disagrees with spec wall_height "
                             f"{spec.wall_height:g}; set only spec.wall_height")
    if "origin" in data or "shape" in data:
        if "origin" not in data or "shape" not in data:
            raise ArenaError(f"{where}: give both 'origin' and 'shape', or 'size' alone")
        origin = np.array(_numbers(data["origin"], 2, "origin", where))
        shape = data["shape"]
        if (not isinstance(shape, list) or len(shape) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in shape)):
            raise ArenaError(f"{where}: 'shape' must be two positive integers [rows, cols], got {shape!r}")
        shape = tuple(shape)
    else:
        size = _numbers([data.get("size", spec.size)], 1, "size", where)[0]
        n = round(size / res)
        if size <= 0 or abs(n * res - size) > 1e-6:
            raise ArenaError(f"{where}: 'size' {size:g} must be a positive whole number of resolution {res:g}")
        origin, shape = np.array([-size / 2, -size / 2]), (n, n)
    seed = data.get("seed")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise ArenaError(f"{where}: 'seed' must be a non-negative integer or null, got {seed!r}")
    source = data.get("source", "generated" if seed is not None else "boxes")
    if not isinstance(source, str):
        raise ArenaError(f"{where}: 'source' must be a string, got {source!r}")
    if max(shape) > MAX_GRID_CELLS:
        raise ArenaError(f"{where}: the grid would be {shape[0]} x {shape[1]} cells, more than "
                         f"{MAX_GRID_CELLS} per side; raise 'resolution' or lower 'size'")
    grid = boxes.rasterise(walls, shape, origin, res)
    shapes = {key: _rows(data.get(key, []), width, key, form, where)
              for key, width, form in (("obstacles", 5, " [cx, cy, hx, hy, yaw]"), ("pillars", 3, " [cx, cy, r]"))}
    try:
        return from_grid(grid, origin, res, start, target, heading, spec=spec, seed=seed,
                         source=source, walls=walls, **shapes)
    except ArenaError as exc:
        raise ArenaError(f"{where}: {exc}") from None


def _walls(value, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise ArenaError(f"{where}: 'walls' must be a list of [cx, cy, hx, hy], got {type(value).__name__}")
    for i, row in enumerate(value):
        _numbers(row, 4, f"walls[{i}]", where, hint=" [cx, cy, hx, hy]")
    try:
        return _wall_array(value)
    except ArenaError as exc:
        raise ArenaError(f"{where}: {exc}") from None


def _rows(value, width: int, key: str, form: str, where: str) -> list:
    if not isinstance(value, list):
        raise ArenaError(f"{where}: {key!r} must be a list of{form}, got {type(value).__name__}")
    return [_numbers(row, width, f"{key}[{i}]", where, hint=form) for i, row in enumerate(value)]


def _numbers(value, n: int, name: str, where: str, hint: str = "") -> list[float]:
    ok = (isinstance(value, list) and len(value) == n
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
          and all(math.isfinite(v) for v in value))
    if not ok:
        what = "a finite number" if n == 1 else f"{n} finite numbers{hint}"
        shown = value[0] if n == 1 and isinstance(value, list) and len(value) == 1 else value
        raise ArenaError(f"{where}: {name!r} must be {what}, got {json.dumps(shown, default=repr)[:60]}")
    return [float(v) for v in value]
