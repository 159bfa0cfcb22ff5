"""Sweep configs from TOML: a file or a built-in name in, a validated frozen
:class:`~bugjax._src.sweep.config.SweepConfig` out, before any compute (``load``; ``parse`` takes a
table already read). Bad input raises a ``BugjaxError`` naming the key and the problem. The
``[noise]`` section is ``bugjax._src.sweep.noise_grid``; the checks all sections share, ``bugjax._src.sweep.checks``.

Format (every key optional unless marked; units SI)::

    name = "fig11_odometry"                 # default: the file's stem
    description = "..."
    algorithms = ["com", "com1", "bug2"]    # required; names of bugjax._src.control.ALGORITHMS, or
                                            #   "./my_bug.py:MyBug": an AlgorithmSpec in a file
                                            #   relative to the config (bugjax._src.control.user)
    time_limit = 300.0                      # s per episode (control ticks of 0.1 s), at most 3600, or
                                            #   a table: the limit scales with each arena's optimal
                                            #   path, clip(per_metre * optimal_length, min, max):
    # time_limit = { per_metre = 16.0, min = 60.0, max = 1200.0 }
    backend = "mjx"                         # "mjx" (batched JAX) or "mujoco" (MuJoCo C, a process pool)
    robot = "planar"                        # or "wheeled" (bugjax._src.robot.ROBOTS; "encoders" odometry)
    physics = "jax"                         # MJX's implementation for backend "mjx": "jax", or "warp"
                                            #   (MuJoCo Warp, the bugjax[warp] extra; a CUDA GPU)
    length_metric = "bugjax"                # what normalised_length is: "bugjax" (padded optimum), "study"
                                            #   or "study_path" (the study's analysis scripts; needs its
                                            #   140 x 140 grid): bugjax._src.metrics.LENGTH_METRICS
    chunk_size = 1024                       # episodes per compiled batch and per Parquet file (<= 2^20),
                                            #   or "auto": the most the device's memory holds
                                            #   (bugjax._src.sweep.sizing; a resumed sweep keeps its size)

    [arenas]                                # required: generated seeds and/or arena JSON files
    seeds = { start = 0, count = 200 }      # or a list: [3, 7, 11]; at most 100,000 arenas
    files = ["my_arena.json"]               # relative to the config file
    spec = { size = 14.0 }                  # envgen.ArenaSpec overrides for generated arenas
    sizes = [10.0, 14.0, 20.0, 28.0]        # optional: every seed at each side (m), the spec
                                            #   scaled by ArenaSpec.with_size (start, target, clear
                                            #   squares, wall limit); arenas ordered size-major

    [noise]                                 # noise axes, grids and points: see bugjax._src.sweep.noise_grid

    [episodes]
    seeds = [0]                             # episode seeds (noise streams); same forms as arena seeds

    [trajectories]                          # optional: record trajectories for a subset
    arenas = [0, 1]                         # arena indices (positions in the arena list)
    algorithms = ["com1"]                   # default: all of the sweep's
    every = 5                               # keep every 5th tick

    [control]                               # optional: controller tunables (bugjax._src.control.ControlParams)
    corner_reach = 1.0                      #   by field name: numbers >= 0, model switches and
                                            #   wall_side as listed ints; default: the study's

    [control.near_com]                      # optional: an algorithm's own parameters (its spec's
    radius = 2.5                            #   ``params``), within their declared bounds; a list
    # radius = [2.0, 3.0, 4.0]              #   is an axis: that algorithm's episodes run once per
                                            #   value (per combination, with several), the other
                                            #   algorithms' once; each episode's values are its
                                            #   row's ``params`` column (JSON) and in the hash

Every size, count and duration is bounded (``bugjax._src.limits``): 50 million episodes, 100,000
episode seeds, 4 GiB of recorded trajectory ticks.
"""

from __future__ import annotations

import dataclasses
import hashlib
import tomllib
from pathlib import Path

