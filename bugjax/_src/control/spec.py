"""What an algorithm declares: ``AlgorithmSpec``, its name and its rules as pure functions.

The shared state machine (``bugjax._src.control.machine``) runs every algorithm: FORWARD, wall
following, the turn toward the target and the reversal turn. An algorithm plugs its rules into
it; each rule is a pure JAX function of one episode's values, and the registry
(``bugjax._src.control.algorithms``) dispatches them by ``state.algorithm`` with ``lax.switch``, so
one compiled program runs any mix side by side. The hooks (``p`` a ``ControlParams``, ``st`` the
``ControlState``, ``obs`` the ``Obs``, ``f`` the ``Features``, ``ctx`` a ``LeaveContext``):

- ``leave(p, st, obs, ctx) -> bool``  leave the wall now (the algorithm's leave rule)
- ``hit(p, f) -> bool``                a wall ahead ends FORWARD (and the turn, see ``watch_turn``)
- ``follow_boundary(p, st, obs, f) -> bool``  FORWARD ends in wall following, as a hit, also when
                                       this holds: a rule of the algorithm's state and readings
                                       rather than a wall ahead (TangentBug: its heuristic
                                       distance stops decreasing); never by default
- ``memory``                           the hit-point memory is used: reversal at a stored point
- ``hit_side(p, st, obs, known) -> side``  wall-following direction taken at a hit (the
                                       local-direction rule; ``known``: H is a stored hit point)
- ``watch_turn(p) -> bool``            a wall seen while turning to the target resumes wall
                                       following, and a free leave toward the wall side goes
                                       around the corner (``leave_arc``)
- ``leave_arc(p) -> (straight, radius)``  that corner manoeuvre
- ``skip_first_turn(p) -> bool``       drive off at once instead of turning to the target first
- ``motion_to_goal(p, st, obs) -> (v, omega)``  the FORWARD command
- ``extra``, ``init_extra``, ``track``  state of the algorithm's own: ``extra`` maps field
                                       names to (shape, dtype); ``init_extra(start, target)``
                                       gives their values at t = 0 and ``track(p, st, obs, f)``
                                       the values after this tick (in ``st.extra[name]``)
- ``events``                           the algorithm's own event names; ``leave_event`` is a
                                       built-in code (``bugjax._src.control.state``) or one of them
- ``reversal_wins``, ``facing_wins``   the order of Alg1's and Alg2's tests (study code)

Optional hooks for rules the six do not have (their defaults leave the six unchanged):

- ``recognise(p, st, obs, known, fp) -> (known, fp)``  filter the hit-point recognition: ``known``
                                       the memory's match (after the FN draw), ``fp`` this tick's
                                       false-positive draw (False at a hit); e.g. cross-check
                                       them against other memories
- ``turn_back(p, st, obs, ctx) -> bool``  reverse the wall-following direction now (the reversal
                                       turn of ``ROTATE_180``), whatever the memory says; its
                                       event is ``turn_back_event``
- ``stop(p, st, obs, f) -> bool``      give up: the episode ends in mode ``STOPPED`` with the
                                       event ``stop_event`` (e.g. the target is unreachable);
                                       tested every tick on the state after this tick's mode
                                       change (``st.extra`` still the previous tick's)
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp

from bugjax._src.control import state as S
from bugjax._src.control.obs import Features


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class LeaveContext:
    """What every leave rule may read, computed once per tick (all () arrays).

    f          Features   this tick's range features on the current side
    e          float32    signed distance from the M-line
    closer     bool       measured distance below d(H, T)
    away_h     bool       outside the ``leave_min_dist`` box around H
    away_l     bool       outside the ``releave_dist`` box around the last leave (ours only)
    free       bool       the way toward the target is free (wall-side front ray lost the wall,
                          ``free_box`` off H, and the guards of ``leave_guard``)
    """

    f: Features
    e: jax.Array
    closer: jax.Array
    away_h: jax.Array
    away_l: jax.Array
    free: jax.Array


def study_hit(p, f):
    """The study's hit test: its wall distance (or ours, the nearest front reading) is below
    ``d_ref + hit_margin``."""
    return jnp.where(p.hit_model == 1, f.front_min, f.wall_dist) < p.d_ref + p.hit_margin


def keep_side(p, st, obs, known):
    """Keep the direction, reversed at a stored hit point (Alg1/Alg2, study code)."""
    return jnp.where(known, -st.side, st.side)


def never(*_):
    return jnp.asarray(False)


def always(*_):
    return jnp.asarray(True)


def no_arc(p):
    return jnp.zeros_like(p.leave_straight_com), jnp.full_like(p.leave_radius_com, p.d_ref)


def drive_straight(p, st, obs):
    return jnp.asarray(p.c_v, jnp.float32), jnp.float32(0.0)


def same_recognition(p, st, obs, known, fp):
    return known, fp


def _no_extra(start, target):
    return {}


def _same_extra(p, st, obs, f):
    return None  # replaced by the algorithm's current extra state


@dataclasses.dataclass(frozen=True, eq=False)
class AlgorithmSpec:
    """One bug algorithm: its names and its rules (see the module docstring for each hook).

    Compared and hashed by identity, so a spec can key a compiled program."""

    name: str
    leave: Callable
    label: str = ""
    color: str = "#000000"
    hit: Callable = study_hit
    follow_boundary: Callable = never
    memory: bool = False
    hit_side: Callable = keep_side
    watch_turn: Callable = always
    leave_arc: Callable = no_arc
    leave_event: int | str = S.EV_LEAVE_FREE
    skip_first_turn: Callable = never
    motion_to_goal: Callable = drive_straight
    reversal_wins: bool = False
    facing_wins: bool = False
    extra: dict = dataclasses.field(default_factory=dict)
    init_extra: Callable = _no_extra
    track: Callable = _same_extra
    events: tuple = ()
    description: str = ""
    recognise: Callable = same_recognition
    turn_back: Callable = never
    turn_back_event: int | str = S.EV_REVERSE_KNOWN
    stop: Callable = never
    stop_event: int | str = S.EV_NONE

    @property
    def display(self) -> str:
        return self.label or self.name
