"""Sweep configs from TOML: a file or a built-in name in, a validated frozen
:class:`~bugjax.sweep.config.SweepConfig` out, before any compute (``load``; ``parse`` takes a
table already read). Bad input raises a ``BugjaxError`` naming the key and the problem.

Format (every key optional unless marked; units SI)::

    name = "fig11_odometry"                 # default: the file's stem
    description = "..."
    algorithms = ["com", "com1", "bug2"]    # required; names of bugjax.control.ALGORITHMS, or
                                            #   "./my_bug.py:MyBug": an AlgorithmSpec in a file
                                            #   relative to the config (bugjax.control.user)
    time_limit = 300.0                      # s per episode (control ticks of 0.1 s), at most 3600, or
                                            #   a table: the limit scales with each arena's optimal
                                            #   path, clip(per_metre * optimal_length, min, max):
    # time_limit = { per_metre = 16.0, min = 60.0, max = 1200.0 }
    backend = "mjx"                         # "mjx" (batched JAX) or "mujoco" (MuJoCo C, a process pool)
    robot = "planar"                        # or "wheeled" (bugjax.robot.ROBOTS; "encoders" odometry)
    chunk_size = 1024                       # episodes per compiled batch and per Parquet file (<= 2^20),
                                            #   or "auto": the most the device's memory holds
                                            #   (bugjax.sweep.sizing; a resumed sweep keeps its size)

    [arenas]                                # required: generated seeds and/or arena JSON files
    seeds = { start = 0, count = 200 }      # or a list: [3, 7, 11]; at most 100,000 arenas
    files = ["my_arena.json"]               # relative to the config file
    spec = { size = 14.0 }                  # envgen.ArenaSpec overrides for generated arenas
    sizes = [10.0, 14.0, 20.0, 28.0]        # optional: every seed at each side (m), the spec
                                            #   scaled by ArenaSpec.with_size (start, target, clear
                                            #   squares, wall limit); arenas ordered size-major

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

    [episodes]
    seeds = [0]                             # episode seeds (noise streams); same forms as arena seeds

    [trajectories]                          # optional: record trajectories for a subset
    arenas = [0, 1]                         # arena indices (positions in the arena list)
    algorithms = ["com1"]                   # default: all of the sweep's
    every = 5                               # keep every 5th tick

    [control]                               # optional: controller tunables (bugjax.control.ControlParams)
    corner_reach = 1.0                      #   by field name: numbers >= 0, model switches and
                                            #   wall_side as listed ints; default: the study's

Identical noise points from several grids are kept once, in first-seen order. Every size, count
and duration is bounded (``bugjax.limits``): 50 million episodes, 100,000 episode seeds, 4 GiB of
recorded trajectory ticks.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
import tomllib
from pathlib import Path

from bugjax import limits
from bugjax.errors import BugjaxError, closest
from bugjax.sweep.config import (AUTO, BACKENDS, DEFAULT_CHUNK, DEFAULT_FP_MODEL, DEFAULT_ODOMETRY_MODEL, MAX_EPISODES,
                                 NOISE_AXES, NOT_CONTROL, PROBABILITY_AXES, SEED_MAX, SENSOR_AXES, WHEEL_AXES,
                                 ArenaRef, NoisePoint, SweepConfig, TimeLimit, Trajectories)

_TOP = ("name", "description", "algorithms", "time_limit", "backend", "chunk_size", "arenas", "noise",
        "episodes", "trajectories", "control", "robot")
_ARENAS = ("seeds", "files", "spec", "sizes")
_TIME_LIMIT = ("per_metre", "min", "max")
_MODELS = ("odometry_model", "fp_model")
_NOISE = (*NOISE_AXES, *_MODELS, *WHEEL_AXES, *SENSOR_AXES, "grid", "points")
_GRID = (*NOISE_AXES, *_MODELS, *WHEEL_AXES, *SENSOR_AXES)
_EPISODES = ("seeds",)
_TRAJECTORIES = ("arenas", "algorithms", "every")


def _fail(where: str, message: str):
    raise BugjaxError(f"{where}: {message}")


def _keys(table, known, where: str) -> dict:
    if not isinstance(table, dict):
        _fail(where, f"must be a table, got {type(table).__name__}")
    for key in table:
        if key not in known:
            _fail(where, f"unknown key {key!r}{closest(key, known)}; known: {', '.join(known)}")
    return table


def _number(value, where: str, lo=None, hi=None, positive=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _fail(where, f"must be a finite number, got {value!r}")
    value = float(value)
    if positive and value <= 0:
        _fail(where, f"must be > 0, got {value:g}")
    if lo is not None and value < lo:
        _fail(where, f"must be >= {lo:g}, got {value:g}" + (" (noise cannot be negative)" if lo == 0 else ""))
    if hi is not None and value > hi:
        _fail(where, f"must be <= {hi:g}, got {value:g}" + (" (a probability is in [0, 1])" if hi == 1 else ""))
    return value


def _int(value, where: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(where, f"must be an integer, got {value!r}")
    if not lo <= value <= hi:
        _fail(where, f"must be in [{lo}, {hi}], got {value}")
    return value


def _list(value, where: str) -> list:
    items = value if isinstance(value, list) else [value]
    if not items:
        _fail(where, "must not be empty")
    return items


def _seeds(value, where: str, most: int) -> tuple[int, ...]:
    """Seeds as ``{start, count}`` or a list, at most ``most`` of them."""
    if isinstance(value, dict):
        _keys(value, ("start", "count"), where)
        start = _int(value.get("start", 0), f"{where}.start", 0, SEED_MAX)
        count = _int(value.get("count", 1), f"{where}.count", 1, most)
        if start + count - 1 > SEED_MAX:
            _fail(where, f"seeds {start}..{start + count - 1} pass the largest seed {SEED_MAX}")
        return tuple(range(start, start + count))
    items = _list(value, where)
    if len(items) > most:
        _fail(where, f"lists {len(items)} seeds, more than {most}")
    seeds = tuple(_int(s, f"{where}[{i}]", 0, SEED_MAX) for i, s in enumerate(items))
    if len(set(seeds)) != len(seeds):
        dup = next(s for s in seeds if seeds.count(s) > 1)
        _fail(where, f"seed {dup} is listed twice")
    return seeds


def _algorithms(value, where: str, base: Path | None = None):
    """(names, user algorithms): built-in names, and ``file.py:NAME`` references (relative to
    ``base``) loaded and named by their spec, each with its file's SHA-256."""
    from bugjax.control import ALGORITHMS
    from bugjax.control import user
    from bugjax.errors import lookup

    names, users = [], []
    for i, a in enumerate(_list(value, where)):
        if not isinstance(a, str):
            _fail(f"{where}[{i}]", f"must be an algorithm name, got {a!r}")
        try:
            if user.is_reference(a):
                spec = user.load(a, base)
                path, attr = user.split(a, base)
                if spec.name in ALGORITHMS:
                    raise BugjaxError(f"algorithm file {path}: name {spec.name!r} is a built-in algorithm's; "
                                      "give the spec another name")
                users.append((spec.name, f"{path}:{attr}", user.file_sha256(a, base)))
                a = spec.name
            else:
                lookup(ALGORITHMS, a, "algorithm")
        except BugjaxError as exc:
            _fail(f"{where}[{i}]", str(exc))
        if a in names:
            _fail(where, f"algorithm {a!r} is listed twice")
        names.append(a)
    return tuple(names), tuple(users)


