"""The ``[noise]`` section of a sweep config (the rest of the format: ``bugjax._src.sweep.toml_config``):
axes as numbers or lists that form a grid, more grids, and explicit points, turned into the
sweep's tuple of distinct ``NoisePoint``s. Values are checked against their axis's bounds and
model names against their registries (``bugjax._src.noise``).

Format (every key optional; units SI)::

    [noise]                                 # each axis a number or a list; the axes form a grid
    odometry_sigma = [0.0, 0.05, 0.1]       # m per tick, >= 0
    odometry_model = "heading"              # or "isotropic", or a list of both
    p_fp = 0.0                              # per draw while wall following, in [0, 1]
    fp_model = "tick"                       # FP draw every tick, one reversal per obstacle (DESIGN);
                                            #   "paper": a draw per second, every FP reverses;
                                            #   "aliasing": as tick, p_fp x signature similarity
    p_fn = 0.0                              # per obstacle encounter, in [0, 1]
    distance_sigma = 0.0                    # m, >= 0
    wheel_radius_mismatch = [0.0, 0.01]     # encoders: believed right - left wheel radius / true
    wheel_base_error = 0.0                  # encoders: believed / true half base - 1
    encoder_ticks = 0                       # encoders: ticks per wheel revolution, 0 = exact
    calibration_sigma = 0.0                 # encoders: per-episode N(0, s) on radii and base
    floor_friction = 1.0                    # wheeled robot: the floor's sliding friction
    range_sigma = [0.0, 0.02]               # m, per-ray Gaussian range noise on returns
    range_dropout = 0.0                     # per ray and tick: no return (reads the 2 m maximum)
    range_spurious = 0.0                    # per ray and tick: a random short return
    nlos_bias = 0.0                         # m of distance bias per wall between robot and target
    nlos_sigma = 0.0                        # m of extra distance noise per wall crossed
    alias_scale = 0.1                       # fp_model "aliasing": rms range difference (m) of similarity 1/e
    [[noise.grid]]                          # more grids: the sweep is the union of all grids
    p_fp = [0.0, 0.005]                     #   (axes not named are 0, models "heading", "tick")
    [[noise.points]]                        # explicit combinations (one value per axis)
    odometry_sigma = 0.1
    p_fn = 0.2

Identical noise points from several grids are kept once, in first-seen order.
"""

from __future__ import annotations

import dataclasses
import itertools

from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.noise import FP_MODELS, ODOMETRY_MODELS
from bugjax._src.sweep import checks
from bugjax._src.sweep.config import (
    DEFAULT_FP_MODEL,
    DEFAULT_ODOMETRY_MODEL,
    NOISE_AXES,
    PROBABILITY_AXES,
    SENSOR_AXES,
    WHEEL_AXES,
    NoisePoint,
)

_MODELS = ("odometry_model", "fp_model")
_NOISE = (*NOISE_AXES, *_MODELS, *WHEEL_AXES, *SENSOR_AXES, "grid", "points")
_GRID = (*NOISE_AXES, *_MODELS, *WHEEL_AXES, *SENSOR_AXES)


def _models(value, where: str, key: str) -> list[str]:
    """The model names of ``key`` (``odometry_model`` or ``fp_model``), validated against their registry."""

    registry, what, article = {"odometry_model": (ODOMETRY_MODELS, "odometry model", "an"),
                               "fp_model": (FP_MODELS, "false-positive model", "a")}[key]
    out = []
    for i, m in enumerate(checks.one_or_more(value, where)):
        if not isinstance(m, str):
            checks.fail(f"{where}[{i}]", f"must be {article} {what} name, got {m!r}")
        try:
            lookup(registry, m, what)
        except BugjaxError as exc:
            checks.fail(where, str(exc))
        out.append(m)
    return out


def _axis(table: dict, axis: str, where: str, as_list: bool) -> list[float]:
    value = table.get(axis, 0.0)
    items = checks.one_or_more(value, f"{where}.{axis}") if as_list else [value]
    if not as_list and isinstance(value, list):
        checks.fail(f"{where}.{axis}", "a point takes one value per axis; use [[noise.grid]] for lists")
    hi = 1.0 if axis in PROBABILITY_AXES else None
    values = [checks.number(v, f"{where}.{axis}" + (f"[{i}]" if isinstance(value, list) else ""), lo=0.0, hi=hi)
              for i, v in enumerate(items)]
    if len(set(values)) != len(values):
        checks.fail(f"{where}.{axis}", "lists a value twice")
    return values


def _grid(table: dict, where: str, as_list: bool = True) -> list[NoisePoint]:
    checks.keys(table, _GRID, where)
    axes = {a: _axis(table, a, where, as_list) for a in NOISE_AXES}
    models = {}
    for key, default in (("odometry_model", DEFAULT_ODOMETRY_MODEL), ("fp_model", DEFAULT_FP_MODEL)):
        raw = table.get(key, default)
        if not as_list and isinstance(raw, list):
            checks.fail(f"{where}.{key}", "a point takes one model; use [[noise.grid]] for lists")
        models[key] = _models(raw, f"{where}.{key}", key)
    wheel = {}
    for axis, (default, lo, hi) in {**WHEEL_AXES, **SENSOR_AXES}.items():
        raw = table.get(axis, default)
        if not as_list and isinstance(raw, list):
            checks.fail(f"{where}.{axis}", "a point takes one value per axis; use [[noise.grid]] for lists")
        items = checks.one_or_more(raw, f"{where}.{axis}")
        if axis == "encoder_ticks":
            wheel[axis] = [checks.integer(v, f"{where}.{axis}", lo, hi) for v in items]
        else:
            wheel[axis] = [checks.number(v, f"{where}.{axis}", lo=lo, hi=hi) for v in items]
        if len(set(wheel[axis])) != len(wheel[axis]):
            checks.fail(f"{where}.{axis}", "lists a value twice")
    points = []
    for fp_model in models["fp_model"]:
        for model in models["odometry_model"]:
            for o in axes["odometry_sigma"]:
                for fp in axes["p_fp"]:
                    for fn in axes["p_fn"]:
                        for d in axes["distance_sigma"]:
                            points.append(NoisePoint(o, model, fp, fn, d, fp_model))
    combos = list(itertools.product(*wheel.values()))
    return [dataclasses.replace(p, **dict(zip(wheel, c))) for p in points for c in combos]


def noise_points(table, where: str = "noise") -> tuple[NoisePoint, ...]:
    """The ``[noise]`` table's points: its own grid (or the default point when it gives neither
    axes nor grids nor points), then each ``[[noise.grid]]`` and ``[[noise.points]]``; duplicates once."""
    table = checks.keys(table, _NOISE, where)
    points: list[NoisePoint] = []
    direct = {k: v for k, v in table.items() if k in _GRID}
    grids = table.get("grid", [])
    explicit = table.get("points", [])
    for key, value in (("grid", grids), ("points", explicit)):
        if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
            checks.fail(f"{where}.{key}", "must be an array of tables ([[noise.grid]] / [[noise.points]])")
    if direct or not (grids or explicit):
        points += _grid(direct, where)
    for i, g in enumerate(grids):
        points += _grid(g, f"{where}.grid[{i}]")
    for i, p in enumerate(explicit):
        points += _grid(p, f"{where}.points[{i}]", as_list=False)
    return tuple(dict.fromkeys(points))
