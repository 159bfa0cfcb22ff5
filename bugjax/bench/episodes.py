"""A workload's episodes as the arguments of the batched rollout program (host numpy).

``spread(config, b)`` picks ``b`` episodes of a sweep config spread evenly over its canonical
order (so a small batch still mixes arenas, algorithms and noise levels; past the workload's
size it cycles); ``arguments(config, plan, arena_index)`` lays them out as
``bugjax.rollout.mjx.episode_fn``'s arguments, exactly as the sweep engine does (same noise
columns, s_WF = +1, the config's controller parameters), with ``arena_index`` mapping the config's
arena positions to rows of the prepared ``Arenas`` (identity by default).
"""

from __future__ import annotations

import numpy as np


def spread(config, b: int, keep=None):
    """``b`` episodes of ``config`` (a ``bugjax.sweep.plan.Plan``), evenly spaced over the ones
    whose arena index is in ``keep`` (all arenas when None), cycling when ``b`` is larger."""
    from bugjax.sweep import plan as P

    plan = P.flatten(config)
    rows = np.arange(len(plan)) if keep is None else np.flatnonzero(np.isin(plan.arena, list(keep)))
    n = len(rows)
    pick = (np.arange(b) * n) // b if b <= n else np.arange(b) % n
    return plan.take(rows[pick])


def arguments(config, plan, arena_index=None) -> tuple:
    """``(arena_idx, algorithm, noise, episode_seed, side, cparams)`` with (B,) leaves: the sweep
    engine's own ``program_args``."""
    from bugjax.sweep import engine

    return engine.program_args(config, plan, arena_index)