def _models(value, where: str, key: str) -> list[str]:
    """The model names of ``key`` (``odometry_model`` or ``fp_model``), validated against their registry."""
    from bugjax.errors import lookup
    from bugjax.noise import FP_MODELS, ODOMETRY_MODELS

    registry, what, article = {"odometry_model": (ODOMETRY_MODELS, "odometry model", "an"),
                               "fp_model": (FP_MODELS, "false-positive model", "a")}[key]
    out = []
    for i, m in enumerate(_list(value, where)):
        if not isinstance(m, str):
            _fail(f"{where}[{i}]", f"must be {article} {what} name, got {m!r}")
        try:
            lookup(registry, m, what)
        except BugjaxError as exc:
            _fail(where, str(exc))
        out.append(m)
    return out


def _axis(table: dict, axis: str, where: str, as_list: bool) -> list[float]:
    value = table.get(axis, 0.0)
    items = _list(value, f"{where}.{axis}") if as_list else [value]
    if not as_list and isinstance(value, list):
        _fail(f"{where}.{axis}", "a point takes one value per axis; use [[noise.grid]] for lists")
    hi = 1.0 if axis in PROBABILITY_AXES else None
    values = [_number(v, f"{where}.{axis}" + (f"[{i}]" if isinstance(value, list) else ""), lo=0.0, hi=hi)
              for i, v in enumerate(items)]
    if len(set(values)) != len(values):
        _fail(f"{where}.{axis}", "lists a value twice")
    return values


