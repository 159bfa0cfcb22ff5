"""Rev1 (Horiuchi and Noborio 2001, paper section 2.1): Alg1 with alternating local directions.

At each new hit point the wall-following direction alternates (the run's direction at the first,
the other at the second, ...), and the direction used at each hit point is remembered beside it
in the hit-point list. A hit at a stored hit point takes the reverse of the direction remembered
there; meeting a stored hit point while following reverses, as Alg1 (``alternating`` builds
these rules for Rev1 and Rev2). Directions of hit points beyond ``state.HIT_CAPACITY`` are not
remembered (the reverse of the current direction is taken there, as Alg1).
"""

import jax.numpy as jnp

from bugjax._src.control import hitpoints
from bugjax._src.control import state as S
from bugjax._src.control.algorithms import alg1
from bugjax._src.control.spec import AlgorithmSpec

K = S.HIT_CAPACITY


def alternating(name: str) -> dict:
    """The ``AlgorithmSpec`` fields of the alternating direction rule, extra state under ``name``."""

    def init(start, target):
        return {"n_new": jnp.int32(0), "h_side": jnp.int32(0), "n_stored": jnp.int32(0),
                "dirs": jnp.zeros(K, jnp.int32)}

    def hit_side(p, st, obs, known):
        e = st.extra[name]
        rows = jnp.arange(st.hits.shape[0])
        at = (rows < st.n_hits) & hitpoints.in_box(st.hits, obs.xy, p.match_box)
        j = jnp.argmax(at)  # the first stored point met
        remembered = jnp.where(j < K, e["dirs"][jnp.minimum(j, K - 1)], 0)
        reverse = jnp.where(remembered != 0, -remembered, -st.side)
        alternate = jnp.where(e["n_new"] % 2 == 0, st.init_side, -st.init_side)
        return jnp.where(known, reverse, alternate).astype(jnp.int32)

    def track(p, st, obs, f):
        e = st.extra[name]
        hit = (st.event == S.EV_HIT) | (st.event == S.EV_HIT_KNOWN)
        stored = st.n_hits > e["n_stored"]
        slot = st.n_hits - 1
        write = stored & (slot < K)
        dirs = e["dirs"].at[jnp.clip(slot, 0, K - 1)].set(
            jnp.where(write, e["h_side"], e["dirs"][jnp.clip(slot, 0, K - 1)]))
        return {"n_new": (e["n_new"] + (st.event == S.EV_HIT)).astype(jnp.int32),
                "h_side": jnp.where(hit, st.side, e["h_side"]).astype(jnp.int32),
                "n_stored": st.n_hits.astype(jnp.int32), "dirs": dirs}

    return dict(hit_side=hit_side, init_extra=init, track=track,
                extra={"n_new": ((), "int32"), "h_side": ((), "int32"), "n_stored": ((), "int32"),
                       "dirs": ((K,), "int32")})


SPEC = AlgorithmSpec(name="rev1", label="Rev1", color="#bcbd22", leave=alg1.leave, memory=True,
                     watch_turn=alg1.SPEC.watch_turn, leave_event=alg1.SPEC.leave_event, reversal_wins=True,
                     description="Alg1 alternating the local direction at each new hit point",
                     **alternating("rev1"))
