"""`bugjax bench parts`: what one control tick of the sweep costs, part by part (the profile).

Each part is a jitted micro-benchmark, ``jit(vmap(lax.scan))`` over ``k`` ticks of a batch of
the workload's episodes (``bugjax.bench.episodes.spread``), started from a mid-episode
snapshot (``warm`` ticks of the real tick from the start, so modes and wall contacts are
realistic). Every iteration feeds the next (the carry, a pose jitter of ~1 mm driven by the
iteration number), so XLA can neither hoist a part out of the loop nor drop it. The parts:

    tick        the sweep's whole scan body (``tick_fn``, the body of
                ``bugjax.rollout.mjx.episode_fn``; a test checks it gives the same metrics)
    sense       the 22-ray cast against every wall slot (``mjx_backend.sense``)
    clearance   the collider's gap to the nearest wall, for the collision metric
    advance     odometry/distance noise, the controller, the metrics, the episode freeze
    controller  the bug-algorithm step alone (``bugjax.control.step``)
    metrics     the metrics update alone
    physics     ``mjx_backend.tick``: nearest walls + ``substeps`` MJX steps
    nearest     the nearest-wall search (``lax.top_k`` over the slots) and model write
    substeps    the ``substeps`` MJX steps alone (nearest walls fixed)
    freeze      the masked select of the finished episodes' ``mjx.Data``

``levers`` times ``physics`` again with other physics settings (fewer/more contact
candidates, a 0.02 s timestep, a lighter constraint solver), starting from the snapshot's
poses, and reports how far each moves MuJoCo C's scripted probe trajectory
(``bugjax.physics.timing.SCRIPT`` in its ``ROOM``) from the shipped settings, the parity cost
of taking it. ``solver`` reads the snapshot's constraint-solver iteration counts. ``mujoco_rows`` times
the MuJoCo C episode loop (the CPU baseline of ``bugjax bench sweep``) part by part.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from bugjax.bench import episodes as E
from bugjax.bench import host

REPEATS = 3  # each part runs at least this often; the fastest run is reported
WALL_FIELDS = ("geom_pos", "geom_size", "geom_rbound", "geom_aabb")  # what local_physics writes per episode
PARTS = ("tick", "sense", "clearance", "advance", "controller", "metrics", "physics", "nearest", "substeps",
         "freeze")
# (name, build_kwargs, MJCF <option> attributes): the physics settings ``levers`` times.
LEVERS = (
    ("shipped (8 walls, 10 x 0.01 s, Newton 100/50)", {}, ""),
    ("4 active walls", {"active_walls": 4}, ""),
    ("16 active walls", {"active_walls": 16}, ""),
    ("timestep 0.02 s (5 substeps)", {}, 'timestep="0.02"'),
    ("solver ls_iterations 8", {}, 'ls_iterations="8"'),
    ("solver iterations 4, ls_iterations 4", {}, 'iterations="4" ls_iterations="4"'),
)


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
        nxt, command, _ = core.advance(cparams, noise, es, pose, ranges, gap(model, pose[:2]))
        moved = P.tick(model, data, command)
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


def scanned(step, k: int):
    """``jit(vmap(f))`` with ``f(ep, carry)`` = ``k`` iterations of ``step(ep, carry, i)``."""
    import jax
    import jax.numpy as jnp

    def episode(ep, carry):
        return jax.lax.scan(lambda c, i: (step(ep, c, i), None), carry, jnp.arange(k))[0]

    return jax.jit(jax.vmap(episode))


@dataclasses.dataclass(frozen=True)
class Snapshot:
    """A batch of episodes mid-way: ``ep`` (arena_idx, noise, cparams), ``carry`` (data, es, command)."""

    arenas: object
    ep: tuple
    carry: tuple
    ticks: int


def snapshot(config, batch: int, warm: int, k: int) -> tuple[Snapshot, object]:
    """``batch`` workload episodes after ``warm`` real ticks (rounded up to whole ``k`` blocks),
    and the jitted ``k``-tick program that took them there."""
    import jax

    from bugjax.rollout import mjx as R
    from bugjax.sweep import arenas as arena_io

    arenas = R.prepare(arena_io.arenas(config))
    idx, alg, noise, seed, side, cparams = E.arguments(config, E.spread(config, batch))
    ep = (idx, noise, cparams)
    carry = jax.jit(jax.vmap(begin_fn(arenas)))(idx, alg, noise, seed, side, cparams)
    tick = tick_fn(arenas)
    run = scanned(lambda e, c, i: tick(e, c), k)
    blocks = -(-warm // k)
    for _ in range(blocks):
        carry = run(ep, carry)
    return Snapshot(arenas, ep, jax.block_until_ready(carry), blocks * k), run


def _jitter(i, n: int = 3):
    import jax.numpy as jnp

    f = i.astype(jnp.float32)
    return (1e-3 * jnp.stack([jnp.sin(f), jnp.cos(f), 0.5 * jnp.sin(0.5 * f)]))[:n]


def _programs(arenas, k: int) -> dict:
    """Per part: (initial carry from a snapshot carry, jitted k-iteration program)."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from bugjax import metrics as M
    from bugjax.control import make_obs, step
    from bugjax.physics import mjx_backend as P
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
        data, command = c
        return P.tick(model_of(ep), data, command), command

    def substeps(ep, c, i):
        data, walls = c  # only the per-episode wall fields: the rest of the model stays shared
        ph = arenas.model.physics.replace(**dict(zip(WALL_FIELDS, walls)))
        data, _ = jax.lax.scan(lambda d, _: (mjx.step(ph, d), None), data, None, length=arenas.model.substeps)
        return data, walls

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
        def make(ep, c):
            model, data, es, command, pose, ranges = observed(ep, c)
            g = gap(model, pose[:2])
            if name in ("sense", "nearest"):
                return data, jnp.zeros((), jnp.float32)
            if name == "clearance":
                return pose[:2], jnp.zeros((), jnp.float32)
            if name == "physics":
                return data, command
            if name == "substeps":
                ph = P.local_physics(model, data)
                return data, tuple(getattr(ph, f) for f in WALL_FIELDS)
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
    return {name: ((lambda ep, c: c) if name == "tick" else init(name), scanned(steps[name], k))
            for name in PARTS}