from bugjax._src import limits
from bugjax._src.control import ALGORITHMS, ControlParams, user
from bugjax._src.control import files as algo_files
from bugjax._src.control.params import INT_VALUES
from bugjax._src.errors import BugjaxError, closest, lookup
from bugjax._src.metrics import LENGTH_METRICS
from bugjax._src.physics.mjx_backend import PHYSICS
from bugjax._src.robot import ROBOTS
from bugjax._src.sweep import builtin, checks
from bugjax._src.sweep.config import (
    AUTO,
    BACKENDS,
    DEFAULT_CHUNK,
    MAX_EPISODES,
    NOT_CONTROL,
    ArenaRef,
    SweepConfig,
    TimeLimit,
    Trajectories,
)
from bugjax._src.sweep.noise_grid import noise_points
from envgen import ArenaError, ArenaSpec
from envgen.paths import STUDY_GRID_SHAPE, STUDY_RESOLUTION

_TOP = ("name", "description", "algorithms", "time_limit", "backend", "chunk_size", "arenas", "noise",
        "episodes", "trajectories", "control", "robot", "length_metric", "physics")
_ARENAS = ("seeds", "files", "spec", "sizes")
_TIME_LIMIT = ("per_metre", "min", "max")
_EPISODES = ("seeds",)
_TRAJECTORIES = ("arenas", "algorithms", "every")


def _algorithms(value, where: str, base: Path | None = None):
    """(names, user algorithms): built-in names, and ``file.py:NAME`` references (relative to
    ``base``) loaded and named by their spec, each with its file's SHA-256."""

    names, users = [], []
    for i, a in enumerate(checks.one_or_more(value, where)):
        if not isinstance(a, str):
            checks.fail(f"{where}[{i}]", f"must be an algorithm name, got {a!r}")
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
            checks.fail(f"{where}[{i}]", str(exc))
        if a in names:
            checks.fail(where, f"algorithm {a!r} is listed twice")
        names.append(a)
    return tuple(names), tuple(users)


def _arenas(table, base: Path, where: str = "arenas") -> tuple[tuple[ArenaRef, ...], tuple]:
    table = checks.keys(table, _ARENAS, where)
    if "seeds" not in table and "files" not in table:
        checks.fail(where, "needs seeds (e.g. seeds = { start = 0, count = 20 }) or files = [...]")
    seeds = checks.seeds(table["seeds"], f"{where}.seeds", limits.MAX_ARENAS) if "seeds" in table else ()
    spec = table.get("spec", {})
    try:
        generator = ArenaSpec.from_dict(spec, where=f"{where}.spec")
        generator.check_generator()
    except ArenaError as exc:
        raise BugjaxError(str(exc)) from None
    sizes = _sizes(table["sizes"], generator, f"{where}.sizes") if "sizes" in table else (0.0,)
    if "sizes" in table and not seeds:
        checks.fail(f"{where}.sizes", "applies to generated arenas; give seeds too")
    refs = [ArenaRef(seed=s, size=z) for z in sizes for s in seeds]
    for i, f in enumerate(checks.one_or_more(table.get("files", []), f"{where}.files") if "files" in table else []):
        if not isinstance(f, str):
            checks.fail(f"{where}.files[{i}]", f"must be a path, got {f!r}")
        path = (base / f).resolve()
        try:
            data = path.read_bytes()
        except OSError as exc:
            checks.fail(f"{where}.files[{i}]", f"cannot read arena file {str(path)!r} ({exc.strerror or exc})")
        refs.append(ArenaRef(file=str(path), file_sha256=hashlib.sha256(data).hexdigest()))
    if len(set(refs)) != len(refs):
        checks.fail(where, "lists the same arena twice")
    return tuple(refs), tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in spec.items()))


