"""A workload's episodes as the arguments of the batched rollout program (host numpy).

``spread(config, b)`` picks ``b`` episodes of a sweep config spread evenly over its canonical
order (so a small batch still mixes arenas, algorithms and noise levels; past the workload's
size it cycles); ``arguments(config, plan, arena_index)`` lays them out as
``bugjax.rollout.mjx.episode_fn``'s arguments, exactly as the sweep engine does (same noise
columns, s_WF = +1, default controller parameters), with ``arena_index`` mapping the config's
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
    """``(arena_idx, algorithm, noise, episode_seed, side, cparams)`` with (B,) leaves."""
    from bugjax.control import ALGORITHMS, ControlParams
    from bugjax.control.params import batched
    from bugjax.sweep import engine

    b = len(plan)
    arenas = plan.arena if arena_index is None else np.asarray(arena_index)[plan.arena]
    alg_ids = np.array([ALGORITHMS[a] for a in config.algorithms], np.int32)
    return (
        arenas.astype(np.int32),
        alg_ids[plan.algorithm],
        engine._noise_params(config, plan.noise),  # the engine's own noise columns
        plan.seed.astype(np.int32),
        np.ones(b, np.int32),
        batched(ControlParams(), b),
    )
