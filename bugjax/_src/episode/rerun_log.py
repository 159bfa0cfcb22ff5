"""A Rerun recording (``.rrd``) of one episode, to scrub through in the Rerun viewer.

    write_recording("ep.rrd", arena, outcome, settings)    # then: rerun ep.rrd

Static entities: the arena (``world/arena/walls`` axis-aligned boxes, ``obstacles`` turned
boxes and ``pillars`` as closed line strips), ``world/start``, ``world/goal`` and its 1 m
success circle ``world/goal/circle``, the whole true path ``world/path/true`` (one strip per
stretch of one mode, its class id the mode's code, which the annotation context on ``world``
names and colours) and the estimated path ``world/path/estimate``, and the summary with its
settings (``episode/summary``, JSON). On the timelines ``tick`` (control ticks) and ``time``
(seconds) each tick logs the true pose ``world/robot`` (its mode as class and label) and its
heading ``world/robot/heading``, the odometry estimate ``world/estimate``, the 22 rays
``world/robot/rays`` (segments from the body's rim at their measured length), the mode as a
scalar ``plots/mode`` (its code in ``MODE_NAMES``) and the measured distance to the target
``plots/distance``; each transition of the transition log is a ``TextLog`` on
``events``, and the hit, leave and reversal points so far are ``world/events/<kind>`` at the
ticks they happened. The Rerun SDK (extra ``bugjax[rerun]``) is imported here only.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from matplotlib import colormaps

from bugjax._src import metrics, robot
from bugjax._src.control import state as S
from bugjax._src.episode import plot, transitions
from bugjax._src.episode.run import summary_document
from bugjax._src.errors import BugjaxError

INSTALL = "pip install 'bugjax[rerun]'"
SUFFIX = ".rrd"
EVENT_POINTS = {"hits": (plot.HITS, (214, 39, 40)), "leaves": (plot.LEAVES, (44, 160, 44)),
                "reversals": (plot.REVERSALS, (148, 103, 189))}
ESTIMATE_COLOR = (227, 119, 194)  # pink: unlike every mode's colour
HEADING_LENGTH = 0.25  # m, the heading arrow drawn on the robot
CIRCLE_POINTS = 64


def rerun_module():
    """The Rerun SDK, or a BugjaxError telling how to install it (the SDK's one import)."""
    try:
        import rerun
    except ImportError:
        raise BugjaxError(f"a Rerun recording needs the Rerun SDK (rerun-sdk), which is not installed: "
                          f"{INSTALL}") from None
    if not hasattr(rerun, "RecordingStream"):  # PyPI's `rerun` is another project (a file watcher)
        raise BugjaxError(f"the installed module 'rerun' ({rerun.__file__}) is not the Rerun SDK: "
                          f"pip uninstall rerun, then {INSTALL}")
    return rerun


def check_target(path, force: bool = False) -> Path:
    """``path`` as a Path, or a BugjaxError if it is not a new ``.rrd`` file that can be written
    (an existing file is refused unless ``force``)."""
    path = Path(path)
    if path.suffix != SUFFIX:
        raise BugjaxError(f"Rerun recording {path} must end in {SUFFIX}")
    if path.is_dir():
        raise BugjaxError(f"Rerun recording {path} is a folder; give a file name ending in {SUFFIX}")
    if path.exists() and not force:
        raise BugjaxError(f"Rerun recording {path} already exists; choose another path or pass --force")
    parent = next((p for p in (path.parent, *path.parent.parents) if p.exists()), Path("."))
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise BugjaxError(f"cannot write the Rerun recording {path}: {parent} is not a writable folder")
    return path


def mode_colors() -> np.ndarray:
    """(modes, 3) uint8 colour of each mode code (matplotlib's tab10)."""
    return (np.asarray(colormaps["tab10"].colors)[: len(S.MODE_NAMES), :3] * 255).round().astype(np.uint8)


def _circle(center, radius: float) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, CIRCLE_POINTS + 1)
    return np.stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)], axis=1)


