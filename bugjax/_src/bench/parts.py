"""`bugjax bench parts`: what one control tick of the sweep costs, part by part (the profile).

Each part is a jitted micro-benchmark, ``jit(vmap(lax.scan))`` over ``k`` ticks of a batch of
the workload's episodes (``bugjax._src.bench.workload.spread``), started from a mid-episode
snapshot (``warm`` ticks of the episode program from the start, so modes and wall contacts
are realistic). Every iteration feeds the next (the carry, a pose jitter of ~1 mm driven by the
iteration number), so XLA can neither hoist a part out of the loop nor drop it. All parts are
compiled first and then raced (``bugjax._src.bench.host.race``: round after round, each part once per
round, the fastest run kept), so a neighbour's load on a shared machine hits them alike. The parts:

    tick        the episode program's whole tick (``bugjax._src.rollout.mjx.step``)
    sense       the 22-ray cast against every wall slot (``mjx_backend.sense``)
    clearance   the collider's gap to the nearest wall, for the collision metric
    advance     odometry/distance noise, the controller, the metrics, the episode freeze
    controller  the bug-algorithm step alone (``bugjax._src.control.step``)
    metrics     the metrics update alone
    physics     ``mjx_backend.tick``: nearest walls + ``substeps`` MJX steps, replaying the
                commands the controller sent in those ticks
    nearest     the nearest-wall search (``lax.top_k`` over the slots) and model write
    substeps    the ``substeps`` MJX steps alone (nearest walls fixed, same commands)
    freeze      the masked select of the finished episodes' ``mjx.Data``

What other physics settings saved or cost was measured with these parts once; the numbers are
in ``experiments/results/physics_levers.md``.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import metrics as M
from bugjax._src.bench import host
from bugjax._src.bench import workload as W
from bugjax._src.control import make_obs, step
from bugjax._src.errors import BugjaxError
from bugjax._src.physics import mjx_backend as P
from bugjax._src.physics import model as robot_model
from bugjax._src.physics.mjx_backend import mjx
from bugjax._src.rollout import core
from bugjax._src.rollout import mjx as R
from bugjax._src.sweep import arenas as arena_io

ROUNDS = 5  # parts are raced in this many rounds; the fastest run is reported
WALL_FIELDS = ("geom_pos", "geom_size", "geom_rbound", "geom_aabb")  # what local_physics writes per episode
PARTS = ("tick", "sense", "clearance", "advance", "controller", "metrics", "physics", "nearest", "substeps",
         "freeze")


def scanned(step, k: int, record=None):
    """``jit(vmap(f))`` with ``f(ep, carry)`` = ``k`` iterations of ``step(ep, carry, i)``;
    with ``record``, ``f`` returns ``(carry, stacked record(carry) of every iteration)``."""

    def episode(ep, carry):
        def body(c, i):
            c = step(ep, c, i)
            return c, (None if record is None else record(c))

        carry, out = jax.lax.scan(body, carry, jnp.arange(k))
        return carry if record is None else (carry, out)

    return jax.jit(jax.vmap(episode))


@dataclasses.dataclass(frozen=True)
class Snapshot:
    """A batch of episodes mid-way: ``ep`` (arena_idx, noise, cparams), ``carry`` (the episode
    program's ``bugjax._src.rollout.mjx.Carry``) after ``ticks`` ticks, and ``commands`` (B, k, 2) the
    controller sends in the next ``k`` ticks (replayed by the physics parts, so they meet the
    walls the real episodes meet); ``args`` the episodes' program arguments."""

    arenas: object
    ep: tuple
    carry: tuple
    ticks: int
    commands: object
    args: tuple


def snapshot(config, batch: int, warm: int, k: int, **build_kwargs) -> Snapshot:
    """``batch`` workload episodes after ``warm`` real ticks (rounded up to whole ``k`` blocks) of
    the episode program (``bugjax._src.rollout.mjx.begin`` / ``simulate``); ``build_kwargs`` go to
    ``mjx_backend.build`` (e.g. ``robot_xml`` for other physics options)."""

    if config.user_algorithms:  # the part programs are built for the built-in registry
        raise BugjaxError(f"bench parts profiles built-in algorithms only; {config.source} names "
                          f"{', '.join(n for n, _, _ in config.user_algorithms)}")
    arenas = R.prepare(arena_io.arenas(config), **{"robot": config.robot, **build_kwargs})
    args = W.arguments(config, W.spread(config, batch))
    idx, alg, noise, seed, side, cparams = args
    carry = jax.jit(jax.vmap(lambda *a: R.begin(arenas, *a)))(idx, alg, seed, side)
    run = jax.jit(jax.vmap(lambda i, n, c, carry: R.simulate(arenas, i, n, c, carry, k, trajectories=True)))
    blocks = -(-warm // k)
    for _ in range(blocks):
        carry, _ = run(idx, noise, cparams, carry)
    _, records = run(idx, noise, cparams, carry)
    return Snapshot(arenas, (idx, noise, cparams), jax.block_until_ready(carry), blocks * k, records.command, args)


def _jitter(i, n: int = 3):
    f = i.astype(jnp.float32)
    return (1e-3 * jnp.stack([jnp.sin(f), jnp.cos(f), 0.5 * jnp.sin(0.5 * f)]))[:n]


def programs(arenas, k: int) -> dict:
    """Per part: (initial carry from a snapshot carry, jitted k-iteration program)."""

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
        return xy, acc + P.clearance(model_of(ep), xy + _jitter(i, 2))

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
        st, _ = step(ep[2], st, obs, jax.random.fold_in(key, i))
        return st, obs, key

    def metrics(ep, c, i):
        m, xy, target, g = c
        return M.update(m, i, xy + _jitter(i, 2), _jitter(i, 2), target, False, g, False), xy, target, g

    def freeze(ep, c, i):
        a, b = c
        keep = (i + ep[0]) % 2 == 0
        return jax.tree.map(lambda x, y: jnp.where(keep, y, x), a, b), a

    def init(name):
        def make(ep, c, commands):
            model, data, es = model_of(ep), c.data, c.state
            pose, ranges = P.observe(model, data)
            g = P.clearance(model, pose[:2])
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
                return es.ctrl, make_obs(ranges, est, pose[2], es.ctrl.target_xy, d, noise=ep[1]), es.key
            if name == "metrics":
                return es.metrics, pose[:2], es.ctrl.target_xy, g
            return data, data  # freeze
        return jax.jit(jax.vmap(make))

    def tick(ep, c, i):
        return R.step(arenas, ep[0], ep[1], ep[2], c)[0]

    steps = {"tick": tick, "sense": sense, "clearance": clearance, "advance": advance,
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
    m = snap.carry.state.metrics
    return {"episodes": int(np.asarray(m.success).size), "ticks": snap.ticks, "done": int(np.asarray(m.success).sum()),
            "touching": int(np.asarray(m.touching).sum()), "collisions": int(np.asarray(m.collisions).sum())}
