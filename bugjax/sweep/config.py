"""Sweep configs: TOML in, a validated frozen :class:`SweepConfig` out, before any compute.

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

The sensor axes (``SENSOR_AXES``: range noise, NLOS, the aliasing scale) enter a point's hashed
form only where they differ from their defaults (``alias_scale`` always under the ``aliasing``
model), so configs without them keep the hashes they had.

Identical noise points from several grids are kept once, in first-seen order. Every size, count
and duration is bounded (``bugjax.limits``): 50 million episodes, 100,000 episode seeds, 4 GiB of
recorded trajectory ticks.

Versioned results: the config hash is the SHA-256 of the canonical JSON of everything in the
config that changes episode results: algorithms, arenas (generated by seed with the spec
overrides; files by content), every noise point with both its models, episode seeds, the time
limit, the backend, every ``ControlParams`` value (defaults included, not only the ``[control]``
overrides, so a changed default changes the hash) and the robot (``robot``) and its MJCF, by content.
Name, description, chunk size and the trajectory subset are left out. The code that turns a config
into episodes has its own hash, the code version (``bugjax.sweep.version``). Both go into the
manifest and every result row; resuming needs both to match, and ``bugjax report`` refuses to mix
code versions unless ``--allow-mixed-versions``. A user algorithm enters the hash by its
file's content (``user_algorithms``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from bugjax import limits
from bugjax.errors import BugjaxError, closest

BACKENDS = ("mjx", "mujoco")
NOISE_AXES = ("odometry_sigma", "p_fp", "p_fn", "distance_sigma")
PROBABILITY_AXES = ("p_fp", "p_fn")
DEFAULT_ODOMETRY_MODEL = "heading"
DEFAULT_FP_MODEL = "tick"
SEED_MAX = limits.SEED_MAX
MAX_EPISODES = limits.MAX_EPISODES
AUTO = "auto"  # chunk_size sized to device memory when the sweep starts (bugjax.sweep.sizing)
DEFAULT_CHUNK = 1024
# Wheeled-robot axes of a noise point: (default, lowest, highest); encoder_ticks is an integer.
WHEEL_AXES = {"wheel_radius_mismatch": (0.0, -0.4, 0.4), "wheel_base_error": (0.0, -0.4, 0.4),
              "encoder_ticks": (0, 0, 1_000_000), "calibration_sigma": (0.0, 0.0, 0.1),
              "floor_friction": (1.0, 0.01, 10.0)}
# Sensor axes of a noise point (bugjax.noise): (default, lowest, highest).
SENSOR_AXES = {"range_sigma": (0.0, 0.0, limits.MAX_RANGE_SIGMA), "range_dropout": (0.0, 0.0, 1.0),
               "range_spurious": (0.0, 0.0, 1.0), "nlos_bias": (0.0, 0.0, limits.MAX_NLOS),
               "nlos_sigma": (0.0, 0.0, limits.MAX_NLOS), "alias_scale": (0.1, 1e-3, limits.MAX_ALIAS_SCALE)}
# ControlParams fields that [control] does not set: the recognition rates and FP model come from [noise].
NOT_CONTROL = ("p_fp", "p_fn", "fp_model", "alias_scale")

_TOP = ("name", "description", "algorithms", "time_limit", "backend", "chunk_size", "arenas", "noise",
        "episodes", "trajectories", "control", "robot")
_ARENAS = ("seeds", "files", "spec", "sizes")
_TIME_LIMIT = ("per_metre", "min", "max")
_MODELS = ("odometry_model", "fp_model")
_NOISE = (*NOISE_AXES, *_MODELS, *WHEEL_AXES, *SENSOR_AXES, "grid", "points")
_GRID = (*NOISE_AXES, *_MODELS, *WHEEL_AXES, *SENSOR_AXES)
_EPISODES = ("seeds",)
_TRAJECTORIES = ("arenas", "algorithms", "every")


@dataclass(frozen=True)
class NoisePoint:
    """One combination of the noise parameters, as the rollout's per-episode noise PyTree takes."""

    odometry_sigma: float = 0.0
    odometry_model: str = DEFAULT_ODOMETRY_MODEL
    p_fp: float = 0.0
    p_fn: float = 0.0
    distance_sigma: float = 0.0
    fp_model: str = DEFAULT_FP_MODEL
    wheel_radius_mismatch: float = 0.0
    wheel_base_error: float = 0.0
    encoder_ticks: int = 0
    calibration_sigma: float = 0.0
    floor_friction: float = 1.0
    range_sigma: float = 0.0
    range_dropout: float = 0.0
    range_spurious: float = 0.0
    nlos_bias: float = 0.0
    nlos_sigma: float = 0.0
    alias_scale: float = 0.1

    def canonical(self) -> dict:
        """The hashed form: every field, both models included; the sensor axes only where they
        are not their defaults (``alias_scale`` always under the ``aliasing`` model)."""
        out = dict(vars(self))
        for axis, (default, _, _) in SENSOR_AXES.items():
            if out[axis] == default and not (axis == "alias_scale" and self.fp_model == "aliasing"):
                del out[axis]
        return out

    def params(self):
        """This point's ``bugjax.noise.NoiseParams`` (scalar leaves): the one translation of a
        sweep's noise point into the episode's noise, for every backend."""
        from bugjax.noise import make_noise

        return make_noise(self.odometry_sigma, self.odometry_model, self.p_fp, self.p_fn, self.distance_sigma,
                          self.fp_model, self.wheel_radius_mismatch, self.wheel_base_error, self.encoder_ticks,
                          self.calibration_sigma, self.floor_friction, self.range_sigma, self.range_dropout,
                          self.range_spurious, self.nlos_bias, self.nlos_sigma, self.alias_scale)


