"""The training config (``bugjax train CONFIG``), a TOML file, validated into ``TrainConfig``.

    name = "navigator"
    test_config = "learned_vs_bugs.toml"   # the study it will be scored in: its arena seeds are
                                           #   the test set, and training seeds must avoid them
    [policy]
    architecture = "gru"                   # "mlp" or "gru" (bugjax._src.control.network)
    hidden = 16                            # units, 1..64
    [strategy]
    name = "open_es"                       # "open_es", "snes" or "cma_es" (evosax)
    population = 64                        # even, 4..65536
    generations = 100                      # 1..100000
    sigma = 0.1                            # initial search width
    learning_rate = 0.05                   # open_es / snes only
    seed = 0
    [arenas]
    seeds = { start = 100000, count = 256 } # the training pool (disjoint from the test seeds)
    per_generation = 32                    # arenas each generation draws from the pool
    [episodes]
    time_limit = 120.0                     # s per training episode (0.1 s ticks)
    per_arena = 1                          # noise draws per arena and generation
    [noise]                                # domain randomisation: each episode draws uniformly
    odometry_model = "heading"             #   from each [lo, hi] (a number: fixed)
    odometry_sigma = [0.0, 0.2]
    distance_sigma = [0.0, 3.0]
    [checkpoint]
    every = 10                             # generations between checkpoints (and the last one)

Everything an episode of training depends on is here and is recorded in each checkpoint.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from bugjax._src import limits
from bugjax._src.control import network
from bugjax._src.errors import lookup
from bugjax._src.sweep import checks, toml_config

STRATEGIES = ("open_es", "snes", "cma_es")
MAX_POPULATION = 65_536
MAX_GENERATIONS = 100_000
_TOP = ("name", "description", "test_config", "policy", "strategy", "arenas", "episodes", "noise", "checkpoint")
_RANGES = {"odometry_sigma": limits.MAX_ODOMETRY_SIGMA, "distance_sigma": limits.MAX_DISTANCE_SIGMA}


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    name: str
    description: str
    architecture: str
    hidden: int
    strategy: str
    population: int
    generations: int
    sigma: float
    learning_rate: float
    seed: int
    train_seeds: tuple[int, ...]
    per_generation: int
    time_limit: float
    per_arena: int
    odometry_model: str
    noise: tuple[tuple[str, tuple[float, float]], ...]  # axis -> (lo, hi), sorted
    every: int
    test_config: str = ""  # absolute path, or "" (no test set named)
    test_seeds: tuple[int, ...] = ()
    source: str = ""

    @property
    def ticks(self) -> int:
        return round(self.time_limit * 10)

    def to_dict(self) -> dict:
        """The config as JSON (recorded in every checkpoint; ``test_seeds`` as a count)."""
        out = dataclasses.asdict(self)
        out["train_seeds"] = {"start": self.train_seeds[0], "count": len(self.train_seeds)} \
            if self.train_seeds == tuple(range(self.train_seeds[0], self.train_seeds[0] + len(self.train_seeds))) \
            else list(self.train_seeds)
        out["test_seeds"] = len(self.test_seeds)
        out["noise"] = {k: list(v) for k, v in self.noise}
        return out


def _range(value, where: str, hi: float) -> tuple[float, float]:
    if isinstance(value, list):
        if len(value) != 2:
            checks.fail(where, f"must be a number or [lo, hi], got {value!r}")
        lo, up = (checks.number(v, f"{where}[{i}]", lo=0, hi=hi) for i, v in enumerate(value))
        if lo > up:
            checks.fail(where, f"needs lo <= hi, got {value!r}")
        return lo, up
    v = checks.number(value, where, lo=0, hi=hi)
    return v, v


def parse(data: dict, source: str = "<train config>", base: Path | None = None) -> TrainConfig:
    base = Path(base) if base is not None else Path.cwd()
    checks.keys(data, _TOP, source)
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name or any(c in name for c in "/\\\0"):
        checks.fail(f"{source}: name", f"must be a plain file name, got {name!r}")
    pol = checks.keys(data.get("policy", {}), ("architecture", "hidden"), f"{source}: policy")
    arch = pol.get("architecture", "gru")
    if not isinstance(arch, str):
        checks.fail(f"{source}: policy.architecture", f"must be a name, got {arch!r}")
    lookup({a: a for a in network.ARCHITECTURES}, arch, "policy architecture")
    hidden = checks.integer(pol.get("hidden", 16), f"{source}: policy.hidden", 1, network.HIDDEN_MAX)
    st = checks.keys(data.get("strategy", {}), ("name", "population", "generations", "sigma", "learning_rate",
                                                "seed"), f"{source}: strategy")
    strategy = st.get("name", "open_es")
    if not isinstance(strategy, str):
        checks.fail(f"{source}: strategy.name", f"must be a name, got {strategy!r}")
    lookup({s: s for s in STRATEGIES}, strategy, "strategy")
    population = checks.integer(st.get("population", 64), f"{source}: strategy.population", 4, MAX_POPULATION)
    if population % 2:
        checks.fail(f"{source}: strategy.population", f"must be even (antithetic pairs), got {population}")
    generations = checks.integer(st.get("generations", 100), f"{source}: strategy.generations", 1, MAX_GENERATIONS)
    sigma = checks.number(st.get("sigma", 0.1), f"{source}: strategy.sigma", positive=True, hi=10.0)
    lr = checks.number(st.get("learning_rate", 0.05), f"{source}: strategy.learning_rate", positive=True, hi=10.0)
    seed = checks.integer(st.get("seed", 0), f"{source}: strategy.seed", 0, limits.SEED_MAX)
    ar = checks.keys(data.get("arenas", {}), ("seeds", "per_generation"), f"{source}: arenas")
    if "seeds" not in ar:
        checks.fail(f"{source}: arenas", "needs seeds = { start = ..., count = ... } (the training pool)")
    train = checks.seeds(ar["seeds"], f"{source}: arenas.seeds", limits.MAX_ARENAS)
    per_gen = checks.integer(ar.get("per_generation", min(32, len(train))), f"{source}: arenas.per_generation",
                             1, len(train))
    ep = checks.keys(data.get("episodes", {}), ("time_limit", "per_arena"), f"{source}: episodes")
    time_limit = checks.number(ep.get("time_limit", 120.0), f"{source}: episodes.time_limit", positive=True,
                               hi=limits.MAX_TIME_LIMIT)
    per_arena = checks.integer(ep.get("per_arena", 1), f"{source}: episodes.per_arena", 1, 1024)
    if population * per_gen * per_arena > limits.MAX_BATCH:
        checks.fail(source, f"{population * per_gen * per_arena} episodes a generation is more than "
                            f"{limits.MAX_BATCH}; shrink the population or the arenas per generation")
    nz = checks.keys(data.get("noise", {}), ("odometry_model", *_RANGES), f"{source}: noise")
    model = nz.get("odometry_model", "heading")
    if not isinstance(model, str) or model not in ("heading", "isotropic"):
        checks.fail(f"{source}: noise.odometry_model", f'must be "heading" or "isotropic" (the planar robot\'s), '
                                                       f"got {model!r}")
    noise = tuple(sorted((k, _range(nz.get(k, 0.0), f"{source}: noise.{k}", hi)) for k, hi in _RANGES.items()))
    every = checks.integer(checks.keys(data.get("checkpoint", {}), ("every",), f"{source}: checkpoint")
                           .get("every", 10), f"{source}: checkpoint.every", 1, MAX_GENERATIONS)
    test_config, test_seeds = "", ()
    if "test_config" in data:
        if not isinstance(data["test_config"], str):
            checks.fail(f"{source}: test_config", f"must be a path, got {data['test_config']!r}")
        path = (base / data["test_config"]).resolve()
        test = toml_config.load(str(path))
        test_config, test_seeds = str(path), tuple(r.seed for r in test.arenas if r.seed is not None)
        both = sorted(set(train) & set(test_seeds))
        if both:
            checks.fail(f"{source}: arenas.seeds", f"{len(both)} training seeds (first {both[0]}) are test arenas "
                                                   f"of {path.name}; train on disjoint seeds")
    return TrainConfig(name, str(data.get("description", "")), arch, hidden, strategy, population, generations,
                       sigma, lr, seed, train, per_gen, time_limit, per_arena, model, noise, every, test_config,
                       test_seeds, source)


def load(path) -> TrainConfig:
    path = Path(path)
    return parse(toml_config.read_toml(path, "training config"), source=str(path), base=path.parent)
