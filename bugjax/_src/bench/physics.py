"""Physics throughput: batched MJX on the current JAX device and MuJoCo C on this CPU.

Every episode runs the sweep's per-tick pattern, ``observe`` (pose + 22 ranges) then ``tick``,
for ``ticks`` control ticks of a fixed seeded command script (long straight runs and turns, so
robots meet walls), in generated default arenas (episode e uses arena e mod A). The MJX program
is ``jit(vmap(scan))`` over a batch of episodes; it returns only per-episode reductions, so the
timing is the physics and sensing, not host transfers. Rates: control ticks/s = episodes x ticks
/ seconds, physics steps/s = ticks/s x substeps. MuJoCo C runs the same episodes one at a time,
single-threaded (``Episode.tick`` + ``observe``). ``sense_rate`` times the rangefinder read alone
(reads/s, reported in the ticks/s column), to compare the two ray methods.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.bench import host
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics.mujoco_backend import Episode
from envgen.generate import generate


def command_script(ticks: int, seed: int = 0) -> np.ndarray:
    """(ticks, 2) seeded commands: straight runs of 2-6 s with slight curvature, in-place turns."""
    rng = np.random.default_rng(seed)
    commands = []
    while len(commands) < ticks:
        commands += [(robot.FORWARD_SPEED, float(rng.uniform(-0.15, 0.15)))] * int(rng.integers(20, 60))
        commands += [(0.0, robot.TURN_RATE * float(rng.choice([-1, 1])))] * int(rng.integers(3, 12))
    return np.array(commands[:ticks])


def arenas(count: int, first_seed: int = 0) -> list:
    """``count`` generated arenas with the default spec (14 x 14 m)."""

    return [generate(seed=first_seed + i) for i in range(count)]


def _program(batch, commands):
    commands = jnp.asarray(commands)
    n_arenas = batch.num_arenas

    def episode(e):
        model = mb.select_arena(batch, e % n_arenas)

        def step(carry, command):
            data, total = carry
            _, ranges = mb.observe(model, data)
            return (mb.tick(model, data, command), total + ranges.sum()), None

        (data, total), _ = jax.lax.scan(step, (mb.reset(model), jnp.zeros((), commands.dtype)), commands)
        return mb.pose(data), total

    return jax.jit(jax.vmap(episode))


def mjx_rate(batch, episodes: int, commands, min_seconds: float = 1.0) -> dict:
    """Time ``episodes`` MJX episodes of ``commands`` on ``batch``; compile time reported apart."""

    t = host.timed(_program(batch, commands), (jnp.arange(episodes, dtype=jnp.int32),), min_seconds)
    poses, _ = t.result
    if not np.all(np.isfinite(np.asarray(poses))):
        raise RuntimeError("MJX produced a non-finite pose during the benchmark")
    ticks = episodes * len(commands)
    return {
        "backend": "mjx", "rays": batch.rays, "batch": episodes, "ticks": len(commands),
        "compile_s": round(t.compile_s, 3), "seconds": t.seconds,
        "ticks_per_s": ticks / t.seconds, "steps_per_s": ticks * batch.substeps / t.seconds,
    }


def mujoco_rate(arena_list, commands, min_seconds: float = 1.0) -> dict:
    """Time MuJoCo C episodes of ``commands``, one arena after another, until ``min_seconds``."""

    episodes = [Episode.from_arena(a) for a in arena_list]
    ticks, elapsed, k = 0, 0.0, 0
    while elapsed < min_seconds or ticks == 0:
        episode = episodes[k % len(episodes)]
        episode.reset()
        t0 = time.perf_counter()
        for command in commands:
            episode.observe()
            episode.tick(command)
        elapsed += time.perf_counter() - t0
        ticks += len(commands)
        k += 1
    return {
        "backend": "mujoco-c", "rays": "native", "batch": 1, "ticks": len(commands),
        "compile_s": 0.0, "seconds": elapsed / k,
        "ticks_per_s": ticks / elapsed, "steps_per_s": ticks * episodes[0].substeps / elapsed,
    }


def sense_rate(batch, episodes: int, reads: int = 100, min_seconds: float = 1.0) -> dict:
    """Time the rangefinder read alone: ``reads`` reads per episode at drifting poses."""

    n_arenas = batch.num_arenas

    def episode(e):
        model = mb.select_arena(batch, e % n_arenas)
        data = mb.reset(model)

        def read(total, k):
            step = jnp.stack([0.01 * k, 0.005 * k, 0.003 * k]).astype(data.qpos.dtype)
            moved = data.replace(qpos=data.qpos.at[:3].add(step))
            return total + mb.sense(model, moved).sum(), None

        return jax.lax.scan(read, jnp.zeros((), data.qpos.dtype), jnp.arange(reads))[0]

    t = host.timed(jax.jit(jax.vmap(episode)), (jnp.arange(episodes, dtype=jnp.int32),), min_seconds)
    return {"backend": "mjx-sense", "rays": batch.rays, "batch": episodes, "ticks": reads,
            "compile_s": round(t.compile_s, 3), "seconds": t.seconds,
            "ticks_per_s": episodes * reads / t.seconds, "steps_per_s": 0.0}
