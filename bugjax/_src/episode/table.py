"""The per-tick trajectory table (``trajectory.csv``): one row per control tick run.

Columns: tick, time (s), x, y, yaw (ground truth), est_x, est_y (odometry estimate), distance
(measured distance to target), mode, wf_mode (names), side (s_WF), event (reason of this tick's
mode change, empty if none), v, omega (command sent), hit_x, hit_y (current hit point), n_hits
(stored hit points), r00..r21 (ranges in ``bugjax._src.robot.RAY_ANGLES`` order).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from bugjax._src import robot
from bugjax._src.control import state as S


def frame(records, events=S.EVENTS) -> pd.DataFrame:
    """DataFrame of a ``TickRecord`` with numpy (T, ...) leaves; ``events`` names the event codes
    (the run's ``Registry.events``)."""
    r = records
    event = np.asarray(r.event)
    data = {
        "tick": np.asarray(r.tick),
        "time": np.asarray(r.tick) * robot.CONTROL_DT,
        "x": r.pose[:, 0], "y": r.pose[:, 1], "yaw": r.pose[:, 2],
        "est_x": r.est_xy[:, 0], "est_y": r.est_xy[:, 1],
        "distance": np.asarray(r.distance),
        "mode": [S.MODE_NAMES[m] for m in np.asarray(r.mode)],
        "wf_mode": [S.WF_NAMES[m] for m in np.asarray(r.wf_mode)],
        "side": np.asarray(r.side),
        "event": [events[e] if e else "" for e in event],
        "v": r.command[:, 0], "omega": r.command[:, 1],
        "hit_x": r.hit_xy[:, 0], "hit_y": r.hit_xy[:, 1],
        "n_hits": np.asarray(r.n_hits),
    }
    for i in range(r.ranges.shape[1]):
        data[f"r{i:02d}"] = r.ranges[:, i]
    return pd.DataFrame(data)


def write_csv(records, path, events=S.EVENTS) -> None:
    frame(records, events).to_csv(path, index=False, float_format="%.6g")
