"""MP4 video of an episode rendered by MuJoCo's offscreen renderer, replaying the recorded poses.

Rendering needs an OpenGL backend without a window: set ``MUJOCO_GL=egl`` (GPU or Mesa EGL) or
``MUJOCO_GL=osmesa`` (software; Debian/Ubuntu: ``apt-get install libosmesa6``). MuJoCo reads the
variable when it is first imported; ``bugjax episode --video`` sets ``egl`` when it is unset. Encoding uses imageio with the ffmpeg bundled by
``imageio-ffmpeg`` (H.264). The camera looks straight down on the arena; the target's 1 m circle
and the path so far are drawn into the scene.
"""

from __future__ import annotations

import os
import warnings

import mujoco
import numpy as np

from bugjax._src import metrics
from bugjax._src.errors import BugjaxError
from bugjax._src.physics.mujoco_backend import Episode

TRAIL_POINTS = 100  # most path markers drawn per frame (software GL renders each one)


def _renderer(model, height: int, width: int):
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # noqa: BLE001 - any GL failure is the same user problem
        gl = os.environ.get("MUJOCO_GL", "unset")
        raise BugjaxError(
            f"cannot render offscreen with MUJOCO_GL={gl} ({type(exc).__name__}); set it before "
            "Python starts: "
            "use MUJOCO_GL=egl with a GPU or Mesa EGL, or install OSMesa (apt-get install "
            "libosmesa6) and set MUJOCO_GL=osmesa"
        ) from None


def _marker(scene, kind, size, pos, rgba) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(scene.geoms[scene.ngeom], kind, np.asarray(size, np.float64),
                        np.asarray(pos, np.float64), np.eye(3).ravel(), np.asarray(rgba, np.float32))
    scene.ngeom += 1


def write_video(arena, records, path, speed: int = 4, fps: int = 10, size: int = 480) -> int:
    """Render the recorded poses into ``path`` (MP4) at ``speed`` x real time (every ``speed``-th
    tick, ``fps`` frames per second of video); returns the number of frames written."""
    import imageio

    episode = Episode.from_arena(arena)
    renderer = _renderer(episode.model, size, size)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    xmin, xmax, ymin, ymax = arena.extent
    camera.lookat[:] = [(xmin + xmax) / 2, (ymin + ymax) / 2, 0.0]
    camera.distance = 1.25 * max(xmax - xmin, ymax - ymin)
    camera.elevation = -90.0
    camera.azimuth = 90.0
    live = ~np.asarray(records.done)
    poses = np.asarray(records.pose)[live]
    tx, ty = arena.target
    frames = 0
    writer = imageio.get_writer(str(path), format="FFMPEG", fps=fps, codec="libx264",
                                quality=7, macro_block_size=16)
    # ffmpeg runs as a subprocess (a fork, which JAX warns about; it only execs ffmpeg).
    quiet = warnings.catch_warnings()
    quiet.__enter__()
    warnings.filterwarnings("ignore", message="os.fork")
    try:
        for i in range(0, len(poses), max(1, round(int(speed) * 10 / fps))):
            episode.reset(start=poses[i])
            renderer.update_scene(episode.data, camera)
            scene = renderer.scene
            _marker(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, [metrics.SUCCESS_RADIUS, 0.002, 0],
                    [tx, ty, 0.005], [1, 0.2, 0.2, 0.35])
            trail = poses[: i + 1: max(1, (i + 1) // TRAIL_POINTS)]
            for x, y, _ in trail:
                _marker(scene, mujoco.mjtGeom.mjGEOM_SPHERE, [0.03, 0, 0], [x, y, 0.02], [0.1, 0.4, 1, 1])
            writer.append_data(renderer.render())
            frames += 1
    finally:
        writer.close()
        renderer.close()
        quiet.__exit__(None, None, None)
    return frames