def part_rows(snap: Snapshot, k: int, names=PARTS, min_seconds: float = 1.0, report=None) -> list[dict]:
    """Time each part over ``k`` ticks of the snapshot's batch: seconds and us per episode-tick."""
    programs = _programs(snap.arenas, k)
    b = len(snap.ep[0])
    rows = []
    for name in names:
        init, program = programs[name]
        carry = init(snap.ep, snap.carry)
        t = host.timed(program, (snap.ep, carry), min_seconds, REPEATS)
        rows.append({"part": name, "batch": b, "ticks": k, "compile_s": t.compile_s, "seconds": t.best,
                     "mean_seconds": t.seconds, "repeats": t.repeats, "us_per_episode_tick": 1e6 * t.best / (b * k)})
        if report:
            report(rows[-1])
    full = next((r["us_per_episode_tick"] for r in rows if r["part"] == "tick"), None)
    for r in rows:
        r["share_of_tick"] = None if full is None else r["us_per_episode_tick"] / full
    return rows


def solver_stats(snap: Snapshot) -> dict:
    """Constraint-solver iterations of the snapshot's last physics step, and how many touch a wall."""
    data, es, _ = snap.carry
    niter = np.asarray(data._impl.solver_niter)
    return {"episodes": int(niter.size), "solver_niter_mean": float(niter.mean()),
            "solver_niter_max": int(niter.max()), "touching": int(np.asarray(es.metrics.touching).sum()),
            "done": int(np.asarray(es.metrics.success).sum())}


