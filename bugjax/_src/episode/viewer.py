"""MuJoCo's interactive viewer for one episode (needs a display).

Live on the MuJoCo C backend (the viewer shows the running simulation, paced to real time);
for MJX episodes the recorded poses are replayed into the arena's MuJoCo model.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from bugjax._src import robot
from bugjax._src.errors import BugjaxError
from bugjax._src.physics.mujoco_backend import Episode


def require_display() -> None:
    """BugjaxError unless a window can be opened (X11/Wayland on Linux; always on macOS/Windows)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise BugjaxError("--viewer needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); "
                          "run it on a desktop session, or use --video FILE.mp4 instead")


class LiveViewer:
    """``on_tick`` callback for ``bugjax._src.rollout.mujoco.run_episode`` that syncs a passive viewer."""

    def __init__(self, realtime: bool = True):
        self.handle = None
        self.realtime = realtime
        self._last = None

    def __call__(self, record, episode) -> None:
        if self.handle is None:
            self.handle = _viewer().launch_passive(episode.model, episode.data)
        if not self.handle.is_running():
            raise KeyboardInterrupt
        self.handle.sync()
        if self.realtime:
            now = time.monotonic()
            if self._last is not None:
                time.sleep(max(0.0, robot.CONTROL_DT - (now - self._last)))
            self._last = time.monotonic()

    def close(self) -> None:
        if self.handle is not None:
            self.handle.close()


def _viewer():
    """MuJoCo's interactive viewer (GLFW), imported only when a viewer opens."""
    import mujoco.viewer

    return mujoco.viewer


def replay(arena, records) -> None:
    """Replay recorded poses in the viewer at real time."""

    episode = Episode.from_arena(arena)
    poses = np.asarray(records.pose)[~np.asarray(records.done)]
    with _viewer().launch_passive(episode.model, episode.data) as handle:
        for pose in poses:
            if not handle.is_running():
                break
            episode.reset(start=pose)
            handle.sync()
            time.sleep(robot.CONTROL_DT)
