"""Training a navigator with evolution strategies (evosax): ``bugjax train CONFIG``.

Each generation is one compiled program (``generation``): the strategy asks for a population,
the population and the strategy's mean (the policy it would ship) run their episodes through
the environment together (population x arenas x noise, ``evaluate.population_fn``), and the
strategy is told the fitness (``fitness``; evosax minimises, so it gets its negative). The
generation's episodes come from its own key, ``fold_in(seed, generation)``: ``per_generation``
arenas drawn from the training pool, ``per_arena`` noise draws each (domain randomisation: every
noise axis uniform in its configured range) and episode seeds. A run is reproducible from its
config and resumes exactly where a checkpoint left it.

Outputs in the run folder: ``policy.npz`` (the strategy's mean, a ``control.checkpoint``: what
``[control.policy] checkpoint`` loads), ``strategy.msgpack`` (the strategy's state, for
``--resume``), ``log.csv`` (one row a generation), ``learning_curve.png`` and ``train.json``
(config, code version, device, episodes and wall time). The shipped policy is the mean at the
last generation, chosen by nothing but training: test arenas never enter a run.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from bugjax._src import noise as N
from bugjax._src.control import checkpoint, network
from bugjax._src.errors import BugjaxError
from bugjax._src.learn import evaluate
from bugjax._src.learn.config import TrainConfig
from bugjax._src.learn.env import Environment
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import toml_config, version

LOG_FIELDS = ("generation", "best", "mean", "policy", "policy_success", "population_success", "episodes", "wall_s")


def extra():
    """``(evosax.algorithms, optax, flax.serialization)``: the ``learn`` extra, imported here only."""
    import evosax.algorithms
    import optax
    from flax import serialization

    return evosax.algorithms, optax, serialization


def strategy(config: TrainConfig, template: dict):
    """``(evosax strategy, its params)`` of the config."""
    ea, optax, _ = extra()
    if config.strategy == "open_es":
        es = ea.Open_ES(config.population, template, optimizer=optax.adam(config.learning_rate),
                        std_schedule=optax.constant_schedule(config.sigma))
        return es, es.default_params
    if config.strategy == "snes":
        es = ea.SNES(config.population, template, optimizer=optax.sgd(config.learning_rate))
        return es, es.default_params.replace(std_init=config.sigma)
    es = ea.CMA_ES(config.population, template)
    return es, es.default_params.replace(std_init=config.sigma)


def environment(config: TrainConfig, progress: bool = False) -> Environment:
    """The environment over the training pool: its seeds' arenas, generated as a sweep's are
    (``sweep.arenas``, in parallel processes for a large pool)."""
    pool = toml_config.parse({"name": config.name, "algorithms": ["com"],
                              "arenas": {"seeds": list(config.train_seeds)}}, source=f"{config.name} training arenas")
    return Environment.of(arena_io.arenas(pool, progress=progress), config.ticks)


def draws(config: TrainConfig, key):
    """The generation's episodes: ``(noise (E,), arena (E,), episode seed (E,))``."""
    k_arena, k_seed, k_noise = jax.random.split(key, 3)
    n = config.per_generation * config.per_arena
    arenas = jax.random.choice(k_arena, len(config.train_seeds), (config.per_generation,), replace=False)
    arena = jnp.repeat(arenas, config.per_arena).astype(jnp.int32)
    seed = jax.random.randint(k_seed, (n,), 0, 2**31 - 1)
    values = {}
    for axis, (lo, hi) in config.noise:
        k_noise, sub = jax.random.split(k_noise)
        values[axis] = jax.random.uniform(sub, (n,), jnp.float32, lo, hi)
    base = N.make_noise(odometry_model=config.odometry_model)
    noise = N.NoiseParams(**{f.name: jnp.broadcast_to(jnp.asarray(values.get(f.name, getattr(base, f.name)),
                                                                  N.DTYPES.get(f.name, jnp.float32)), (n,))
                             for f in dataclasses.fields(N.NoiseParams)})
    return noise, arena, seed


def generation(config: TrainConfig, env: Environment, es, params):
    """The jitted generation: ``(es state, key) -> (es state, stats)`` (module docstring)."""
    run = evaluate.population_fn(env)

    def step(state, key):
        k_ask, k_tell, k_eps = jax.random.split(key, 3)
        pop, state = es.ask(k_ask, state, params)
        mean = es.get_mean(state)
        members = jax.tree.map(lambda p, m: jnp.concatenate([p, m[None]]), pop, mean)
        fit, metrics = run(members, *draws(config, k_eps))
        score = jnp.mean(fit, axis=1)
        success = jnp.mean(metrics.success.astype(jnp.float32), axis=1)
        state, _ = es.tell(k_tell, pop, -score[:-1], state, params)
        state = strong(state)
        stats = {"best": jnp.max(score[:-1]), "mean": jnp.mean(score[:-1]), "policy": score[-1],
                 "policy_success": success[-1], "population_success": jnp.mean(success[:-1])}
        return state, stats

    return jax.jit(step)


