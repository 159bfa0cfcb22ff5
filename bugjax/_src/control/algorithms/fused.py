"""Fused: Alg2 whose loop detection cross-checks the hit-point memory against the distance memory.

The paper's own proposal (sections 6.2 and 7): Alg2 is the most resilient of the six because it
has two loop mechanisms, the hit-point list (reverse at a stored hit point) and the distance
memory (leave only closer than d(H, T)), but they act separately, so a failure of either one
still acts: a false-positive recognition reverses anywhere, a false negative misses a loop, and
odometry drift makes position matches of both kinds. Here each stored hit point also keeps the
distance measured at it, and a loop (a stored hit point met) is declared only when the two
memories agree:

1. Confirmation: a recognition (the memory's match, or a false-positive draw) counts only if the
   measured distance is within ``tol`` of the distance recorded at some stored hit point. A
   spurious recognition happens at a place unrelated to the stored points and is mostly vetoed;
   a true one passes (``tol`` = ``match_box`` * sqrt(2), the widest distance difference inside
   the match box, plus ``fused_k`` sigma of the distance noise).
2. Fallback: a hit point within ``fused_box`` (a coarser box, drift-tolerant) of a stored hit
   point whose recorded distance matches within ``match_box`` * sqrt(2) counts as met even if the
   recognition missed it (a false negative). Both cues must agree here too.
3. Noise awareness: the controller estimates its distance noise from the tick-to-tick changes of
   the measurement (the true distance moves at most ``c_v`` dt per tick, so the mean squared
   change over two is the noise variance; exponential average, ``ALPHA``). Above
   ``fused_sigma_max`` the distance memory is not trusted: no veto, no fallback, and it is Alg2,
   the hit-point memory deciding alone; below, ``tol`` widens with the estimate.

The leave rule, corner manoeuvre and test order are Alg2's, so without noise it runs as Alg2
except where the fallback sees a stored point the 0.5 m box misses. It uses the measured
distance only, never the distance from its own position estimate to the known target: in this
simulation the distance sensor measures from the estimate (``bugjax._src.noise``), which would make
the estimate a noise-free distance sensor, an artefact no real beacon has.
"""

import math

import jax.numpy as jnp

from bugjax._src.control import hitpoints
from bugjax._src.control import state as S
from bugjax._src.control.algorithms import alg2
from bugjax._src.control.spec import AlgorithmSpec

NAME = "fused"
K = S.HIT_CAPACITY
ALPHA = 0.05  # weight of this tick in the distance-noise estimate (about 20 ticks, 2 s)


def _init(start, target):
    return {"d_mem": jnp.zeros(K, jnp.float32), "n_mem": jnp.int32(0), "d_prev": jnp.float32(jnp.nan),
            "var": jnp.float32(0.0)}


def _cues(p, st, obs):
    """(distance consistent with a stored hit point, fallback match, distance trusted)."""
    e = st.extra[NAME]
    k = min(K, st.hits.shape[0])
    sigma = jnp.sqrt(e["var"])
    trusted = sigma < p.fused_sigma_max
    near = p.match_box * math.sqrt(2.0)
    valid = jnp.arange(k) < jnp.minimum(e["n_mem"], st.n_hits)
    diff = jnp.abs(obs.distance - e["d_mem"][:k])
    consistent = jnp.any(valid & (diff < near + p.fused_k * sigma))
    coarse = jnp.any(valid & (diff < near) & hitpoints.in_box(st.hits[:k], obs.xy, p.fused_box))
    return consistent, coarse & trusted, trusted


def recognise(p, st, obs, known, fp):
    consistent, fallback, trusted = _cues(p, st, obs)
    confirm = consistent | ~trusted
    return (known & confirm) | fallback, fp & confirm


def track(p, st, obs, f):
    e = st.extra[NAME]
    change = obs.distance - e["d_prev"]
    var = jnp.where(jnp.isfinite(change), (1 - ALPHA) * e["var"] + ALPHA * 0.5 * change**2, e["var"])
    stored = st.n_hits > e["n_mem"]
    slot = jnp.clip(st.n_hits - 1, 0, K - 1)
    d_mem = e["d_mem"].at[slot].set(jnp.where(stored & (st.n_hits <= K), st.d_hit, e["d_mem"][slot]))
    return {"d_mem": d_mem, "n_mem": st.n_hits.astype(jnp.int32), "d_prev": obs.distance,
            "var": var.astype(jnp.float32)}


SPEC = AlgorithmSpec(
    name=NAME, label="Fused", color="#393b79", leave=alg2.leave, leave_arc=alg2.leave_arc, memory=True,
    facing_wins=True, recognise=recognise,
    extra={"d_mem": ((K,), "float32"), "n_mem": ((), "int32"), "d_prev": ((), "float32"), "var": ((), "float32")},
    init_extra=_init, track=track,
    description="Alg2 with hit-point recognition cross-checked against the distance memory",
)