@dataclass(frozen=True)
class ArenaRef:
    """One arena of the sweep: generated from ``seed`` with the spec overrides (at side ``size``
    when it is not 0, ``ArenaSpec.with_size``), or read from ``file``."""

    seed: int | None = None
    file: str = ""  # absolute path
    file_sha256: str = ""
    size: float = 0.0  # m; 0: the spec's own size

    def canonical(self) -> dict:
        """The hashed form (``size`` only when given, so configs without sizes keep their hashes)."""
        if self.file:
            return {"file_sha256": self.file_sha256}
        return {"seed": self.seed, **({"size": self.size} if self.size else {})}


@dataclass(frozen=True)
class TimeLimit:
    """An episode time limit that scales with the arena: ``clip(per_metre * optimal_length, lo, hi)``
    seconds (``per_metre`` 0: a fixed ``hi``)."""

    per_metre: float = 0.0
    lo: float = 0.0
    hi: float = 300.0

    def seconds(self, optimal_length: float) -> float:
        if not self.per_metre:
            return self.hi
        return float(min(max(self.per_metre * optimal_length, self.lo), self.hi))

    def ticks(self, optimal_length: float) -> int:
        """Control ticks (0.1 s) of the limit for an arena of that optimal length."""
        from bugjax.robot import CONTROL_DT

        return int(math.ceil(self.seconds(optimal_length) / CONTROL_DT - 1e-9))

    def canonical(self):
        """The hashed form: the number alone for a fixed limit (the hashes of fixed-limit configs)."""
        if not self.per_metre:
            return self.hi
        return {"per_metre": self.per_metre, "min": self.lo, "max": self.hi}


@dataclass(frozen=True)
class Trajectories:
    arenas: tuple[int, ...] = ()  # arena indices; empty = none recorded
    algorithms: tuple[str, ...] = ()
    every: int = 1