def mujoco_rows(config, ticks: int, episode: int = 0) -> list[dict]:
    """The MuJoCo C episode loop (``bugjax.rollout.run_episode``, one tick: observe, clearance,
    the jitted ``core.advance``, the record to numpy, the physics tick) timed part by part over
    ``ticks`` ticks of workload episode ``episode`` (stopping early at success)."""
    import time

    import jax

    from bugjax import noise as N
    from bugjax.control import ALGORITHMS, ControlParams
    from bugjax.control.state import HIT_CAPACITY
    from bugjax.physics.mujoco_backend import Episode
    from bugjax.rollout import core
    from bugjax.rollout import mujoco as RM
    from bugjax.sweep import arenas as arena_io
    from bugjax.sweep import plan as P

    plan = P.flatten(config).take(np.array([episode]))
    arena = arena_io.arena(config, int(plan.arena[0]))
    point = config.noise[int(plan.noise[0])]
    noise = N.make_noise(point.odometry_sigma, point.odometry_model, point.p_fp, point.p_fn, point.distance_sigma)
    sim = Episode.from_arena(arena)
    walls = np.asarray(arena.walls, np.float64).reshape(-1, 4)
    es = core.begin(ALGORITHMS[config.algorithms[int(plan.algorithm[0])]], np.asarray(arena.start, np.float32),
                    np.asarray(arena.target, np.float32), N.episode_key(int(arena.seed or 0), int(plan.seed[0])),
                    1, HIT_CAPACITY, float(arena.heading))
    cparams = ControlParams()
    clock = dict.fromkeys(("observe", "clearance", "advance", "record", "physics"), 0.0)
    pose, ranges = sim.observe()
    RM._advance(cparams, noise, es, pose, ranges, RM._gap(walls, pose[:2]))  # compile outside the clock
    n = 0
    for n in range(1, ticks + 1):
        t0 = time.perf_counter()
        pose, ranges = sim.observe()
        t1 = time.perf_counter()
        g = RM._gap(walls, pose[:2])
        t2 = time.perf_counter()
        es, command, record = RM._advance(cparams, noise, es, pose, ranges, g)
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


def _with_option(xml: str, option: str) -> str:
    if not option:
        return xml
    tag = "<option "
    if option.startswith("timestep="):
        import re

        return re.sub(r'timestep="[^"]*"', option, xml, count=1)
    return xml.replace(tag, f"{tag}{option} ", 1)


def probe_deviation(option: str) -> float:
    """Largest distance (m) between MuJoCo C's scripted probe run with ``option`` and with the
    shipped settings (``bugjax.physics.timing.SCRIPT`` in its ``ROOM``)."""
    from envgen.arena import from_boxes
    from envgen.mjcf import arena_to_mjcf

    from bugjax.physics import timing
    from bugjax.physics.mujoco_backend import Episode

    arena = from_boxes(timing.ROOM, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)
    xml = arena_to_mjcf(arena)
    ref = Episode(xml).run(timing.SCRIPT)[0]
    other = Episode(_with_option(xml, option)).run(timing.SCRIPT)[0]
    return float(np.max(np.hypot(*(other[:, :2] - ref[:, :2]).T)))


def lever_rows(config, snap: Snapshot, k: int, levers=LEVERS, min_seconds: float = 1.0, report=None) -> list[dict]:
    """``physics`` timed under each lever's settings from the snapshot's poses and commands."""
    import jax

    from bugjax.errors import BugjaxError
    from bugjax.physics import mjx_backend as P
    from bugjax.physics import model as robot_model
    from bugjax.rollout import mjx as R
    from bugjax.sweep import arenas as arena_io

    data, _, command = snap.carry
    b = len(snap.ep[0])
    rows = []
    for name, kwargs, option in levers:
        row = {"lever": name, "option": option, **kwargs, "batch": b, "ticks": k}
        try:
            arenas = R.prepare(arena_io.arenas(config), robot_xml=_with_option(robot_model.robot_xml(), option),
                               **kwargs)
        except BugjaxError as exc:  # e.g. 4 active walls cannot hold every arena's crowded corners
            rows.append({**row, "skipped": str(exc)})
            continue

        def start(ep, q, v, cmd):
            d = P.reset(P.select_arena(arenas.model, ep[0]))
            return d.replace(qpos=q, qvel=v), cmd

        carry = jax.jit(jax.vmap(start))(snap.ep, data.qpos, data.qvel, command)
        init, program = _programs(arenas, k)["physics"]
        t = host.timed(program, (snap.ep, carry), min_seconds, REPEATS)
        row.update(substeps=arenas.model.substeps, compile_s=t.compile_s, seconds=t.best, mean_seconds=t.seconds,
                   repeats=t.repeats, us_per_episode_tick=1e6 * t.best / (b * k),
                   probe_deviation_m=probe_deviation(option) if option else 0.0)
        rows.append(row)
        if report:
            report(row)
    base = next((r["us_per_episode_tick"] for r in rows if "seconds" in r), None)
    for r in rows:
        if "seconds" in r and base:
            r["relative"] = r["us_per_episode_tick"] / base
    return rows
