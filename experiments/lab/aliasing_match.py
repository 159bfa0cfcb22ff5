"""The flat false-positive rate of the same mean as the aliasing model, measured on episodes.

    python experiments/lab/aliasing_match.py --arenas 4 --p-fp 0.02 0.05 0.1 --alias-scale 0.1

The ``aliasing`` FP model (``bugjax._src.noise.FP_MODELS``) draws on every wall-following tick with
probability ``p_fp * s``, ``s`` the similarity of the current ranges to the signatures stored with
the hit points, so its rate depends on where the robot drives. The controller sums that
probability over the wall-following ticks (``ControlState.fp_mass``, ``wf_ticks``); this runs
Alg1 and Alg2 under the aliasing model on generated arenas ``0..N-1`` (MJX on the default JAX
device) and prints, per algorithm and ``p_fp``, the mean rate ``sum fp_mass / sum wf_ticks``:
the matched flat ``tick`` model's ``p_fp`` (the flat model draws on the same ticks with that
probability, so both expect the same number of FP draws per wall-following tick). Pooled over
the two algorithms too, the value a study config uses for both.
"""

from __future__ import annotations

import argparse

import numpy as np


def measure(arenas, algorithms, p_fps, alias_scale: float, ticks: int = 3000, episode_seed: int = 0):
    """``{(algorithm, p_fp): (fp_mass sum, wf_ticks sum)}`` over ``arenas`` under the aliasing model."""
    import jax.numpy as jnp

    from bugjax._src import noise as N
    from bugjax._src.control import ALGORITHMS
    from bugjax._src.rollout import mjx as R

    prepared = R.prepare(arenas)
    run = R.make_rollout(prepared, ticks=ticks)
    combos = [(a, g, p) for a in range(len(arenas)) for g in algorithms for p in p_fps]
    noise = N.NoiseParams(p_fp=jnp.asarray([p for *_, p in combos], jnp.float32),
                          fp_model=jnp.full(len(combos), N.FP_MODELS["aliasing"], jnp.int32),
                          alias_scale=jnp.full(len(combos), alias_scale, jnp.float32))
    result = run(jnp.asarray([a for a, *_ in combos]), jnp.asarray([ALGORITHMS[g] for _, g, _ in combos]),
                 noise, jnp.full(len(combos), episode_seed))
    mass = np.asarray(result.final.ctrl.fp_mass, np.float64)
    wf = np.asarray(result.final.ctrl.wf_ticks, np.int64)
    out: dict = {}
    for (_, g, p), m, w in zip(combos, mass, wf):
        prev = out.get((g, p), (0.0, 0))
        out[(g, p)] = (prev[0] + m, prev[1] + w)
    return out


def main(argv=None) -> int:
    from envgen.generate import generate

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--arenas", type=int, default=4, help="arena seeds 0..N-1 (default 4)")
    ap.add_argument("--p-fp", type=float, nargs="+", default=[0.02, 0.05, 0.1], help="aliasing peak rates")
    ap.add_argument("--alias-scale", type=float, default=0.1, help="similarity scale, m (default 0.1)")
    ap.add_argument("--ticks", type=int, default=3000, help="ticks per episode (default 3000: 300 s)")
    args = ap.parse_args(argv)
    algorithms = ("alg1", "alg2")
    sums = measure([generate(seed=s) for s in range(args.arenas)], algorithms, args.p_fp, args.alias_scale, args.ticks)
    for p in args.p_fp:
        parts = [f"{g} {sums[(g, p)][0] / max(sums[(g, p)][1], 1):.5f} ({sums[(g, p)][1]} wf ticks)"
                 for g in algorithms]
        pooled = sum(sums[(g, p)][0] for g in algorithms) / max(sum(sums[(g, p)][1] for g in algorithms), 1)
        print(f"aliasing p_fp {p:g}, scale {args.alias_scale:g}: mean FP rate per wall-following tick "
              f"{', '.join(parts)}; pooled {pooled:.5f} = matched flat p_fp")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
