"""Episode runners: batched MJX (``make_rollout``) and single-episode MuJoCo C (``run_episode``).

Both drive the same jitted per-tick function (``bugjax._src.rollout.core.advance``: odometry and
distance noise, the controller step, the metrics), so an episode means the same on either
backend. See ``bugjax._src.rollout.mjx`` for the batched API the sweep builds on.
"""

from bugjax._src.rollout.core import EpisodeState, TickRecord, advance, begin
from bugjax._src.rollout.mjx import (
    Arenas,
    RolloutResult,
    broadcast_noise,
    make_rollout,
    prepare,
)
from bugjax._src.rollout.mujoco import EpisodeResult, run_episode

__all__ = [
    "Arenas",
    "EpisodeResult",
    "EpisodeState",
    "RolloutResult",
    "TickRecord",
    "advance",
    "begin",
    "broadcast_noise",
    "make_rollout",
    "prepare",
    "run_episode",
]