@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep. ``noise`` is the expanded, de-duplicated list of noise points."""

    name: str
    description: str
    algorithms: tuple[str, ...]
    arenas: tuple[ArenaRef, ...]
    spec: tuple[tuple[str, object], ...]  # ArenaSpec overrides, sorted by key
    noise: tuple[NoisePoint, ...]
    seeds: tuple[int, ...]
    time_limit: float
    backend: str
    chunk_size: int | str  # episodes, or AUTO until the engine sizes it (``resolved``)
    trajectories: Trajectories = field(default_factory=Trajectories)
    source: str = ""
    control: tuple[tuple[str, float], ...] = ()  # ControlParams overrides, sorted by name
    robot: str = "planar"  # bugjax.robot.ROBOTS key
    user_algorithms: tuple[tuple[str, str, str], ...] = ()  # (name, "file:attr", file sha256)
    scaling: TimeLimit | None = None  # a time limit scaling with the optimal path (None: fixed)

    @property
    def limit(self) -> TimeLimit:
        """The time limit rule (a fixed one when the config gives a number)."""
        return self.scaling or TimeLimit(hi=self.time_limit)

    def arena_spec(self, ref: ArenaRef):
        """The ``envgen.ArenaSpec`` that generates ``ref`` (the overrides, at the ref's size)."""
        from envgen import ArenaSpec

        spec = ArenaSpec.from_dict(dict(self.spec))
        return spec.with_size(ref.size) if ref.size else spec

    @property
    def robot_model(self) -> str:
        """The robot MJCF (a file of ``bugjax.models``) the episodes run."""
        from bugjax.robot import ROBOTS

        return ROBOTS[self.robot]

    def control_params(self):
        """The ``bugjax.control.ControlParams`` of the episodes: the defaults with ``[control]`` applied."""
        from bugjax.control import ControlParams

        return ControlParams(**dict(self.control))

    def control_values(self) -> dict:
        """Every controller tunable the config fixes, by name (defaults included; JSON-able,
        ``inf`` as a string); the recognition rates and FP model come from the noise points."""
        import dataclasses

        params = self.control_params()
        return {f.name: _json_number(getattr(params, f.name)) for f in dataclasses.fields(params)
                if f.name not in NOT_CONTROL}

    @property
    def registry(self):
        """The run's algorithm registry: the built-ins, then the user algorithms (loaded; a file
        changed since the config was read is refused, so what runs is what the hash names)."""
        from bugjax.control.user import registry_of

        return registry_of(self.user_algorithms)

    @property
    def ticks(self) -> int:
        """Control ticks per episode (0.1 s each); with a scaling limit, the most any episode gets
        (each episode stops at its own arena's limit, ``limit.ticks(optimal_length)``)."""
        from bugjax.robot import CONTROL_DT

        return int(math.ceil(self.time_limit / CONTROL_DT - 1e-9))

    @property
    def n_episodes(self) -> int:
        return len(self.arenas) * len(self.algorithms) * len(self.noise) * len(self.seeds)

    @property
    def auto_chunk(self) -> bool:
        """Whether the chunk size is still ``"auto"`` (sized when the sweep starts)."""
        return self.chunk_size == AUTO

    @property
    def n_chunks(self) -> int:
        if self.auto_chunk:
            raise ValueError(f"{self.name}: chunk_size is still auto; size it first (bugjax.sweep.sizing)")
        return -(-self.n_episodes // self.chunk_size)

    def resolved(self, chunk_size: int) -> "SweepConfig":
        """This config with its chunk size fixed (the hash does not change: layout is not hashed)."""
        return dataclasses.replace(self, chunk_size=int(chunk_size))

    def canonical(self) -> dict:
        """Everything that changes episode results, as plain JSON (the hashed form).

        Layout (``chunk_size``) and the trajectory subset are left out: episodes do not depend
        on how they are chunked or which of them are also recorded tick by tick.
        """
        return {
            "algorithms": list(self.algorithms),
            "arenas": [a.canonical() for a in self.arenas],
            "spec": {k: v for k, v in self.spec},
            "noise": [p.canonical() for p in self.noise],
            "seeds": list(self.seeds),
            "time_limit": self.limit.canonical(),
            "backend": self.backend,
            "robot": self.robot,
            "robot_model": self.robot_model,
            "robot_model_sha256": robot_model_sha256(self.robot_model),
            "control": self.control_values(),
            # Left out when empty, so configs of built-ins only keep their hashes.
            **({"user_algorithms": [{"name": n, "file_sha256": h} for n, _, h in self.user_algorithms]}
               if self.user_algorithms else {}),
        }

    @property
    def hash(self) -> str:
        return _digest(self.canonical())

    @property
    def trajectory_hash(self) -> str:
        """Hash of the results plus the trajectory subset (stored with the trajectory table)."""
        t = self.trajectories
        return _digest({**self.canonical(), "trajectories": [list(t.arenas), list(t.algorithms), t.every]})

    def to_dict(self) -> dict:
        """The canonical form plus layout, trajectories, name, description and source (for manifests)."""
        out = self.canonical()
        out["arenas"] = [a.canonical() if a.file == "" else {"file": a.file, "file_sha256": a.file_sha256}
                         for a in self.arenas]
        t = self.trajectories
        out.update(name=self.name, description=self.description, source=self.source, chunk_size=self.chunk_size,
                   control_overrides=dict(self.control),
                   trajectories={"arenas": list(t.arenas), "algorithms": list(t.algorithms), "every": t.every})
        return out


def robot_model_sha256(name: str = "footbot.xml") -> str:
    """Content hash of the robot MJCF ``name`` of ``bugjax.models`` (its physics options included)."""
    from bugjax.physics.model import robot_xml

    return hashlib.sha256(robot_xml(name).encode()).hexdigest()[:16]


def _json_number(value):
    """``value`` as JSON takes it: finite numbers as they are, ``inf``/``nan`` as strings."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def _digest(obj) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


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