def _grid(table: dict, where: str, as_list: bool = True) -> list[NoisePoint]:
    _keys(table, _GRID, where)
    axes = {a: _axis(table, a, where, as_list) for a in NOISE_AXES}
    models = {}
    for key, default in (("odometry_model", DEFAULT_ODOMETRY_MODEL), ("fp_model", DEFAULT_FP_MODEL)):
        raw = table.get(key, default)
        if not as_list and isinstance(raw, list):
            _fail(f"{where}.{key}", "a point takes one model; use [[noise.grid]] for lists")
        models[key] = _models(raw, f"{where}.{key}", key)
    wheel = {}
    for axis, (default, lo, hi) in {**WHEEL_AXES, **SENSOR_AXES}.items():
        raw = table.get(axis, default)
        if not as_list and isinstance(raw, list):
            _fail(f"{where}.{axis}", "a point takes one value per axis; use [[noise.grid]] for lists")
        items = _list(raw, f"{where}.{axis}")
        if axis == "encoder_ticks":
            wheel[axis] = [_int(v, f"{where}.{axis}", lo, hi) for v in items]
        else:
            wheel[axis] = [_number(v, f"{where}.{axis}", lo=lo, hi=hi) for v in items]
        if len(set(wheel[axis])) != len(wheel[axis]):
            _fail(f"{where}.{axis}", "lists a value twice")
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


def _noise(table, where: str = "noise") -> tuple[NoisePoint, ...]:
    table = _keys(table, _NOISE, where)
    points: list[NoisePoint] = []
    direct = {k: v for k, v in table.items() if k in _GRID}
    grids = table.get("grid", [])
    explicit = table.get("points", [])
    for key, value in (("grid", grids), ("points", explicit)):
        if not isinstance(value, list) or not all(isinstance(t, dict) for t in value):
            _fail(f"{where}.{key}", "must be an array of tables ([[noise.grid]] / [[noise.points]])")
    if direct or not (grids or explicit):
        points += _grid(direct, where)
    for i, g in enumerate(grids):
        points += _grid(g, f"{where}.grid[{i}]")
    for i, p in enumerate(explicit):
        points += _grid(p, f"{where}.points[{i}]", as_list=False)
    return tuple(dict.fromkeys(points))


def _arenas(table, base: Path, where: str = "arenas") -> tuple[tuple[ArenaRef, ...], tuple]:
    from envgen import ArenaError, ArenaSpec

    table = _keys(table, _ARENAS, where)
    if "seeds" not in table and "files" not in table:
        _fail(where, "needs seeds (e.g. seeds = { start = 0, count = 20 }) or files = [...]")
    seeds = _seeds(table["seeds"], f"{where}.seeds", limits.MAX_ARENAS) if "seeds" in table else ()
    spec = table.get("spec", {})
    try:
        generator = ArenaSpec.from_dict(spec, where=f"{where}.spec")
        generator.check_generator()
    except ArenaError as exc:
        raise BugjaxError(str(exc)) from None
    sizes = _sizes(table["sizes"], generator, f"{where}.sizes") if "sizes" in table else (0.0,)
    if "sizes" in table and not seeds:
        _fail(f"{where}.sizes", "applies to generated arenas; give seeds too")
    refs = [ArenaRef(seed=s, size=z) for z in sizes for s in seeds]
    for i, f in enumerate(_list(table.get("files", []), f"{where}.files") if "files" in table else []):
        if not isinstance(f, str):
            _fail(f"{where}.files[{i}]", f"must be a path, got {f!r}")
        path = (base / f).resolve()
        try:
            data = path.read_bytes()
        except OSError as exc:
            _fail(f"{where}.files[{i}]", f"cannot read arena file {str(path)!r} ({exc.strerror or exc})")
        refs.append(ArenaRef(file=str(path), file_sha256=hashlib.sha256(data).hexdigest()))
    if len(set(refs)) != len(refs):
        _fail(where, "lists the same arena twice")
    return tuple(refs), tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in spec.items()))


