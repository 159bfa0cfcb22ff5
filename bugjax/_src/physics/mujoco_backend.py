"""MuJoCo C backend: one episode on the CPU, stateful, for debugging and as the parity reference.

    episode = Episode.from_arena(arena)         # or Episode(mjcf_text_or_path)
    pose, ranges = episode.observe()             # (3,) ground truth (x, y, yaw), (22,) ranges
    episode.tick((v, omega))                     # one 0.1 s control tick of mj_step substeps
    episode.model, episode.data                  # the live MjModel / MjData, inspect any time
    episode.wheels()                             # (2,) wheel angles (wheeled robot; zeros if planar)
    episode.set_floor_friction(0.5)              # the wheeled robot's floor friction

The tick structure is the MJX backend's: the command is clipped through
``bugjax._src.robot.clip_command`` and written as actuator controls (forward v, lateral 0, yaw omega),
then ``substeps`` ``mj_step`` calls advance 0.1 s. Nothing runs between ticks, so the episode is
paused after every tick; ``ticks`` counts them. Ranges are MuJoCo's native rangefinder sensors,
evaluated at the current state (``mj_forward``) and converted by ``bugjax._src.physics.model.ranges``
(sites start 2 cm inside the perimeter; the reading is from the perimeter, in [0, RANGE_MAX], and
MuJoCo's -1 for no hit reads ``RANGE_MAX``). The pose is read from the robot body's world frame, so it is correct however
the MJCF places the robot (body pos/orientation or joint positions).
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np

from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.physics import model as robot_model
from bugjax._src.robot import ROBOTS
from envgen.mjcf import arena_to_mjcf


def _load(mjcf) -> mujoco.MjModel:
    if isinstance(mjcf, mujoco.MjModel):
        return mjcf
    try:
        if isinstance(mjcf, os.PathLike) or (isinstance(mjcf, str) and not mjcf.lstrip().startswith("<")):
            path = Path(mjcf)
            if not path.is_file():
                raise BugjaxError(f"MJCF file {str(path)!r} does not exist; pass an existing .xml file")
            return mujoco.MjModel.from_xml_path(str(path))
        return mujoco.MjModel.from_xml_string(mjcf)
    except ValueError as exc:
        if isinstance(exc, BugjaxError):
            raise
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise BugjaxError(f"MJCF does not load: {first}; fix the model file") from None


class Episode:
    """One robot episode on MuJoCo C. ``mjcf``: MJCF text, a path to it, or a compiled MjModel."""

    def __init__(self, mjcf):
        self.model = _load(mjcf)
        self.layout = robot_model.layout(self.model)
        self.substeps = robot_model.substeps(self.model)
        self.data = mujoco.MjData(self.model)
        self.reset()

    @classmethod
    def from_arena(cls, arena, robot: str = "planar") -> "Episode":
        """Episode on ``envgen.mjcf.arena_to_mjcf(arena)``: the arena's own complete MJCF, with the
        ``bugjax._src.robot.ROBOTS`` model ``robot``."""

        lookup(ROBOTS, robot, "robot")
        return cls(arena_to_mjcf(arena, robot=robot_model.robot_xml(robot)))

    def set_floor_friction(self, mu: float) -> None:
        """Sliding friction of the floor (wheeled robot; the planar robot has no floor contact)."""
        if self.layout.floor >= 0:
            self.model.geom_friction[self.layout.floor, 0] = float(mu)

    def wheels(self) -> np.ndarray:
        """(2,) left and right wheel joint angles, rad (zeros for the planar robot)."""
        if len(self.layout.wheel_qpos) == 0:
            return np.zeros(2)
        return self.data.qpos[self.layout.wheel_qpos].copy()

    def reset(self, start=None) -> None:
        """Back to rest at the model's initial pose, or at ``start`` = (x, y, yaw) in the world."""
        mujoco.mj_resetData(self.model, self.data)
        self.ticks = 0
        if start is not None:
            # Joint coordinates are relative to the body's initial frame: solve for them.
            mujoco.mj_forward(self.model, self.data)
            x0, y0, yaw0 = self.pose()
            x, y, yaw = (float(v) for v in start)
            c, s = np.cos(yaw0), np.sin(yaw0)
            q = self.layout.qpos
            self.data.qpos[q[0]] += c * (x - x0) + s * (y - y0)
            self.data.qpos[q[1]] += -s * (x - x0) + c * (y - y0)
            self.data.qpos[q[2]] += yaw - yaw0
        mujoco.mj_forward(self.model, self.data)

    def tick(self, command) -> None:
        """Advance one control tick under ``command`` = (v, omega)."""
        v, omega = (float(c) for c in command)
        if not (np.isfinite(v) and np.isfinite(omega)):
            raise BugjaxError(f"command ({v}, {omega}) is not finite; pass finite (v, omega)")
        self.data.ctrl[self.layout.actuators] = robot_model.control(v, omega, np, self.layout.kind)
        flags = self.model.opt.disableflags
        self.model.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_SENSOR  # read once, below
        try:
            mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        finally:
            self.model.opt.disableflags = flags
        mujoco.mj_forward(self.model, self.data)  # kinematics and sensors of the new state
        self.ticks += 1

    def pose(self) -> np.ndarray:
        """Ground-truth (x, y, yaw) of the robot body, yaw in [-pi, pi)."""
        b = self.layout.body
        x, y = self.data.xpos[b, :2]
        mat = self.data.xmat[b].reshape(3, 3)
        yaw = np.arctan2(mat[1, 0], mat[0, 0])
        return np.array([x, y, np.mod(yaw + np.pi, 2 * np.pi) - np.pi])

    def sense(self) -> np.ndarray:
        """(22,) distances from the body perimeter in ray order, in [0, RANGE_MAX], no hit = RANGE_MAX."""
        return robot_model.ranges(self.data.sensordata[self.layout.sensors], self.layout.ray_inset)

    def observe(self) -> tuple[np.ndarray, np.ndarray]:
        return self.pose(), self.sense()

    def run(self, commands) -> tuple[np.ndarray, np.ndarray]:
        """Run a command sequence (T, 2); (poses (T+1, 3), ranges (T+1, 22)), row t after t ticks."""
        poses, ranges = [], []
        for command in np.asarray(commands, dtype=np.float64):
            pose, rng = self.observe()
            poses.append(pose)
            ranges.append(rng)
            self.tick(command)
        pose, rng = self.observe()
        return np.array(poses + [pose]), np.array(ranges + [rng])
