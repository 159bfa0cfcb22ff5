"""Com (paper section 2.1): leave as soon as the way toward the target is free.

After a free leave with the target on the wall side it goes around the corner (straight
``leave_straight_com``, then the arc of ``leave_radius_com``); a wall seen while turning to the
target resumes wall following.
"""

from bugjax._src.control.spec import AlgorithmSpec


def leave(p, st, obs, ctx):
    return ctx.free


def leave_arc(p):
    return p.leave_straight_com, p.leave_radius_com


SPEC = AlgorithmSpec(name="com", label="Com", color="#1f77b4", leave=leave, leave_arc=leave_arc,
                     description="leave when the way toward the target is free")