def _sizes(value, base, where: str) -> tuple[float, ...]:
    """Arena sides (m) for ``[arenas] sizes``: each one the generator can lay out from ``base``."""
    from envgen import ArenaError

    items = _list(value, where)
    sizes = tuple(_number(v, f"{where}[{i}]", positive=True, hi=None) for i, v in enumerate(items))
    for i, z in enumerate(sizes):
        if z > limits.MAX_ARENA_SIZE:
            _fail(f"{where}[{i}]", f"must be <= {limits.MAX_ARENA_SIZE:g} m, got {z:g}")
        try:
            base.with_size(z).check_generator()
        except ArenaError as exc:
            _fail(f"{where}[{i}]", str(exc))
    if len(set(sizes)) != len(sizes):
        _fail(where, "lists a size twice")
    return sizes


def _time_limit(value, where: str) -> tuple[float, TimeLimit | None]:
    """``time_limit``: seconds, or ``{per_metre, min, max}`` (the limit scaling with the optimal
    path); returns (the most seconds an episode gets, the scaling rule or None)."""
    if not isinstance(value, dict):
        seconds = _number(value, where, positive=True)
        rule = None
    else:
        _keys(value, _TIME_LIMIT, where)
        if "per_metre" not in value:
            _fail(where, "needs per_metre (s per metre of optimal path), "
                  "e.g. { per_metre = 20.0, max = 1500.0 }")
        per = _number(value["per_metre"], f"{where}.per_metre", positive=True)
        lo = _number(value.get("min", 0.0), f"{where}.min", lo=0)
        seconds = _number(value.get("max", limits.MAX_TIME_LIMIT), f"{where}.max", positive=True)
        if lo > seconds:
            _fail(where, f"min {lo:g} s is above max {seconds:g} s")
        rule = TimeLimit(per, lo, seconds)
    if seconds > limits.MAX_TIME_LIMIT:
        _fail(where + (".max" if rule else ""),
              f"must be <= {limits.MAX_TIME_LIMIT:g} s per episode, got {seconds:g}")
    return seconds, rule


def _trajectories(table, n_arenas: int, algorithms, where: str = "trajectories") -> Trajectories:
    table = _keys(table, _TRAJECTORIES, where)
    if not table:
        return Trajectories()
    raw = table.get("arenas", [0])
    arenas = tuple(_int(a, f"{where}.arenas[{i}]", 0, n_arenas - 1) for i, a in enumerate(_list(raw, f"{where}.arenas")))
    algos = tuple(_list(table["algorithms"], f"{where}.algorithms")) if "algorithms" in table else tuple(algorithms)
    for a in algos:
        if a not in algorithms:
            _fail(f"{where}.algorithms", f"{a!r} is not one of the sweep's algorithms {list(algorithms)}"
                  f"{closest(str(a), algorithms)}")
    if len(set(algos)) != len(algos):
        _fail(f"{where}.algorithms", "an algorithm is listed twice")
    every = _int(table.get("every", 1), f"{where}.every", 1, 10_000)
    return Trajectories(tuple(sorted(set(arenas))), algos, every)


