"""Sweep configs: TOML in, a validated frozen :class:`SweepConfig` out, before any compute.

Format (every key optional unless marked; units SI)::

    name = "fig11_odometry"                 # default: the file's stem
    description = "..."
    algorithms = ["com", "com1", "bug2"]    # required; names of bugjax.control.ALGORITHMS, or
                                            #   "./my_bug.py:MyBug": an AlgorithmSpec in a file
                                            #   relative to the config (bugjax.control.user)
    time_limit = 300.0                      # s per episode (control ticks of 0.1 s)
    backend = "mjx"                         # "mjx" (batched JAX) or "mujoco" (MuJoCo C, a process pool)
    chunk_size = 1024                       # episodes per compiled batch and per Parquet file

    [arenas]                                # required: generated seeds and/or arena JSON files
    seeds = { start = 0, count = 200 }      # or a list: [3, 7, 11]
    files = ["my_arena.json"]               # relative to the config file
    spec = { size = 14.0 }                  # envgen.ArenaSpec overrides for generated arenas

    [noise]                                 # each axis a number or a list; the axes form a grid
    odometry_sigma = [0.0, 0.05, 0.1]       # m per tick, >= 0
    odometry_model = "heading"              # or "isotropic", or a list of both
    p_fp = 0.0                              # per draw while wall following, in [0, 1]
    fp_model = "tick"                       # FP draw every tick, one reversal per obstacle (DESIGN);
                                            #   "paper": a draw per second, every FP reverses
    p_fn = 0.0                              # per obstacle encounter, in [0, 1]
    distance_sigma = 0.0                    # m, >= 0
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

Identical noise points from several grids are kept once, in first-seen order. The config
hash is the SHA-256 of the canonical JSON of everything that changes episode results (arena
files by content, the packaged robot model by content; not name, description, chunk size or the
trajectory subset) and goes into every result row. A noise point's ``fp_model`` enters the
hashed form only when it is not the default ``"tick"``, so configs written before the FP models
existed keep their hash (and their results); the same holds for an empty ``[control]``. A
user algorithm enters the hash by its file's content (``user_algorithms``).
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from bugjax.errors import BugjaxError, closest

BACKENDS = ("mjx", "mujoco")
NOISE_AXES = ("odometry_sigma", "p_fp", "p_fn", "distance_sigma")
PROBABILITY_AXES = ("p_fp", "p_fn")
DEFAULT_ODOMETRY_MODEL = "heading"
DEFAULT_FP_MODEL = "tick"
SEED_MAX = 2**31 - 1
MAX_EPISODES = 50_000_000

_TOP = ("name", "description", "algorithms", "time_limit", "backend", "chunk_size", "arenas", "noise",
        "episodes", "trajectories", "control")
# Controller tunables a config may set ([control]); the recognition rates come from [noise].
_NOT_CONTROL = ("p_fp", "p_fn", "fp_model")
_ARENAS = ("seeds", "files", "spec")
_MODELS = ("odometry_model", "fp_model")
_NOISE = (*NOISE_AXES, *_MODELS, "grid", "points")
_GRID = (*NOISE_AXES, *_MODELS)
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

    def canonical(self) -> dict:
        """The hashed form: every field, ``fp_model`` only where it is not the default."""
        out = dict(vars(self))
        if self.fp_model == DEFAULT_FP_MODEL:
            del out["fp_model"]
        return out


@dataclass(frozen=True)
class ArenaRef:
    """One arena of the sweep: generated from ``seed`` with the spec overrides, or read from ``file``."""

    seed: int | None = None
    file: str = ""  # absolute path
    file_sha256: str = ""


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
    chunk_size: int
    trajectories: Trajectories = field(default_factory=Trajectories)
    source: str = ""
    control: tuple[tuple[str, float], ...] = ()  # ControlParams overrides, sorted by name
    user_algorithms: tuple[tuple[str, str, str], ...] = ()  # (name, "file:attr", file sha256)

    @property
    def registry(self):
        """The run's algorithm registry: the built-ins, then the user algorithms (loaded; a file
        changed since the config was read is refused, so what runs is what the hash names)."""
        from bugjax.control.user import registry_of

        return registry_of(self.user_algorithms)

    @property
    def ticks(self) -> int:
        """Control ticks per episode (0.1 s each)."""
        from bugjax.robot import CONTROL_DT

        return int(math.ceil(self.time_limit / CONTROL_DT - 1e-9))

    @property
    def n_episodes(self) -> int:
        return len(self.arenas) * len(self.algorithms) * len(self.noise) * len(self.seeds)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_episodes // self.chunk_size)

    def canonical(self) -> dict:
        """Everything that changes episode results, as plain JSON (the hashed form).

        Layout (``chunk_size``) and the trajectory subset are left out: episodes do not depend
        on how they are chunked or which of them are also recorded tick by tick.
        """
        return {
            "algorithms": list(self.algorithms),
            "arenas": [{"seed": a.seed} if a.file == "" else {"file_sha256": a.file_sha256} for a in self.arenas],
            "spec": {k: v for k, v in self.spec},
            "noise": [p.canonical() for p in self.noise],
            "seeds": list(self.seeds),
            "time_limit": self.time_limit,
            "backend": self.backend,
            "robot_model_sha256": _robot_model_sha256(),
            # Left out when empty, so configs without [control] keep their hashes.
            **({"control": dict(self.control)} if self.control else {}),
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
        out["arenas"] = [{"seed": a.seed} if a.file == "" else {"file": a.file, "file_sha256": a.file_sha256}
                         for a in self.arenas]
        t = self.trajectories
        out.update(name=self.name, description=self.description, source=self.source, chunk_size=self.chunk_size,
                   trajectories={"arenas": list(t.arenas), "algorithms": list(t.algorithms), "every": t.every})
        return out


def _robot_model_sha256() -> str:
    """Content hash of the packaged robot MJCF (its physics options included)."""
    from bugjax.physics.model import robot_xml

    return hashlib.sha256(robot_xml().encode()).hexdigest()[:16]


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
        _fail(where, f"must be <= {hi:g}, got {value:g} (a probability is in [0, 1])")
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


def _seeds(value, where: str) -> tuple[int, ...]:
    if isinstance(value, dict):
        _keys(value, ("start", "count"), where)
        start = _int(value.get("start", 0), f"{where}.start", 0, SEED_MAX)
        count = _int(value.get("count", 1), f"{where}.count", 1, SEED_MAX)
        if start + count - 1 > SEED_MAX:
            _fail(where, f"seeds {start}..{start + count - 1} pass the largest seed {SEED_MAX}")
        return tuple(range(start, start + count))
    seeds = tuple(_int(s, f"{where}[{i}]", 0, SEED_MAX) for i, s in enumerate(_list(value, where)))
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
    points = []
    for fp_model in models["fp_model"]:
        for model in models["odometry_model"]:
            for o in axes["odometry_sigma"]:
                for fp in axes["p_fp"]:
                    for fn in axes["p_fn"]:
                        for d in axes["distance_sigma"]:
                            points.append(NoisePoint(o, model, fp, fn, d, fp_model))
    return points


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
    refs = [ArenaRef(seed=s) for s in (_seeds(table["seeds"], f"{where}.seeds") if "seeds" in table else ())]
    spec = table.get("spec", {})
    try:
        ArenaSpec.from_dict(spec, where=f"{where}.spec").check_generator()
    except ArenaError as exc:
        raise BugjaxError(str(exc)) from None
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
          chunk_size: int | None = None) -> SweepConfig:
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
                   f"{source}: episodes.seeds")
    time_limit = _number(data.get("time_limit", 300.0), f"{source}: time_limit", positive=True)
    chosen = backend if backend is not None else data.get("backend", "mjx")
    if chosen not in BACKENDS:
        _fail(f"{source}: backend", f"unknown backend {chosen!r}{closest(str(chosen), BACKENDS)}; known: {', '.join(BACKENDS)}")
    chunk = _int(chunk_size if chunk_size is not None else data.get("chunk_size", 1024),
                 f"{source}: chunk_size" if chunk_size is None else "--chunk-size", 1, 10_000_000)
    traj = _trajectories(data.get("trajectories", {}), len(arenas), algorithms, f"{source}: trajectories")
    control = _control(data.get("control", {}), f"{source}: control")
    config = SweepConfig(name, description, algorithms, arenas, spec, noise, seeds, time_limit, chosen, chunk,
                         traj, source, control, users)
    if config.n_episodes > MAX_EPISODES:
        _fail(source, f"{config.n_episodes} episodes is more than {MAX_EPISODES}; split the sweep")
    return config


def _control(table, where: str) -> tuple[tuple[str, float], ...]:
    """``[control]``: ControlParams fields (bugjax.control.params) -> numbers: the int fields one of
    their listed values (``INT_VALUES``), the others finite and >= 0 (0 switches a margin off)."""
    import dataclasses

    from bugjax.control import ControlParams
    from bugjax.control.params import INT_VALUES

    known = tuple(f.name for f in dataclasses.fields(ControlParams) if f.name not in _NOT_CONTROL)
    _keys(table, known, where)

    def value(k, v):
        if k not in INT_VALUES:
            return _number(v, f"{where}.{k}", lo=0)
        allowed = INT_VALUES[k]
        if isinstance(v, bool) or not isinstance(v, int) or v not in allowed:
            _fail(f"{where}.{k}", f"must be one of {', '.join(map(str, allowed))}, got {v!r}")
        return float(v)

    return tuple(sorted((k, value(k, v)) for k, v in table.items()))


def load(path, backend: str | None = None, chunk_size: int | None = None) -> SweepConfig:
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