def _sizes(value, base, where: str) -> tuple[float, ...]:
    """Arena sides (m) for ``[arenas] sizes``: each one the generator can lay out from ``base``."""

    items = checks.one_or_more(value, where)
    sizes = tuple(checks.number(v, f"{where}[{i}]", positive=True, hi=None) for i, v in enumerate(items))
    for i, z in enumerate(sizes):
        if z > limits.MAX_ARENA_SIZE:
            checks.fail(f"{where}[{i}]", f"must be <= {limits.MAX_ARENA_SIZE:g} m, got {z:g}")
        try:
            base.with_size(z).check_generator()
        except ArenaError as exc:
            checks.fail(f"{where}[{i}]", str(exc))
    if len(set(sizes)) != len(sizes):
        checks.fail(where, "lists a size twice")
    return sizes


def _time_limit(value, where: str) -> tuple[float, TimeLimit | None]:
    """``time_limit``: seconds, or ``{per_metre, min, max}`` (the limit scaling with the optimal
    path); returns (the most seconds an episode gets, the scaling rule or None)."""
    if not isinstance(value, dict):
        seconds = checks.number(value, where, positive=True)
        rule = None
    else:
        checks.keys(value, _TIME_LIMIT, where)
        if "per_metre" not in value:
            checks.fail(where, "needs per_metre (s per metre of optimal path), "
                  "e.g. { per_metre = 20.0, max = 1500.0 }")
        per = checks.number(value["per_metre"], f"{where}.per_metre", positive=True)
        lo = checks.number(value.get("min", 0.0), f"{where}.min", lo=0)
        seconds = checks.number(value.get("max", limits.MAX_TIME_LIMIT), f"{where}.max", positive=True)
        if lo > seconds:
            checks.fail(where, f"min {lo:g} s is above max {seconds:g} s")
        rule = TimeLimit(per, lo, seconds)
    if seconds > limits.MAX_TIME_LIMIT:
        checks.fail(where + (".max" if rule else ""),
              f"must be <= {limits.MAX_TIME_LIMIT:g} s per episode, got {seconds:g}")
    return seconds, rule


def _trajectories(table, n_arenas: int, algorithms, where: str = "trajectories") -> Trajectories:
    table = checks.keys(table, _TRAJECTORIES, where)
    if not table:
        return Trajectories()
    raw = table.get("arenas", [0])
    arenas = tuple(checks.integer(a, f"{where}.arenas[{i}]", 0, n_arenas - 1)
                   for i, a in enumerate(checks.one_or_more(raw, f"{where}.arenas")))
    algos = (tuple(checks.one_or_more(table["algorithms"], f"{where}.algorithms")) if "algorithms" in table
             else tuple(algorithms))
    for a in algos:
        if a not in algorithms:
            checks.fail(f"{where}.algorithms", f"{a!r} is not one of the sweep's algorithms {list(algorithms)}"
                  f"{closest(str(a), algorithms)}")
    if len(set(algos)) != len(algos):
        checks.fail(f"{where}.algorithms", "an algorithm is listed twice")
    every = checks.integer(table.get("every", 1), f"{where}.every", 1, 10_000)
    return Trajectories(tuple(sorted(set(arenas))), algos, every)


