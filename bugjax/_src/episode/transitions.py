"""The readable transition log: every change of (mode, wall-following sub-mode) with its reason.

A mode label is ``mode`` or, while wall following, ``wall_following/<sub-mode>``; the reason is
the controller's event of that tick (``bugjax._src.control.state.EVENTS``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from bugjax._src import robot
from bugjax._src.control import state as S


@dataclasses.dataclass(frozen=True)
class Transition:
    tick: int
    from_mode: str
    to_mode: str
    reason: str


def label(mode: int, wf_mode: int) -> str:
    name = S.MODE_NAMES[mode]
    return f"{name}/{S.WF_NAMES[wf_mode]}" if mode == S.WALL_FOLLOWING else name


def transitions(records, events_names=S.EVENTS) -> list[Transition]:
    """Transitions in tick order (at tick 0 only a change with a reason: the initial mode is the
    algorithm's, rotate_to_target or, for wf, forward); ``events_names`` names the event codes
    (the run's ``Registry.events``)."""
    modes = np.asarray(records.mode)
    wf = np.asarray(records.wf_mode)
    events = np.asarray(records.event)
    ticks = np.asarray(records.tick)
    done = np.asarray(records.done)
    prev = None
    out = []
    for i in range(len(modes)):
        if done[i]:
            break
        now = label(int(modes[i]), int(wf[i]))
        if (prev is not None and now != prev) or events[i]:
            before = prev if prev is not None else label(S.ROTATE_TO_TARGET, S.WF_ALIGN)
            out.append(Transition(int(ticks[i]), before, now, events_names[int(events[i])]))
        prev = now
    return out


def format_log(items: list[Transition], summary: dict | None = None) -> str:
    """Fixed-width text: ``tick  time  from -> to  reason``, then the outcome line."""
    lines = [f"{'tick':>6} {'time_s':>8}  {'from':<44} {'to':<44} reason"]
    for t in items:
        lines.append(f"{t.tick:>6} {t.tick * robot.CONTROL_DT:>8.1f}  {t.from_mode:<44} {t.to_mode:<44} {t.reason}")
    if summary is not None:
        seconds = summary['ticks'] * robot.CONTROL_DT
        outcome = (f"target reached at {summary['time_to_goal']:.1f} s" if summary["success"]
                   else f"stopped at {seconds:.1f} s, target not reached" if summary.get("stopped")
                   else f"target not reached in {seconds:.1f} s")
        lines.append(f"# {outcome}; path {summary['path_length']:.2f} m, hits {summary['hit_count']}")
    return "\n".join(lines) + "\n"
