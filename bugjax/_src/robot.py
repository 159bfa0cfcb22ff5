"""FootBot-like robot constants and the differential-drive command interface.

Numbers are the study code's (DESIGN.md section 3). Conventions used everywhere in bugjax:
world frame x right, y up, yaw counter-clockwise from +x; robot frame x forward, y left;
``omega`` > 0 turns the robot counter-clockwise (left). The paper's pseudo-code writes
``omega`` clockwise-positive (``s_WF = +1`` = wall on the right); controllers convert.

Ray layout (22 rangefinders on the body perimeter, distances measured from the perimeter,
no hit reads ``RANGE_MAX``): index ``RIGHT`` = -90 deg, ``LEFT`` = +90 deg, indices
``FRONT`` = 20 rays evenly over [-0.52, +0.52] rad, ordered right to left.
"""

from __future__ import annotations

import numpy as np

BODY_RADIUS = 0.085  # m, body cylinder and sphere collider
BODY_HEIGHT = 0.15  # m, visual cylinder
WHEEL_RADIUS = 0.029  # m
HALF_WHEEL_BASE = 0.07  # m
FORWARD_SPEED = 0.35  # m/s, c_v of the study
TURN_RATE = 0.86  # rad/s, c_omega for in-place turns
MAX_WHEEL_SPEED = 0.5 / WHEEL_RADIUS  # rad/s: 0.5 m/s at the rim, headroom above c_v for arcs
RANGE_MAX = 2.0  # m, rangefinder cutoff
CONTROL_DT = 0.1  # s, 10 Hz control tick as in the study

N_FRONT = 20
FRONT_HALF_ANGLE = 0.52  # rad
RIGHT, LEFT = 0, 1
FRONT = slice(2, 2 + N_FRONT)
N_RAYS = 2 + N_FRONT
RAY_ANGLES = np.concatenate(
    [[-np.pi / 2, np.pi / 2], np.linspace(-FRONT_HALF_ANGLE, FRONT_HALF_ANGLE, N_FRONT)]
)
# Robot models (``models/``, package ``bugjax.models``): the planar base driven by (v, omega) on
# slide/hinge joints (the default, the study's kinematics), or two driven wheels on a floor with
# friction (``footbot_wheeled.xml``: odometry from wheel encoders, slip from the physics).
ROBOTS: dict[str, str] = {"planar": "footbot.xml", "wheeled": "footbot_wheeled.xml"}

FRONT_RIGHT = 2  # outermost right front ray (-0.52 rad): r_f for right-sided wall following
FRONT_LEFT = 2 + N_FRONT - 1  # outermost left front ray (+0.52 rad): r_f for left-sided


def wheel_speeds(v, omega, xp=np):
    """(left, right) wheel angular speeds for body speed ``v`` and yaw rate ``omega``."""
    return (v - HALF_WHEEL_BASE * omega) / WHEEL_RADIUS, (v + HALF_WHEEL_BASE * omega) / WHEEL_RADIUS


def clip_command(v, omega, xp=np):
    """(v, omega) after clipping each wheel to ``MAX_WHEEL_SPEED``; works for numpy and jax.numpy."""
    left, right = wheel_speeds(v, omega, xp)
    left = xp.clip(left, -MAX_WHEEL_SPEED, MAX_WHEEL_SPEED)
    right = xp.clip(right, -MAX_WHEEL_SPEED, MAX_WHEEL_SPEED)
    v_out = WHEEL_RADIUS * (left + right) / 2
    omega_out = WHEEL_RADIUS * (right - left) / (2 * HALF_WHEEL_BASE)
    return v_out, omega_out
