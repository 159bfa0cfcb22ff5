"""`bugjax bench parts`: what one control tick of the sweep costs, part by part (the profile).

Each part is a jitted micro-benchmark, ``jit(vmap(lax.scan))`` over ``k`` ticks of a batch of
the workload's episodes (``bugjax.bench.episodes.spread``), started from a mid-episode
snapshot (``warm`` ticks of the real tick from the start, so modes and wall contacts are
realistic). Every iteration feeds the next (the carry, a pose jitter of ~1 mm driven by the
iteration number), so XLA can neither hoist a part out of the loop nor drop it. All parts are
compiled first and then raced (``bugjax.bench.host.race``: round after round, each part once per
round, the fastest run kept), so a neighbour's load on a shared machine hits them alike. The parts:

    tick        the sweep's whole scan body (``tick_fn``, the body of
                ``bugjax.rollout.mjx.episode_fn``; a test checks it gives the same metrics)
    sense       the 22-ray cast against every wall slot (``mjx_backend.sense``)
    clearance   the collider's gap to the nearest wall, for the collision metric
    advance     odometry/distance noise, the controller, the metrics, the episode freeze
    controller  the bug-algorithm step alone (``bugjax.control.step``)
    metrics     the metrics update alone
    physics     ``mjx_backend.tick``: nearest walls + ``substeps`` MJX steps, replaying the
                commands the controller sent in those ticks
    nearest     the nearest-wall search (``lax.top_k`` over the slots) and model write
    substeps    the ``substeps`` MJX steps alone (nearest walls fixed, same commands)
    freeze      the masked select of the finished episodes' ``mjx.Data``

``bugjax.bench.levers`` times ``physics`` under other physics settings from the same snapshot;
``bugjax.bench.mujoco_loop`` times the MuJoCo C episode loop part by part.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from bugjax.bench import episodes as E
from bugjax.bench import host

ROUNDS = 5  # parts (and levers) are raced in this many rounds; the fastest run is reported
WALL_FIELDS = ("geom_pos", "geom_size", "geom_rbound", "geom_aabb")  # what local_physics writes per episode
PARTS = ("tick", "sense", "clearance", "advance", "controller", "metrics", "physics", "nearest", "substeps",
         "freeze")
def gap(model, xy):
    """The collider's clearance to the nearest live wall slot (as the rollout's metrics use it)."""
    from bugjax import metrics as M

    live = model.wall_pos[:, 2] + model.wall_size[:, 2] > 0
    return M.clearance(model.wall_pos[:, :2], model.wall_size[:, :2], live, xy)


def tick_fn(arenas):
    """``tick(ep, (data, es, command)) -> (data, es, command)``: one tick of a sweep episode,
    ``ep = (arena_idx, noise, cparams)``; the scan body of ``bugjax.rollout.mjx.episode_fn``."""
    import jax
    import jax.numpy as jnp

    from bugjax.physics import mjx_backend as P
    from bugjax.rollout import core

    def tick(ep, carry):
        idx, noise, cparams = ep
        model = P.select_arena(arenas.model, idx)
        data, es, _ = carry
        pose, ranges = P.observe(model, data)
        nxt, command, _ = core.advance(cparams, noise, es, pose, ranges, gap(model, pose[:2]), P.wheels(model, data))
        moved = P.tick(model, data, command, noise.floor_friction)
        data = jax.tree.map(lambda a, b: jnp.where(nxt.done, b, a), moved, data)
        return data, nxt, command

    return tick


def begin_fn(arenas):
    """``begin(arena_idx, algorithm, noise, seed, side, cparams) -> (data, es, command)`` at t = 0."""
    import jax.numpy as jnp

    from bugjax import noise as N
    from bugjax.control.state import HIT_CAPACITY
    from bugjax.physics import mjx_backend as P
    from bugjax.rollout import core

    def begin(idx, algorithm, noise, seed, side, cparams):
        model = P.select_arena(arenas.model, idx)
        key = N.episode_key(arenas.seed[idx], seed)
        es = core.begin(algorithm, model.start[:2], arenas.target[idx], key, side, HIT_CAPACITY, model.start[2])
        return P.reset(model), es, jnp.zeros(2, jnp.float32)

    return begin


def scanned(step, k: int, record=None):
    """``jit(vmap(f))`` with ``f(ep, carry)`` = ``k`` iterations of ``step(ep, carry, i)``;
    with ``record``, ``f`` returns ``(carry, stacked record(carry) of every iteration)``."""
    import jax
    import jax.numpy as jnp

    def episode(ep, carry):
        def body(c, i):
            c = step(ep, c, i)
            return c, (None if record is None else record(c))

        carry, out = jax.lax.scan(body, carry, jnp.arange(k))
        return carry if record is None else (carry, out)

    return jax.jit(jax.vmap(episode))


@dataclasses.dataclass(frozen=True)
class Snapshot:
    """A batch of episodes mid-way: ``ep`` (arena_idx, noise, cparams), ``carry`` (data, es,
    command) after ``ticks`` ticks, and ``commands`` (B, k, 2) the controller sends in the next
    ``k`` ticks (replayed by the physics parts, so they meet the walls the real episodes meet);
    ``args`` the episodes' rollout arguments (``bugjax.bench.episodes.arguments``)."""

    arenas: object
    ep: tuple
    carry: tuple
    ticks: int
    commands: object
    args: tuple


