"""The training fitness: success first, shaped by progress to the target and a time penalty.

An episode's fitness is the sum of the environment's rewards (``reward``, one per tick), which
telescopes to

    fitness = SUCCESS_BONUS * success + (d_start - d_end) / d_start - TIME_PENALTY * ticks / T

with d the true distance to the target (d_end at the last tick run), ``ticks`` the ticks run
(up to the reaching tick) and T the episode's tick budget. Progress is at most 1 and the time
penalty at most ``TIME_PENALTY``, so with ``SUCCESS_BONUS`` = 2 any success outranks any
failure (success first); among successes the faster ranks higher, among failures the one that
ended closer. A policy's fitness is the mean over its episodes (arenas x noise draws).

Where it follows Butterworth, Savani and Tuyls (2019, arXiv 1904.06239): they too evolve
controllers on the study's generated arenas, score reaching the goal above everything else and
rank the rest by how near they got; the normalisation by the start distance and the linear time
penalty are ours (we did not have their exact constants), chosen so that arenas of different
sizes weigh alike and a policy that reaches the goal sooner wins.
"""

from __future__ import annotations

import jax.numpy as jnp

from bugjax._src import metrics as M

SUCCESS_BONUS = 2.0
TIME_PENALTY = 0.5


def reward(before: M.Metrics, after: M.Metrics, start_d, ticks: int):
    """This tick's reward from the metrics before and after it: the share of the start distance
    gained, the time penalty of a tick run, and the bonus at the reaching tick."""
    prev = jnp.where(jnp.isfinite(before.final_distance), before.final_distance, start_d)
    gained = jnp.where(after.ticks > before.ticks, prev - after.final_distance, 0.0) / jnp.maximum(start_d, 1e-3)
    ran = (after.ticks - before.ticks).astype(jnp.float32)
    reached = (after.success & ~before.success).astype(jnp.float32)
    return gained - TIME_PENALTY * ran / ticks + SUCCESS_BONUS * reached


def episode(m: M.Metrics, start_d, ticks: int):
    """The fitness of a finished episode from its metrics (the sum of its rewards)."""
    progress = (start_d - m.final_distance) / jnp.maximum(start_d, 1e-3)
    progress = jnp.where(jnp.isfinite(progress), progress, 0.0)
    return SUCCESS_BONUS * m.success + progress - TIME_PENALTY * m.ticks / ticks