def parse(data: dict, source: str = "<config>", base: Path | None = None, backend: str | None = None,
          chunk_size: int | str | None = None, physics: str | None = None) -> SweepConfig:
    """Validate a parsed TOML table; ``backend``/``chunk_size``/``physics`` override the config's (CLI flags)."""
    base = Path(base) if base is not None else Path.cwd()
    checks.keys(data, _TOP, source)
    name = data.get("name", Path(source).stem)
    description = data.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            checks.fail(f"{source}: {key}", f"must be a string, got {value!r}")
    if not name or any(c in name for c in "/\\\0"):
        checks.fail(f"{source}: name", f"must be a plain file name, got {name!r}")
    if "algorithms" not in data:
        checks.fail(source, 'needs algorithms = [...] (e.g. ["com", "com1", "bug2", "alg1", "alg2", "wf"])')
    if "arenas" not in data:
        checks.fail(source, "needs an [arenas] table with seeds or files")
    algorithms, users = _algorithms(data["algorithms"], f"{source}: algorithms", base)
    arenas, spec = _arenas(data["arenas"], base, f"{source}: arenas")
    noise = noise_points(data.get("noise", {}), f"{source}: noise")
    seeds = checks.seeds(checks.keys(data.get("episodes", {}), _EPISODES, f"{source}: episodes").get("seeds", [0]),
                   f"{source}: episodes.seeds", limits.MAX_EPISODE_SEEDS)
    time_limit, scaling = _time_limit(data.get("time_limit", 300.0), f"{source}: time_limit")
    chosen = backend if backend is not None else data.get("backend", "mjx")
    if chosen not in BACKENDS:
        checks.fail(f"{source}: backend",
                    f"unknown backend {chosen!r}{closest(str(chosen), BACKENDS)}; known: {', '.join(BACKENDS)}")
    chunk = parse_chunk_size(chunk_size if chunk_size is not None else data.get("chunk_size", DEFAULT_CHUNK),
                             f"{source}: chunk_size" if chunk_size is None else "--chunk-size")
    traj = _trajectories(data.get("trajectories", {}), len(arenas), algorithms, f"{source}: trajectories")
    control, algo, files = _control(data.get("control", {}), f"{source}: control",
                                    [user.registry_of(users).spec(a) for a in algorithms], base)
    robot = _robot(data.get("robot", "planar"), noise, f"{source}: robot")
    length_metric = data.get("length_metric", "bugjax")
    if not isinstance(length_metric, str) or length_metric not in LENGTH_METRICS:
        checks.fail(f"{source}: length_metric", f"unknown length metric {length_metric!r}"
                    f"{closest(str(length_metric), LENGTH_METRICS)}; known: {', '.join(LENGTH_METRICS)}")
    impl = _physics(physics if physics is not None else data.get("physics", "jax"), chosen,
                    "--physics" if physics is not None else f"{source}: physics")
    config = SweepConfig(name, description, algorithms, arenas, spec, noise, seeds, time_limit, chosen, chunk,
                         traj, source, control, robot, users, scaling, algo, length_metric, files=files,
                         physics=impl)
    _study_grid(config, f"{source}: length_metric")
    algo_files.check_arenas([config.registry.spec(a) for a in config.algorithms], files, generated_seeds(config))
    if config.n_episodes > MAX_EPISODES:
        checks.fail(source, f"{config.n_episodes} episodes is more than {MAX_EPISODES}; split the sweep")
    if len(arenas) > limits.MAX_ARENAS:
        checks.fail(f"{source}: arenas", f"{len(arenas)} arenas is more than {limits.MAX_ARENAS}; split the sweep")
    recorded = len(traj.arenas) * len(traj.algorithms) * len(noise) * len(seeds) * config.ticks * limits.RECORD_BYTES
    if recorded > limits.MAX_TRAJECTORY_BYTES:
        checks.fail(f"{source}: trajectories", f"would record {recorded / 2**30:.1f} GiB of ticks (more than "
              f"{limits.MAX_TRAJECTORY_BYTES / 2**30:.0f} GiB); record fewer arenas or algorithms")
    return config


def _study_grid(config: SweepConfig, where: str) -> None:
    """The study's length metrics need its 140 x 140 map of 0.1 m: generated arenas of another
    size are refused here (arena files once they are read, ``bugjax._src.sweep.arenas``)."""
    if config.length_metric == "bugjax":
        return
    for i, ref in enumerate(config.arenas):
        spec = config.arena_spec(ref) if ref.file == "" else None
        if spec is not None and (round(spec.size / spec.resolution) != STUDY_GRID_SHAPE[0]
                                 or abs(spec.resolution - STUDY_RESOLUTION) > 1e-9):
            checks.fail(where, f"{config.length_metric!r} needs the study's 140 x 140 grid of 0.1 m; arena {i} "
                               f"is {spec.size:g} m at {spec.resolution:g} m: use length_metric = \"bugjax\"")


