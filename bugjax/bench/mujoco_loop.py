"""`bugjax bench parts --mujoco`: where the MuJoCo C episode loop spends a tick.

The loop is ``bugjax.rollout.run_episode``'s (the CPU baseline of ``bugjax bench sweep``): per
tick, ``observe`` (pose and the 22 MuJoCo rangefinders), the collider's clearance (numpy), the
jitted ``bugjax.rollout.core.advance`` called from Python (noise, controller, metrics), the
tick record to numpy, and ``Episode.tick`` (the substeps of ``mj_step``). Each part is clocked
on its own over one workload episode, the jit compile kept outside the clock.
"""

from __future__ import annotations

import numpy as np


def loop_rows(config, ticks: int, episode: int = 0) -> list[dict]:
    """The MuJoCo C episode loop (``bugjax.rollout.run_episode``, one tick: observe, clearance,
    the jitted ``core.advance``, the record to numpy, the physics tick) timed part by part over
    ``ticks`` ticks of workload episode ``episode`` (stopping early at success)."""
    import time

    import jax

    from bugjax import noise as N
    from bugjax.control import ControlParams
    from bugjax.control.state import HIT_CAPACITY
    from bugjax.physics.mujoco_backend import Episode
    from bugjax.rollout import core
    from bugjax.rollout import mujoco as RM
    from bugjax.sweep import arenas as arena_io
    from bugjax.sweep import plan as P

    plan = P.flatten(config).take(np.array([episode]))
    arena = arena_io.arena(config, int(plan.arena[0]))
    point = config.noise[int(plan.noise[0])]
    noise = N.make_noise(point.odometry_sigma, point.odometry_model, point.p_fp, point.p_fn, point.distance_sigma,
                         point.fp_model)
    sim = Episode.from_arena(arena)
    walls = np.asarray(arena.walls, np.float64).reshape(-1, 4)
    registry = config.registry
    es = core.begin(registry.ids[config.algorithms[int(plan.algorithm[0])]], np.asarray(arena.start, np.float32),
                    np.asarray(arena.target, np.float32), N.episode_key(int(arena.seed or 0), int(plan.seed[0])),
                    1, HIT_CAPACITY, float(arena.heading), registry)
    cparams = ControlParams()
    clock = dict.fromkeys(("observe", "clearance", "advance", "record", "physics"), 0.0)
    pose, ranges = sim.observe()
    RM._advance(cparams, noise, es, pose, ranges, RM._gap(walls, pose[:2]), registry=registry)  # compile outside the clock
    n = 0
    for n in range(1, ticks + 1):
        t0 = time.perf_counter()
        pose, ranges = sim.observe()
        t1 = time.perf_counter()
        g = RM._gap(walls, pose[:2])
        t2 = time.perf_counter()
        es, command, record = RM._advance(cparams, noise, es, pose, ranges, g, registry=registry)
        t3 = time.perf_counter()
        jax.tree.map(np.asarray, record)
        done = bool(es.done)
        t4 = time.perf_counter()
        if not done:
            sim.tick(np.asarray(command, np.float64))
        t5 = time.perf_counter()
        for key, dt in zip(clock, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
            clock[key] += dt
        if done:
            break
    total = sum(clock.values())
    return [{"part": k, "ticks": n, "us_per_tick": 1e6 * v / n, "share": v / total} for k, v in clock.items()]