def snapshot(config, batch: int, warm: int, k: int) -> tuple[Snapshot, object]:
    """``batch`` workload episodes after ``warm`` real ticks (rounded up to whole ``k`` blocks),
    and the jitted ``k``-tick program that took them there (returning (carry, commands))."""
    import jax

    from bugjax.errors import BugjaxError
    from bugjax.rollout import mjx as R
    from bugjax.sweep import arenas as arena_io

    if config.user_algorithms:  # the part programs are built for the built-in registry
        raise BugjaxError(f"bench parts profiles built-in algorithms only; {config.source} names "
                          f"{', '.join(n for n, _, _ in config.user_algorithms)}")
    arenas = R.prepare(arena_io.arenas(config), robot=config.robot)
    idx, alg, noise, seed, side, cparams = E.arguments(config, E.spread(config, batch))
    ep = (idx, noise, cparams)
    carry = jax.jit(jax.vmap(begin_fn(arenas)))(idx, alg, noise, seed, side, cparams)
    tick = tick_fn(arenas)
    run = scanned(lambda e, c, i: tick(e, c), k, record=lambda c: c[2])
    blocks = -(-warm // k)
    for _ in range(blocks):
        carry, _ = run(ep, carry)
    _, commands = run(ep, carry)
    args = (idx, alg, noise, seed, side, cparams)
    return Snapshot(arenas, ep, jax.block_until_ready(carry), blocks * k, commands, args), run


def _jitter(i, n: int = 3):
    import jax.numpy as jnp

    f = i.astype(jnp.float32)
    return (1e-3 * jnp.stack([jnp.sin(f), jnp.cos(f), 0.5 * jnp.sin(0.5 * f)]))[:n]


def programs(arenas, k: int) -> dict:
    """Per part: (initial carry from a snapshot carry, jitted k-iteration program)."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from bugjax import metrics as M
    from bugjax.control import make_obs, step
    from bugjax.physics import mjx_backend as P
    from bugjax.physics import model as robot_model
    from bugjax.rollout import core

    def model_of(ep):
        return P.select_arena(arenas.model, ep[0])

    def moved(model, data, i):
        ids = jnp.array(model.qpos_ids)
        return data.replace(qpos=data.qpos.at[ids].add(_jitter(i).astype(data.qpos.dtype)))

    def sense(ep, c, i):
        data, acc = c
        model = model_of(ep)
        return data, acc + P.sense(model, moved(model, data, i)).sum()

    def clearance(ep, c, i):
        xy, acc = c
        return xy, acc + gap(model_of(ep), xy + _jitter(i, 2))

    def nearest(ep, c, i):
        data, acc = c
        model = model_of(ep)
        ph = P.local_physics(model, moved(model, data, i))
        return data, acc + sum(x.sum() for x in (ph.geom_pos, ph.geom_size, ph.geom_rbound, ph.geom_aabb))

    def physics(ep, c, i):
        data, commands = c
        return P.tick(model_of(ep), data, commands[i]), commands

    def substeps(ep, c, i):
        data, walls, commands = c  # only the per-episode wall fields: the rest of the model stays shared
        ph = arenas.model.physics.replace(**dict(zip(WALL_FIELDS, walls)))
        cmd = commands[i].astype(data.qpos.dtype)
        ctrl = robot_model.control(cmd[0], cmd[1], jnp, arenas.model.robot)
        data = data.replace(ctrl=data.ctrl.at[jnp.array(arenas.model.actuator_ids)].set(ctrl))
        data, _ = jax.lax.scan(lambda d, _: (mjx.step(ph, d), None), data, None, length=arenas.model.substeps)
        return data, walls, commands

    def advance(ep, c, i):
        es, pose, ranges, g = c
        nxt, _, _ = core.advance(ep[2], ep[1], es, pose + _jitter(i), ranges, g)
        return nxt, pose, ranges, g

    def controller(ep, c, i):
        st, obs, key = c
        st, _ = step(core.with_recognition(ep[2], ep[1]), st, obs, jax.random.fold_in(key, i))
        return st, obs, key

    def metrics(ep, c, i):
        m, xy, target, g = c
        return M.update(m, i, xy + _jitter(i, 2), _jitter(i, 2), target, False, g, False), xy, target, g

    def freeze(ep, c, i):
        a, b = c
        keep = (i + ep[0]) % 2 == 0
        return jax.tree.map(lambda x, y: jnp.where(keep, y, x), a, b), a

    def observed(ep, c):
        data, es, command = c
        model = model_of(ep)
        pose, ranges = P.observe(model, data)
        return model, data, es, command, pose, ranges

    def init(name):
        def make(ep, c, commands):
            model, data, es, command, pose, ranges = observed(ep, c)
            g = gap(model, pose[:2])
            if name in ("sense", "nearest"):
                return data, jnp.zeros((), jnp.float32)
            if name == "clearance":
                return pose[:2], jnp.zeros((), jnp.float32)
            if name == "physics":
                return data, commands
            if name == "substeps":
                ph = P.local_physics(model, data)
                return data, tuple(getattr(ph, f) for f in WALL_FIELDS), commands
            if name == "advance":
                return es, pose, ranges, g
            if name == "controller":
                est = pose[:2] + es.odo_err
                d = jnp.sqrt(jnp.sum((es.ctrl.target_xy - est) ** 2))
                return es.ctrl, make_obs(ranges, est, pose[2], es.ctrl.target_xy, d), es.key
            if name == "metrics":
                return es.metrics, pose[:2], es.ctrl.target_xy, g
            return data, data  # freeze
        return jax.jit(jax.vmap(make))

    tick = tick_fn(arenas)
    steps = {"tick": lambda e, c, i: tick(e, c), "sense": sense, "clearance": clearance, "advance": advance,
             "controller": controller, "metrics": metrics, "physics": physics, "nearest": nearest,
             "substeps": substeps, "freeze": freeze}
    return {name: ((lambda ep, c, commands: c) if name == "tick" else init(name), scanned(steps[name], k))
            for name in PARTS}


def raced(entries: dict, b: int, k: int) -> dict:
    """Compile every (jitted, args) of ``entries``, race them (``host.race``), one row each."""
    ready, rows = {}, {}
    for name, (jitted, args) in entries.items():
        exe, rows[name] = host.compiled(jitted, args)
        ready[name] = (exe, args)
    for name, t in host.race(ready, ROUNDS).items():
        rows[name] = {"batch": b, "ticks": k, "compile_s": rows[name], "seconds": t.best, "mean_seconds": t.seconds,
                      "repeats": t.repeats, "us_per_episode_tick": 1e6 * t.best / (b * k)}
    return rows


def part_rows(snap: Snapshot, k: int, names=PARTS, report=None) -> list[dict]:
    """Time each part over ``k`` ticks of the snapshot's batch (raced against each other):
    the fastest run's seconds and us per episode-tick, and the share of the whole tick."""
    made = programs(snap.arenas, k)
    b = len(snap.ep[0])
    entries = {}
    for name in names:
        init, program = made[name]
        entries[name] = (program, (snap.ep, init(snap.ep, snap.carry, snap.commands)))
    done = raced(entries, b, k)
    rows = [{"part": name, **done[name]} for name in names]
    for row in rows:
        if report:
            report(row)
    full = next((r["us_per_episode_tick"] for r in rows if r["part"] == "tick"), None)
    for r in rows:
        r["share_of_tick"] = None if full is None else r["us_per_episode_tick"] / full
    return rows


def snapshot_stats(snap: Snapshot) -> dict:
    """How many of the snapshot's episodes are done, touch a wall now, and their collisions so far."""
    _, es, _ = snap.carry
    m = es.metrics
    return {"episodes": int(np.asarray(m.success).size), "ticks": snap.ticks, "done": int(np.asarray(m.success).sum()),
            "touching": int(np.asarray(m.touching).sum()), "collisions": int(np.asarray(m.collisions).sum())}


def episode_metrics(arenas, args: tuple, ticks: int) -> dict:
    """Metric columns (``bugjax.metrics.summarise``) of the episodes ``args`` after ``ticks`` ticks
    from the start, through ``tick_fn`` on ``arenas``."""
    import jax

    from bugjax.metrics import summarise

    carry = jax.jit(jax.vmap(begin_fn(arenas)))(*args)
    tick = tick_fn(arenas)
    _, es, _ = scanned(lambda e, c, i: tick(e, c), ticks)((args[0], args[2], args[5]), carry)
    rows = summarise(es.metrics, np.ones(len(args[0])))
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}