def parse_chunk_size(value, where: str) -> int | str:
    """``chunk_size`` / ``--chunk-size``: episodes in [1, MAX_BATCH], or ``"auto"`` (a CLI value
    arrives as text: digits are read as the integer)."""
    if isinstance(value, str) and value.strip().lstrip("+-").isdigit():
        value = int(value)
    if value == AUTO:
        return AUTO
    if isinstance(value, bool) or not isinstance(value, int):
        checks.fail(where, f'must be an integer in [1, {limits.MAX_BATCH}] or "auto", got {value!r}')
    return checks.integer(value, where, 1, limits.MAX_BATCH)


def _physics(value, backend: str, where: str) -> str:
    """``physics``: an ``mjx_backend.PHYSICS`` name, other than "jax" only for the MJX backend."""
    if not isinstance(value, str) or value not in PHYSICS:
        checks.fail(where, f"unknown physics {value!r}{closest(str(value), PHYSICS)}; known: {', '.join(PHYSICS)}")
    if value != "jax" and backend != "mjx":
        checks.fail(where, f'physics "{value}" is an MJX implementation; the {backend} backend runs MuJoCo C')
    return value


def _robot(value, noise, where: str) -> str:
    """``robot``: a ``bugjax._src.robot.ROBOTS`` name; the ``encoders`` odometry needs the wheeled one."""

    if not isinstance(value, str):
        checks.fail(where, f"must be a robot name, got {value!r}")
    try:
        lookup(ROBOTS, value, "robot")
    except BugjaxError as exc:
        checks.fail(where, str(exc))
    if value != "wheeled" and any(p.odometry_model == "encoders" for p in noise):
        checks.fail(where, 'odometry_model "encoders" reads wheel joints; set robot = "wheeled"')
    return value


def _control(table, where: str, specs=(), base=None) -> tuple[tuple[tuple[str, float], ...], tuple, tuple]:
    """``[control]``: ControlParams fields (bugjax._src.control.params) -> numbers: the int fields one of
    their listed values (``INT_VALUES``), the others finite and >= 0 (0 switches a margin off); and
    ``[control.<algorithm>]`` tables of the sweep's ``specs`` (``_algorithm_params``; its file
    settings, paths relative to ``base``, by ``control.files.row``).
    Returns (flat overrides, ``SweepConfig.algo``, ``SweepConfig.files``)."""

    if not isinstance(table, dict):
        checks.fail(where, f"must be a table, got {table!r}")
    by_name = {s.name: s for s in specs}
    flat = {k: v for k, v in table.items() if not (isinstance(v, dict) and k in by_name)}
    known = tuple(f.name for f in dataclasses.fields(ControlParams) if f.name not in NOT_CONTROL)
    try:
        checks.keys(flat, known, where)
    except BugjaxError as exc:
        if any(isinstance(v, dict) for v in flat.values()):  # a table of an algorithm not in the sweep
            bad = next(k for k, v in flat.items() if isinstance(v, dict))
            checks.fail(f"{where}.{bad}", f"is not one of the sweep's algorithms {list(by_name)}"
                        f"{closest(bad, list(by_name))}")
        raise exc
    tables = {k: v for k, v in table.items() if k in by_name and isinstance(v, dict)}
    algo = tuple(row for k, v in tables.items()
                 for row in _algorithm_params(by_name[k], {n: x for n, x in v.items() if n not in by_name[k].files},
                                              f"{where}.{k}"))
    files = tuple(algo_files.row(by_name[k], n, x, f"{where}.{k}", base)
                  for k, v in tables.items() for n, x in v.items() if n in by_name[k].files)

    def value(k, v):
        if k not in INT_VALUES:
            return checks.number(v, f"{where}.{k}", lo=0)
        allowed = INT_VALUES[k]
        if isinstance(v, bool) or not isinstance(v, int) or v not in allowed:
            checks.fail(f"{where}.{k}", f"must be one of {', '.join(map(str, allowed))}, got {v!r}")
        return float(v)

    return tuple(sorted((k, value(k, v)) for k, v in flat.items())), tuple(sorted(algo)), tuple(sorted(files))