def _turned_box(cx, cy, hx, hy, yaw) -> np.ndarray:
    """The closed outline of a box of half sizes (hx, hy) turned by ``yaw`` about its centre."""
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    c, s = np.cos(yaw), np.sin(yaw)
    return corners @ np.array([[c, s], [-s, c]]) + [cx, cy]


def mode_stretches(xy: np.ndarray, modes: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """The path split where the mode changes (each stretch starts at the last point of the one
    before, so the drawn path has no gaps), and the mode of each stretch."""
    cuts = np.flatnonzero(np.diff(modes)) + 1
    starts = np.concatenate([[0], cuts])
    ends = np.concatenate([cuts, [len(modes)]])
    return [xy[max(a - 1, 0): b] for a, b in zip(starts, ends)], modes[starts]


def ray_segments(pose: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """(T, 22, 2, 2) segments of the rays: from the body's rim outwards, ``ranges`` long."""
    angle = pose[:, 2:3] + robot.RAY_ANGLES[None, :]
    direction = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    rim = pose[:, None, :2] + robot.BODY_RADIUS * direction
    return np.stack([rim, rim + ranges[..., None] * direction], axis=2)


def blueprint(rr):
    """The default layout: the arena (y up) beside the mode and distance plots, the transition
    log and the summary."""
    rrb = rr.blueprint
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial2DView(origin="/", contents="/world/**", name="arena"),
        rrb.Vertical(rrb.TimeSeriesView(origin="/plots/mode", name="mode"),
                     rrb.TimeSeriesView(origin="/plots/distance", name="distance to target (m)"),
                     rrb.TextLogView(origin="/events", name="transitions"),
                     rrb.TextDocumentView(origin="/episode", name="summary")),
        column_shares=[3, 2]))


def _log_arena(rec, rr, arena) -> None:
    gray = (80, 80, 80)
    # 2-D views draw y down (image rows); the world's y is up, so the view mirrors the world.
    rec.log("world", rr.Transform3D(mat3x3=np.diag([1.0, -1.0, 1.0])), static=True, strict=True)
    # the modes as classes: the path and the robot carry a mode's code, the viewer its name and colour
    rec.log("world", rr.AnnotationContext([rr.ClassDescription(info=(code, name, tuple(map(int, color))))
                                           for code, (name, color) in enumerate(zip(S.MODE_NAMES, mode_colors()))]),
            static=True, strict=True)
    walls = np.asarray(arena.walls, np.float64).reshape(-1, 4)
    rec.log("world/arena/walls", rr.Boxes2D(centers=walls[:, :2], half_sizes=walls[:, 2:],
                                            colors=gray), static=True, strict=True)
    obstacles = np.asarray(arena.obstacles, np.float64).reshape(-1, 5)
    if len(obstacles):
        rec.log("world/arena/obstacles", rr.LineStrips2D([_turned_box(*b) for b in obstacles], colors=gray),
                static=True, strict=True)
    pillars = np.asarray(arena.pillars, np.float64).reshape(-1, 3)
    if len(pillars):
        rec.log("world/arena/pillars", rr.LineStrips2D([_circle(p[:2], p[2]) for p in pillars], colors=gray),
                static=True, strict=True)
    rec.log("world/start", rr.Points2D([arena.start], labels="S", colors=(44, 160, 44), radii=0.08),
            static=True, strict=True)
    rec.log("world/goal", rr.Points2D([arena.target], labels="T", colors=(214, 39, 40), radii=0.08),
            static=True, strict=True)
    rec.log("world/goal/circle", rr.LineStrips2D([_circle(arena.target, metrics.SUCCESS_RADIUS)],
                                                 colors=(214, 39, 40)), static=True, strict=True)


