"""Alg1 (Sankaranarayanan and Vidyasagar): Bug2 with a hit-point memory.

Meeting a stored hit point away from H (or a false-positive recognition) turns it 180 degrees
and reverses the direction, at most once per obstacle; a hit at a stored point reverses at once.
It tests the reversal after the leave (a reversal wins, study code) and uses the tighter slope
window ``mline_slope_alg1``.
"""

from bugjax._src.control import rules
from bugjax._src.control import state as S
from bugjax._src.control.spec import AlgorithmSpec


def leave(p, st, obs, ctx):
    return rules.mline_leave(p, st, obs, ctx, p.mline_slope_alg1)


SPEC = AlgorithmSpec(name="alg1", label="Alg1", color="#d62728", leave=leave, memory=True,
                     watch_turn=rules.mline_watch, leave_event=S.EV_LEAVE_MLINE, reversal_wins=True,
                     description="Bug2 with hit-point memory")
