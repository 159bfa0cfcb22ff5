"""Com1 (paper section 2.1): Com, leaving only closer to the target than at the hit point.

The study's ``i_bug`` controller: free way toward the target and the measured distance below
d(H, T); its own corner manoeuvre after a leave (``leave_straight_com1``, ``leave_radius_com1``).
"""

from bugjax._src.control.spec import AlgorithmSpec


def leave(p, st, obs, ctx):
    return ctx.free & ctx.closer


def leave_arc(p):
    return p.leave_straight_com1, p.leave_radius_com1


SPEC = AlgorithmSpec(name="com1", label="Com1", color="#ff7f0e", leave=leave, leave_arc=leave_arc,
                     description="leave when free and closer than the hit point")
