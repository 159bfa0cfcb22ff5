"""How the physics timestep was chosen: wall hits at full speed for candidate timesteps.

``measure(timestep)`` runs MuJoCo C (identical physics to MJX, see the parity tests) on two
scripted probes with the robot model at that timestep:

- head-on: full wheel speed (0.5 m/s) straight into a 2 cm thin wall for 4 s; reports the peak
  and resting penetration (body radius minus the centre's distance to the wall) and whether the
  centre ever passed the wall's mid-plane (tunnelling);
- script: ``SCRIPT`` (drive into a wall, slide along it, turn in a corner, arc away), whose final
  pose is compared with a 1 ms reference run (``drift``).

``bugjax bench timestep`` prints the table; MJX cost per tick is proportional to the substeps
(``bugjax bench physics``). Measured with MuJoCo 3.17 (CPU):

=========  ========  ==============  =================  =========  ==================
timestep   substeps  peak pen. (mm)  resting pen. (mm)  tunnelled  drift vs 1 ms (mm)
=========  ========  ==============  =================  =========  ==================
0.02       5         12.87           2.67               no         3.99
0.01       10        3.62            0.76               no         1.80
0.005      20        5.34            0.76               no         0.80
0.0025     40        4.54            0.76               no         0.30
=========  ========  ==============  =================  =========  ==================

0.02 s fails the 1 cm penetration bound: MuJoCo clamps the contact time constant (solref 0.02 s)
to 2 dt, softening the wall. Smaller steps do not reduce the peak (the contact's own time constant
sets it) and only shrink a millimetre-level trajectory drift, for proportionally more MJX work.

Chosen: 0.01 s x 10 (footbot.xml ``<option timestep>``), see ``bugjax._src.physics.model``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from bugjax._src import metrics, robot
from bugjax._src.physics import model
from bugjax._src.physics.model import control
from bugjax._src.physics.mujoco_backend import Episode
from envgen.arena import from_boxes
from envgen.mjcf import arena_to_mjcf

CANDIDATES = (0.02, 0.01, 0.005, 0.0025)
REFERENCE = 0.001
FULL_SPEED = robot.MAX_WHEEL_SPEED * robot.WHEEL_RADIUS  # m/s with both wheels at the limit

# Scripted probe (T, 2): drive into the wall at x = 2, turn 59 deg, slide along it into the
# corner, turn in the corner, arc away. 300 ticks; the parity tests use the same sequence.
SCRIPT = np.array(
    [(robot.FORWARD_SPEED, 0.0)] * 70
    + [(0.0, robot.TURN_RATE)] * 12
    + [(robot.FORWARD_SPEED, 0.0)] * 120
    + [(0.0, -robot.TURN_RATE)] * 40
    + [(robot.FORWARD_SPEED, 0.5)] * 58
)

# A 4 x 4 m room (0.1 m walls) with one short interior wall; robot at the origin facing +x.
ROOM = [(0.0, 2.0, 2.05, 0.05), (0.0, -2.0, 2.05, 0.05), (2.0, 0.0, 0.05, 2.05),
        (-2.0, 0.0, 0.05, 2.05), (-0.8, 0.9, 0.3, 0.05)]
THIN_WALL = [(1.0, 0.0, 0.01, 1.0)]  # 2 cm thick, face at x = 0.99


def penetration(walls, xy) -> float:
    """Deepest overlap (m, >= 0) of the body disc at ``xy`` with any of ``walls`` (N, 4)."""
    walls = np.asarray(walls, dtype=np.float64)
    gap = metrics.clearance(walls[:, :2], walls[:, 2:], np.ones(len(walls), bool), np.asarray(xy)[:2], np)
    return float(max(0.0, -gap))


def _episode(walls, timestep: float, options: dict | None = None):
    arena = from_boxes(walls, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)
    xml = model.with_options(model.robot_xml(), {**(options or {}), "timestep": repr(timestep)})
    return Episode(arena_to_mjcf(arena, robot=xml))


def measure(timestep: float, options: dict | None = None) -> dict:
    """Penetration, tunnelling and trajectory drift of the robot at ``timestep`` (see module doc),
    with the other ``<option>`` attributes ``options`` (integrator, solver, ...) of the probe run;
    the 1 ms reference keeps the shipped ones."""

    hit = _episode(THIN_WALL, timestep, options)
    hit.data.ctrl[hit.layout.actuators] = control(FULL_SPEED, 0.0)
    peak, crossed = 0.0, False
    for _ in range(40 * hit.substeps):  # 4 s, every physics step inspected
        mujoco.mj_step(hit.model, hit.data)
        mujoco.mj_kinematics(hit.model, hit.data)
        x, y, _ = hit.pose()
        peak = max(peak, penetration(THIN_WALL, (x, y)))
        crossed |= x > THIN_WALL[0][0]
    resting = penetration(THIN_WALL, hit.pose())
    final = _episode(ROOM, timestep, options).run(SCRIPT)[0][-1]
    reference = _episode(ROOM, REFERENCE).run(SCRIPT)[0][-1]
    return {
        "timestep": timestep,
        "substeps": int(round(robot.CONTROL_DT / timestep)),
        "peak_penetration_mm": 1e3 * peak,
        "resting_penetration_mm": 1e3 * resting,
        "tunnelled": bool(crossed),
        "drift_mm": 1e3 * float(np.hypot(*(final[:2] - reference[:2]))),
    }
