"""Per-episode metrics (DESIGN.md section 6), accumulated inside the rollout from ground truth.

``Metrics`` is the running record of one episode (a PyTree, (B,) leaves in a batch);
``update`` folds in one tick; ``summarise`` turns finished records into plain numbers on the
host, adding the arena's optimal length and the normalised length. Failed runs keep their full
path (the paper's box plots include them).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import robot

SUCCESS_RADIUS = 1.0  # m: the target counts as reached within this true distance (paper 5.1)
CONTACT_TOL = 1e-3  # m: the collider touches a wall when its clearance is below this
UNSTABLE_EXTENT = 1e3  # m: a position this far out means the physics blew up


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Metrics:
    """Running metrics of one episode.

    success      () bool     within SUCCESS_RADIUS of the target at some tick
    goal_tick    () int32    first tick within SUCCESS_RADIUS (-1 while not reached)
    ticks        () int32    ticks run (up to and including the success tick)
    path_length  () float32  summed true displacement until success or timeout (m)
    hit_count    () int32    obstacle hits (new encounters, FORWARD -> wall following)
    collisions   () int32    contact onsets between the collider and a wall
    touching     () bool     in contact at the last tick (for onset counting)
    final_distance () float32 true distance to the target at the last tick run (m)
    unstable     () bool     the pose became NaN/inf or left the arena by UNSTABLE_EXTENT
    overflow     () bool     the hit-point memory overflowed (a point was dropped)
    stopped      () bool     the controller gave up (mode ``STOPPED``, e.g. Bug1 found the target
                             unreachable): the episode ended there, not a success
    """

    success: jax.Array
    goal_tick: jax.Array
    ticks: jax.Array
    path_length: jax.Array
    hit_count: jax.Array
    collisions: jax.Array
    touching: jax.Array
    final_distance: jax.Array
    unstable: jax.Array
    overflow: jax.Array
    stopped: jax.Array

    @property
    def ended(self):
        """Reached the target or gave up: the episode is over (frozen from the next tick)."""
        return self.success | self.stopped


def empty() -> Metrics:
    """Metrics before the first tick."""
    return Metrics(
        success=jnp.asarray(False),
        goal_tick=jnp.asarray(-1, jnp.int32),
        ticks=jnp.asarray(0, jnp.int32),
        path_length=jnp.asarray(0.0, jnp.float32),
        hit_count=jnp.asarray(0, jnp.int32),
        collisions=jnp.asarray(0, jnp.int32),
        touching=jnp.asarray(False),
        final_distance=jnp.asarray(jnp.inf, jnp.float32),
        unstable=jnp.asarray(False),
        overflow=jnp.asarray(False),
        stopped=jnp.asarray(False),
    )


def box_distances(centres, halves, xy, xp=jnp):
    """(N,) distances (m) from the point ``xy`` (2,) to the boxes ``centres``/``halves`` (N, 2) in
    the plane, 0 inside a box. ``xp``: ``jax.numpy`` (the programs) or ``numpy`` (the MuJoCo C
    loop's float64 and the physics checks): the one point-to-box distance of the package."""
    gap = xp.maximum(xp.abs(xy - centres) - halves, 0.0)
    return xp.sqrt(xp.sum(gap**2, axis=-1))


def clearance(centres, halves, live, xy, xp=jnp):
    """Gap between the robot's collider and the nearest live wall box (m; inf without walls).

    ``centres``/``halves`` (..., N, 2) box centres and half sizes in the plane, ``live`` (..., N)
    bool, ``xy`` (..., 1, 2) or (2,); leading axes batch the robots.
    """
    dist = xp.where(live, box_distances(centres, halves, xy, xp), xp.inf)
    return xp.min(dist, axis=-1, initial=xp.inf) - robot.BODY_RADIUS


def update(m: Metrics, tick, xy, dxy, target_xy, hit_event, gap, overflow, stopped=False) -> Metrics:
    """Fold in one tick observed at true position ``xy`` after moving ``dxy`` (frozen once done);
    ``stopped``: the controller gave up at this tick (counted as run, then frozen)."""
    active = ~m.ended
    d = jnp.sqrt(jnp.sum((target_xy - xy) ** 2))
    reached = active & (d < SUCCESS_RADIUS)
    touching = gap < CONTACT_TOL
    step = jnp.sqrt(jnp.sum(dxy**2))
    bad = ~jnp.all(jnp.isfinite(xy)) | jnp.any(jnp.abs(xy) > UNSTABLE_EXTENT)
    return Metrics(
        success=m.success | reached,
        goal_tick=jnp.where(reached, tick, m.goal_tick).astype(jnp.int32),
        ticks=(m.ticks + active).astype(jnp.int32),
        path_length=m.path_length + jnp.where(active & jnp.isfinite(step), step, 0.0),
        hit_count=(m.hit_count + (active & ~reached & hit_event)).astype(jnp.int32),
        collisions=(m.collisions + (active & touching & ~m.touching)).astype(jnp.int32),
        touching=jnp.where(active, touching, m.touching),
        final_distance=jnp.where(active, d, m.final_distance),
        unstable=m.unstable | (active & bad),
        overflow=m.overflow | overflow,
        stopped=m.stopped | (active & ~reached & stopped),
    )


def summarise(m: Metrics, optimal_length) -> list[dict]:
    """Plain per-episode dicts from (batched or single) metrics and the arenas' optimal lengths.

    Keys: success, time_to_goal (s, NaN when failed), path_length, optimal_length,
    normalised_length, hit_count, collision_count, final_distance, unstable, ticks, overflow, stopped.
    """
    host = jax.tree.map(lambda x: np.atleast_1d(np.asarray(x)), m)
    optimal = np.broadcast_to(np.asarray(optimal_length, np.float64), host.success.shape)
    rows = []
    for i in range(host.success.shape[0]):
        success = bool(host.success[i])
        path = float(host.path_length[i])
        opt = float(optimal[i])
        rows.append(
            dict(
                success=success,
                time_to_goal=float(host.goal_tick[i]) * robot.CONTROL_DT if success else float("nan"),
                path_length=path,
                optimal_length=opt,
                normalised_length=path / opt if opt > 0 else float("nan"),
                hit_count=int(host.hit_count[i]),
                collision_count=int(host.collisions[i]),
                final_distance=float(host.final_distance[i]),
                unstable=bool(host.unstable[i]),
                ticks=int(host.ticks[i]),
                overflow=bool(host.overflow[i]),
                stopped=bool(host.stopped[i]),
            )
        )
    return rows