def _algorithm_params(spec, table: dict, where: str) -> list:
    """``[control.<algorithm>]``: declared parameter -> a value or a list of values (an axis), each
    within the parameter's bounds; rows ``(algorithm, param, values)``."""
    declared = {q.name: q for q in spec.params}
    rows = []
    for k, v in table.items():
        try:
            q = lookup(declared, k, f"parameter of algorithm {spec.name}")
        except BugjaxError as exc:
            checks.fail(f"{where}.{k}", str(exc) if declared else f"algorithm {spec.name} declares no parameters")
        values = checks.one_or_more(v, f"{where}.{k}")
        try:
            values = tuple(q.check(x, f"{spec.name}.{k}") for x in values)
        except BugjaxError as exc:
            checks.fail(f"{where}.{k}", str(exc))
        if len(set(values)) != len(values):
            checks.fail(f"{where}.{k}", "lists a value twice")
        rows.append((spec.name, k, values))
    return rows


def load(path, backend: str | None = None, chunk_size: int | str | None = None,
         physics: str | None = None) -> SweepConfig:
    """Read and validate the TOML config at ``path``, or a built-in one by name (``quick``)."""

    text, source, base = builtin.resolve(path)
    data = read_toml(source, "config", f"give a TOML file or a built-in name: {', '.join(builtin.names())}", text)
    return parse(data, source=source, base=base, backend=backend, chunk_size=chunk_size, physics=physics)


def read_toml(source, what: str, hint: str = "", text: str | None = None) -> dict:
    """The TOML table of the file ``source`` (or of ``text`` when given); an unreadable file, one
    that is not text or not TOML is a one-line BugjaxError naming it as ``what`` (with ``hint``)."""
    tail = f"; {hint}" if hint else ""
    if text is None:
        try:
            text = Path(source).read_text()
        except OSError as exc:
            raise BugjaxError(f"cannot read {what} {str(source)!r} ({exc.strerror or exc}){tail}") from None
        except UnicodeDecodeError:
            raise BugjaxError(f"{source}: not a text file, so not a TOML {what}{tail}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise BugjaxError(f"{source}: not valid TOML ({exc})") from None


def with_params(config: SweepConfig, values: dict) -> SweepConfig:
    """``config`` with ``values`` (``{(algorithm, param): value}``, the CLI's ``--set``) replacing
    the parameters' ``[control.<algorithm>]`` values, each checked like those (a file setting's
    value is a path, relative to the working folder)."""
    specs = {a: config.registry.spec(a) for a in config.algorithms}
    rows = {(a, n): v for a, n, v in config.algo}
    files = {(a, n): (a, n, p, h) for a, n, p, h in config.files}
    for (alg, name), value in values.items():
        if alg not in specs:
            raise BugjaxError(f"--set {alg}.{name}: {alg!r} is not one of the sweep's algorithms "
                              f"{list(specs)}{closest(alg, list(specs))}")
        if name in specs[alg].files:
            files[(alg, name)] = algo_files.row(specs[alg], name, value, f"--set {alg}")
            continue
        (row,) = _algorithm_params(specs[alg], {name: value}, f"--set {alg}")
        rows[(alg, name)] = row[2]
    algo_files.check_arenas(list(specs.values()), list(files.values()), generated_seeds(config))
    return dataclasses.replace(config, algo=tuple(sorted((a, n, v) for (a, n), v in rows.items())),
                               files=tuple(sorted(files.values())))


def generated_seeds(config: SweepConfig) -> tuple[int, ...]:
    """The seeds of the config's arenas generated by the default generator at its own size (the
    arenas a policy trains on; other overrides or sizes make other arenas of a seed)."""
    if config.spec:
        return ()
    return tuple(r.seed for r in config.arenas if r.seed is not None and not r.size)
