"""Leave-rule building blocks shared by several algorithms: the M-line test.

The study's M-line test compares the slope of the line to the target with the start's, within a
window, while the target is still ahead along x (``mline_model`` 0); ours is within
``mline_tol`` of the start-target segment or crossed it this tick (``mline_model`` 1).
"""

from __future__ import annotations

import jax.numpy as jnp

from bugjax._src.control import state as S


def on_mline(params, st, obs, e, slope_tol):
    """Whether the estimated position is on the M-line (``e``: its signed distance from it)."""
    d0 = st.target_xy - st.start_xy
    dn = st.target_xy - obs.xy
    safe = lambda v: jnp.where(jnp.abs(v) < 1e-6, 1e-6, v)  # noqa: E731
    slope0, slope = d0[1] / safe(d0[0]), dn[1] / safe(dn[0])
    study = (dn[0] * d0[0] > 0) & (jnp.abs(slope - slope0) < slope_tol)
    along = S.mline_fraction(st.start_xy, st.target_xy, obs.xy)
    between = (along >= 0) & (along <= 1)  # the M-line is the start-target segment
    ours = between & ((jnp.abs(e) < params.mline_tol) | (e * st.mline_prev < 0))
    return jnp.where(params.mline_model == 0, study, ours)


def mline_leave(params, st, obs, ctx, slope_tol):
    """Bug2's rule: on the M-line, closer than d(H, T), away from H and the last leave."""
    return on_mline(params, st, obs, ctx.e, slope_tol) & ctx.closer & ctx.away_h & ctx.away_l


def mline_watch(params):
    """bug2/alg1 turn in place after a leave and ignore walls until facing (study), unless
    ``mline_rotate`` 1 (as com)."""
    return params.mline_rotate == 1