def parse(data: dict, source: str = "<config>", base: Path | None = None, backend: str | None = None,
          chunk_size: int | str | None = None) -> SweepConfig:
    """Validate a parsed TOML table; ``backend``/``chunk_size`` override the config's (CLI flags)."""
    base = Path(base) if base is not None else Path.cwd()
    _keys(data, _TOP, source)
    name = data.get("name", Path(source).stem)
    description = data.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            _fail(f"{source}: {key}", f"must be a string, got {value!r}")
    if not name or any(c in name for c in "/\\\0"):
        _fail(f"{source}: name", f"must be a plain file name, got {name!r}")
    if "algorithms" not in data:
        _fail(source, 'needs algorithms = [...] (e.g. ["com", "com1", "bug2", "alg1", "alg2", "wf"])')
    if "arenas" not in data:
        _fail(source, "needs an [arenas] table with seeds or files")
    algorithms, users = _algorithms(data["algorithms"], f"{source}: algorithms", base)
    arenas, spec = _arenas(data["arenas"], base, f"{source}: arenas")
    noise = _noise(data.get("noise", {}), f"{source}: noise")
    seeds = _seeds(_keys(data.get("episodes", {}), _EPISODES, f"{source}: episodes").get("seeds", [0]),
                   f"{source}: episodes.seeds", limits.MAX_EPISODE_SEEDS)
    time_limit, scaling = _time_limit(data.get("time_limit", 300.0), f"{source}: time_limit")
    chosen = backend if backend is not None else data.get("backend", "mjx")
    if chosen not in BACKENDS:
        _fail(f"{source}: backend", f"unknown backend {chosen!r}{closest(str(chosen), BACKENDS)}; known: {', '.join(BACKENDS)}")
    chunk = parse_chunk_size(chunk_size if chunk_size is not None else data.get("chunk_size", DEFAULT_CHUNK),
                             f"{source}: chunk_size" if chunk_size is None else "--chunk-size")
    traj = _trajectories(data.get("trajectories", {}), len(arenas), algorithms, f"{source}: trajectories")
    control = _control(data.get("control", {}), f"{source}: control")
    robot = _robot(data.get("robot", "planar"), noise, f"{source}: robot")
    config = SweepConfig(name, description, algorithms, arenas, spec, noise, seeds, time_limit, chosen, chunk,
                         traj, source, control, robot, users, scaling)
    if config.n_episodes > MAX_EPISODES:
        _fail(source, f"{config.n_episodes} episodes is more than {MAX_EPISODES}; split the sweep")
    if len(arenas) > limits.MAX_ARENAS:
        _fail(f"{source}: arenas", f"{len(arenas)} arenas is more than {limits.MAX_ARENAS}; split the sweep")
    recorded = len(traj.arenas) * len(traj.algorithms) * len(noise) * len(seeds) * config.ticks * limits.RECORD_BYTES
    if recorded > limits.MAX_TRAJECTORY_BYTES:
        _fail(f"{source}: trajectories", f"would record {recorded / 2**30:.1f} GiB of ticks (more than "
              f"{limits.MAX_TRAJECTORY_BYTES / 2**30:.0f} GiB); record fewer arenas or algorithms")
    return config


def parse_chunk_size(value, where: str) -> int | str:
    """``chunk_size`` / ``--chunk-size``: episodes in [1, MAX_BATCH], or ``"auto"`` (a CLI value
    arrives as text: digits are read as the integer)."""
    if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
        value = int(value)
    if value == AUTO:
        return AUTO
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(where, f'must be an integer in [1, {limits.MAX_BATCH}] or "auto", got {value!r}')
    return _int(value, where, 1, limits.MAX_BATCH)


def _robot(value, noise, where: str) -> str:
    """``robot``: a ``bugjax.robot.ROBOTS`` name; the ``encoders`` odometry needs the wheeled one."""
    from bugjax.errors import lookup
    from bugjax.robot import ROBOTS

    if not isinstance(value, str):
        _fail(where, f"must be a robot name, got {value!r}")
    try:
        lookup(ROBOTS, value, "robot")
    except BugjaxError as exc:
        _fail(where, str(exc))
    if value != "wheeled" and any(p.odometry_model == "encoders" for p in noise):
        _fail(where, 'odometry_model "encoders" reads wheel joints; set robot = "wheeled"')
    return value


def _control(table, where: str) -> tuple[tuple[str, float], ...]:
    """``[control]``: ControlParams fields (bugjax.control.params) -> numbers: the int fields one of
    their listed values (``INT_VALUES``), the others finite and >= 0 (0 switches a margin off)."""
    import dataclasses

    from bugjax.control import ControlParams
    from bugjax.control.params import INT_VALUES

    known = tuple(f.name for f in dataclasses.fields(ControlParams) if f.name not in NOT_CONTROL)
    _keys(table, known, where)

    def value(k, v):
        if k not in INT_VALUES:
            return _number(v, f"{where}.{k}", lo=0)
        allowed = INT_VALUES[k]
        if isinstance(v, bool) or not isinstance(v, int) or v not in allowed:
            _fail(f"{where}.{k}", f"must be one of {', '.join(map(str, allowed))}, got {v!r}")
        return float(v)

    return tuple(sorted((k, value(k, v)) for k, v in table.items()))


def load(path, backend: str | None = None, chunk_size: int | str | None = None) -> SweepConfig:
    """Read and validate the TOML config at ``path``, or a built-in one by name (``quick``)."""
    from bugjax.sweep import builtin

    text, source, base = builtin.resolve(path)
    if text is None:
        try:
            text = Path(source).read_text()
        except OSError as exc:
            raise BugjaxError(f"cannot read config {source!r} ({exc.strerror or exc}); "
                              f"give a TOML file or a built-in name: {', '.join(builtin.names())}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise BugjaxError(f"{source}: not valid TOML ({exc})") from None
    return parse(data, source=source, base=base, backend=backend, chunk_size=chunk_size)
