"""Per-episode metrics (DESIGN.md section 6), accumulated inside the rollout from ground truth.

``Metrics`` is the running record of one episode (a PyTree, (B,) leaves in a batch);
``update`` folds in one tick; ``summarise`` turns finished records into plain numbers on the
host, adding the arena's optimal length and the normalised length. Failed runs keep their full
path (the paper's box plots include them).

Two length metrics (``LENGTH_METRICS``): bugjax's (the path until the tick that enters the success
radius, over the padded optimal path between the start and the target) and the study's, from its
analysis scripts (knmcguire/bug_algorithms, matlab/bug_performance_plots_noise.m lines 64-85 and
bug_performance_plots_2.m lines 47-68): the logged true positions up to the last one outside 1 m,
plus the smallest distance to the target among them (for a failed run: the whole run, its
closest approach), over the unpadded A* between two fixed pixels of the map
(``envgen.paths.study_astar_length``). ``study_path`` is the same without the added distance, as
the study's recognition and distance-noise scripts have it (bug_performance_plots_FN_FP.m line
62, bug_performance_plots_range_noise.m line 64: ``value_distance = 0``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.errors import lookup

SUCCESS_RADIUS = 1.0  # m: the target counts as reached within this true distance (paper 5.1)
CONTACT_TOL = 1e-3  # m: the collider touches a wall when its clearance is below this
UNSTABLE_EXTENT = 1e3  # m: a position this far out means the physics blew up
# What ``normalised_length`` is (module docstring): name -> the summary key it copies.
LENGTH_METRICS = {"bugjax": "normalised_length_bugjax", "study": "normalised_length_study",
                  "study_path": "normalised_length_study_path"}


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
    path_outside () float32  summed true displacement of the ticks ending outside SUCCESS_RADIUS
                             (the study's logged path: the step into the radius not counted)
    closest      () float32  smallest true distance to the target at those ticks (m; inf before)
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
    path_outside: jax.Array
    closest: jax.Array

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
        path_outside=jnp.asarray(0.0, jnp.float32),
        closest=jnp.asarray(jnp.inf, jnp.float32),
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
    counted = active & jnp.isfinite(step)
    outside = active & ~reached
    return Metrics(
        success=m.success | reached,
        goal_tick=jnp.where(reached, tick, m.goal_tick).astype(jnp.int32),
        ticks=(m.ticks + active).astype(jnp.int32),
        path_length=m.path_length + jnp.where(counted, step, 0.0),
        hit_count=(m.hit_count + (active & ~reached & hit_event)).astype(jnp.int32),
        collisions=(m.collisions + (active & touching & ~m.touching)).astype(jnp.int32),
        touching=jnp.where(active, touching, m.touching),
        final_distance=jnp.where(active, d, m.final_distance),
        unstable=m.unstable | (active & bad),
        overflow=m.overflow | overflow,
        stopped=m.stopped | (active & ~reached & stopped),
        path_outside=m.path_outside + jnp.where(counted & outside, step, 0.0),
        closest=jnp.where(outside, jnp.minimum(m.closest, d), m.closest),
    )


def summarise(m: Metrics, optimal_length, study_optimal=float("nan"), length_metric: str = "bugjax") -> list[dict]:
    """Plain per-episode dicts from (batched or single) metrics, the arenas' optimal lengths and
    their study A* lengths (``Arena.study_optimal_length``; NaN where the grid is not the study's).

    Keys: success, time_to_goal (s, NaN when failed), path_length, optimal_length,
    normalised_length (the ``length_metric`` one of ``LENGTH_METRICS``), normalised_length_bugjax,
    study_path_length, study_length (its path plus the closest approach), study_optimal_length,
    normalised_length_study, normalised_length_study_path, hit_count, collision_count,
    final_distance, unstable, ticks, overflow, stopped.
    """
    lookup(LENGTH_METRICS, length_metric, "length metric")
    host = jax.tree.map(lambda x: np.atleast_1d(np.asarray(x)), m)
    optimal = np.broadcast_to(np.asarray(optimal_length, np.float64), host.success.shape)
    study = np.broadcast_to(np.asarray(study_optimal, np.float64), host.success.shape)
    rows = []
    for i in range(host.success.shape[0]):
        success = bool(host.success[i])
        path = float(host.path_length[i])
        opt, ref = float(optimal[i]), float(study[i])
        outside = float(host.path_outside[i])
        closest = float(host.closest[i])
        study_length = outside + (closest if np.isfinite(closest) else 0.0)
        lengths = {"bugjax": _ratio(path, opt), "study": _ratio(study_length, ref),
                   "study_path": _ratio(outside, ref)}
        rows.append(
            dict(
                success=success,
                time_to_goal=float(host.goal_tick[i]) * robot.CONTROL_DT if success else float("nan"),
                path_length=path,
                optimal_length=opt,
                normalised_length=lengths[length_metric],  # checked by lookup above
                normalised_length_bugjax=lengths["bugjax"],
                study_path_length=outside,
                study_length=study_length,
                study_optimal_length=ref,
                normalised_length_study=lengths["study"],
                normalised_length_study_path=lengths["study_path"],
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


def _ratio(length: float, reference: float) -> float:
    """``length / reference``, NaN where the reference is not a positive finite length."""
    return length / reference if np.isfinite(reference) and reference > 0 else float("nan")