def strong(tree):
    """``tree`` with no weakly typed leaf (a jit's input types must not change between generations)."""
    return jax.tree.map(lambda x: jax.lax.convert_element_type(x, jnp.asarray(x).dtype), tree)


def train(config: TrainConfig, out, resume: bool = False, force: bool = False, progress: bool = True,
          generations: int | None = None, budget_s: float | None = None) -> dict:
    """Run (or resume) the training of ``config`` into folder ``out``; returns ``train.json``'s
    content. ``generations`` (at most this many more) and ``budget_s`` (no new generation after
    this many seconds of this call) stop earlier than the config: a resumable part of the run."""
    started = time.perf_counter()
    serialization = extra()[2]
    out = Path(out)
    log_path, state_path = out / "log.csv", out / "strategy.msgpack"
    if out.exists() and any(out.iterdir()) and not (resume or force):
        raise BugjaxError(f"training folder {out} is not empty; pass --resume to go on or --force to start over")
    if resume and not state_path.exists():
        raise BugjaxError(f"--resume: {state_path} does not exist; start the run without --resume")
    out.mkdir(parents=True, exist_ok=True)
    master = jax.random.PRNGKey(config.seed)
    template = network.init(jax.random.fold_in(master, 0x5EED), config.architecture, config.hidden)
    es, params = strategy(config, template)
    state = es.init(jax.random.fold_in(master, 0x1417), template, params)
    rows = []
    if resume:
        state = serialization.from_bytes(state, state_path.read_bytes())
        with open(log_path, newline="") as fh:
            rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]
        saved = checkpoint.load(out / "policy.npz").training
        if {k: v for k, v in saved.items() if k != "source"} != {k: v for k, v in config.to_dict().items()
                                                                 if k != "source"}:
            raise BugjaxError(f"--resume: {out} was trained with another config; start a new folder")
    elif force:
        for p in (log_path, state_path, out / "policy.npz"):
            p.unlink(missing_ok=True)
    env = environment(config, progress)
    step = generation(config, env, es, params)
    # None weakly typed, as the program returns it, so that generation 1 reuses generation 0's compile.
    state = jax.tree.map(lambda x: jnp.asarray(np.asarray(x)), state)
    first = len(rows)
    last = config.generations if generations is None else min(config.generations, first + generations)
    per_gen = (config.population + 1) * config.per_generation * config.per_arena
    t0 = time.perf_counter() - (rows[-1]["wall_s"] if rows else 0.0)
    bar = tqdm(range(first, last), initial=first, total=config.generations, unit="gen", disable=not progress,
               desc=config.name)
    for g in bar:
        state, stats = step(state, jax.random.fold_in(master, g))
        stats = {k: float(v) for k, v in jax.device_get(stats).items()}
        rows.append({"generation": g, **stats, "episodes": per_gen * (g + 1), "wall_s": time.perf_counter() - t0})
        bar.set_postfix(best=f"{stats['best']:.3f}", mean=f"{stats['mean']:.3f}", policy=f"{stats['policy']:.3f}")
        over = budget_s is not None and time.perf_counter() - started > budget_s
        if (g + 1) % config.every == 0 or g + 1 == last or over:
            _save(out, config, es, state, rows, serialization)
        if over:
            break
    bar.close()
    if not rows:
        raise BugjaxError(f"{out}: no generation left to run ({config.generations} done)")
    summary = {"config": config.to_dict(), "code_version": version.code_version(), "device": jax.devices()[0].device_kind,
               "backend": jax.default_backend(), "generations": len(rows), "episodes": int(rows[-1]["episodes"]),
               "ticks_per_episode": config.ticks, "wall_s": rows[-1]["wall_s"], "final": rows[-1],
               "done": len(rows) == config.generations}
    _write(out / "train.json", json.dumps(summary, indent=2, sort_keys=True).encode())
    curve(rows, out / "learning_curve.png", config.name)
    return summary


def _save(out: Path, config: TrainConfig, es, state, rows, serialization) -> None:
    """Checkpoint: the mean as the policy, the strategy's state, the log (each written whole, then renamed)."""
    mean = jax.tree.map(np.asarray, es.get_mean(state))
    checkpoint.save(out / "policy.npz", mean, config.to_dict(),
                    {"generation": int(rows[-1]["generation"]), "fitness": rows[-1]["policy"],
                     "code_version": version.code_version()})
    _write(out / "strategy.msgpack", serialization.to_bytes(state))
    tmp = out / "log.csv.tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, LOG_FIELDS)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, out / "log.csv")


def _write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def curve(rows, path: Path, title: str) -> None:
    """The learning curve: best and mean fitness of the population, and the policy's, per generation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = [r["generation"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(g, [r["best"] for r in rows], label="population best")
    ax.plot(g, [r["mean"] for r in rows], label="population mean")
    ax.plot(g, [r["policy"] for r in rows], label="policy (strategy mean)")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness (training arenas)")
    ax.set_title(title)
    ax.legend(loc="lower right")
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    os.replace(tmp, path)
