"""Alg2 (Sankaranarayanan and Vidyasagar): Com1 with a hit-point memory.

Reversal at a stored hit point as Alg1, but a leave wins over a reversal in the same tick, and
while turning to the target facing it wins over a wall ahead (study code). Its corner manoeuvre
after a leave is ``leave_straight_alg2``, ``leave_radius_alg2``.
"""

from bugjax._src.control.spec import AlgorithmSpec


def leave(p, st, obs, ctx):
    return ctx.free & ctx.closer


def leave_arc(p):
    return p.leave_straight_alg2, p.leave_radius_alg2


SPEC = AlgorithmSpec(name="alg2", label="Alg2", color="#9467bd", leave=leave, leave_arc=leave_arc,
                     memory=True, facing_wins=True, description="Com1 with hit-point memory")