def _log_ticks(rec, rr, records, events) -> None:
    live = ~np.asarray(records.done)
    ticks = np.asarray(records.tick)[live].astype(np.int64)
    pose = np.asarray(records.pose, np.float64)[live]
    est = np.asarray(records.est_xy, np.float64)[live]
    modes = np.asarray(records.mode)[live]
    labels = [transitions.label(int(m), int(w)) for m, w in zip(modes, np.asarray(records.wf_mode)[live])]
    n = len(ticks)
    index = [rr.TimeColumn("tick", sequence=ticks), rr.TimeColumn("time", duration=ticks * robot.CONTROL_DT)]

    strips, stretch_modes = mode_stretches(pose[:, :2], modes)
    rec.log("world/path/true", rr.LineStrips2D(strips, class_ids=stretch_modes), static=True, strict=True)
    rec.log("world/path/estimate", rr.LineStrips2D([est], colors=ESTIMATE_COLOR), static=True, strict=True)

    rec.send_columns("world/robot", index, rr.Points2D.columns(positions=pose[:, :2], class_ids=modes, labels=labels,
                                                               radii=np.full(n, robot.BODY_RADIUS)), strict=True)
    heading = HEADING_LENGTH * np.stack([np.cos(pose[:, 2]), np.sin(pose[:, 2])], axis=1)
    rec.send_columns("world/robot/heading", index, rr.Arrows2D.columns(origins=pose[:, :2], vectors=heading),
                     strict=True)
    rec.send_columns("world/estimate", index,
                     rr.Points2D.columns(positions=est, colors=np.tile(ESTIMATE_COLOR, (n, 1))), strict=True)
    rays = ray_segments(pose, np.asarray(records.ranges, np.float64)[live])
    rec.send_columns("world/robot/rays", index,
                     rr.LineStrips2D.columns(strips=rays.reshape(-1, 2, 2)).partition(np.full(n, robot.N_RAYS)),
                     strict=True)
    rec.send_columns("plots/mode", index, rr.Scalars.columns(scalars=modes.astype(np.float64)), strict=True)
    rec.send_columns("plots/distance", index,
                     rr.Scalars.columns(scalars=np.asarray(records.distance, np.float64)[live]), strict=True)

    items = transitions.transitions(records, events)
    if items:
        at = np.array([t.tick for t in items], np.int64)
        rec.send_columns("events", [rr.TimeColumn("tick", sequence=at),
                                    rr.TimeColumn("time", duration=at * robot.CONTROL_DT)],
                         rr.TextLog.columns(text=[f"{t.from_mode} -> {t.to_mode}: {t.reason}" for t in items],
                                            level=["INFO"] * len(items)), strict=True)
    codes = np.asarray(records.event)[live]
    for kind, (kinds, color) in EVENT_POINTS.items():
        rows = np.flatnonzero(np.isin(codes, kinds))
        for k, row in enumerate(rows):  # every event tick logs the points so far, so they stay shown
            rec.set_time("tick", sequence=int(ticks[row]))
            rec.set_time("time", duration=float(ticks[row] * robot.CONTROL_DT))
            rec.log(f"world/events/{kind}", rr.Points2D(pose[rows[: k + 1], :2], colors=color, radii=0.06),
                    strict=True)


def write_recording(path, arena, outcome, settings: dict, force: bool = False) -> Path:
    """Write the Rerun recording of ``outcome`` (``bugjax._src.episode.run.Outcome``) in
    ``arena`` to ``path`` (``.rrd``; written to a temporary file and renamed into place)."""
    path = check_target(path, force)
    rr = rerun_module()
    name = f"{outcome.algorithm} arena {arena.seed} episode {settings.get('episode_seed', 0)}"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}"
    rec = rr.RecordingStream("bugjax", recording_id=name.replace(" ", "-"))
    try:
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        rec.save(tmp, default_blueprint=blueprint(rr))
        rec.send_recording_name(name)
        doc = summary_document(arena, outcome, settings)
        rec.log("episode/summary", rr.TextDocument(f"```json\n{json.dumps(doc, indent=2)}\n```",
                                                        media_type="text/markdown"), static=True, strict=True)
        _log_arena(rec, rr, arena)
        _log_ticks(rec, rr, outcome.records, outcome.events)
        rec.flush()
        rec.disconnect()
        if not tmp.is_file():
            raise BugjaxError(f"cannot write the Rerun recording {path}: the SDK wrote no file")
        os.replace(tmp, path)
    except OSError as exc:
        raise BugjaxError(f"cannot write the Rerun recording {path}: {exc.strerror or exc}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path
