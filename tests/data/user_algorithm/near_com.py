"""NearCom: Com, but it leaves the wall only once the target is within ``radius`` (3 m)."""

from bugjax import AlgorithmSpec, Param


def leave(params, state, obs, ctx):
    # ctx.free: the way toward the target is free (Com's rule); obs.distance: measured, noisy.
    return ctx.free & (obs.distance < NearCom.param(params, "radius"))


def leave_arc(params):
    # After a free leave toward the wall side, go around the corner as Com does.
    return params.leave_straight_com, params.leave_radius_com


RADIUS = Param("radius", default=3.0, lo=0.0, hi=100.0, doc="leave only within this distance of the target, m")
NearCom = AlgorithmSpec(name="near_com", label="NearCom", color="#17becf", leave=leave, leave_arc=leave_arc,
                        params=(RADIUS,))
