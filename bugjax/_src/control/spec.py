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

Parameters of the algorithm's own: ``params`` is a tuple of ``Param(name, default, lo, hi, doc)``
(``integer=True`` for whole numbers). Their values ride in ``ControlParams.algo`` (algorithm name ->
param name -> float32 scalar, or (B,) in a batch), the declared defaults unless a sweep sets them
(TOML ``[control.<algorithm>]``, a list sweeps it; CLI ``--set <algorithm>.<param>=V``), so they
can vary per episode like the noise. A hook reads its own with ``SPEC.param(p, "radius")``
(the declared default where ``p`` carries none, e.g. a hook called outside a run).

File settings: ``files`` names settings whose value is a file (e.g. ``policy``'s
``checkpoint``), each required in a sweep of the algorithm (TOML ``[control.<algorithm>]
name = "path"``, CLI ``--set <algorithm>.<name>=path``); ``load({name: path}) -> {key: array}``
reads them into arrays that ride in ``ControlParams.algo[<algorithm>]`` beside its parameters
(broadcast to (B, ...) in a batch), so their content reaches the compiled program as arguments.
The config hash covers each file by its content. ``check_arenas({name: path}, seeds)`` refuses,
with a BugjaxError, generated arenas the files say the algorithm must not be scored on (the
policy: the seeds it was trained on).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import jax
import jax.numpy as jnp

from bugjax._src.control import state as S
from bugjax._src.control.obs import Features
from bugjax._src.errors import BugjaxError, lookup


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


def _no_files(files):
    return {}


def _any_arenas(files, seeds):
    return None


def _no_extra(start, target):
    return {}


def _same_extra(p, st, obs, f):
    return None  # replaced by the algorithm's current extra state


@dataclasses.dataclass(frozen=True)
class Param:
    """A tunable of one algorithm: its default and its bounds (inclusive), and what it means."""

    name: str
    default: float
    lo: float
    hi: float
    doc: str = ""
    integer: bool = False

    def check(self, value, where: str) -> float:
        """``value`` as a float if it is a number within the bounds (a whole one if ``integer``),
        else a one-line BugjaxError naming ``where`` (``algorithm.param``) and the bounds."""
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        ok = ok and self.lo <= value <= self.hi and (not self.integer or float(value).is_integer())
        if not ok:
            kind = "an integer" if self.integer else "a number"
            raise BugjaxError(f"{where} must be {kind} in [{self.lo:g}, {self.hi:g}] ({self.doc or 'no doc'}), "
                              f"got {value!r}")
        return float(value)


def check_params(spec, where: str) -> None:
    """BugjaxError unless ``spec.params`` is a tuple of ``Param`` with distinct identifier names and
    each default within its bounds."""
    if not isinstance(spec.params, tuple) or not all(isinstance(q, Param) for q in spec.params):
        raise BugjaxError(f"{where}: params must be a tuple of bugjax._src.control.spec.Param, got {spec.params!r}")
    names = [q.name for q in spec.params]
    for q in spec.params:
        if not isinstance(q.name, str) or not q.name.isidentifier() or names.count(q.name) > 1:
            raise BugjaxError(f"{where}: param names must be distinct identifiers, got {q.name!r}")
        if not (isinstance(q.lo, (int, float)) and isinstance(q.hi, (int, float)) and q.lo <= q.hi):
            raise BugjaxError(f"{where}: param {q.name} needs bounds lo <= hi, got [{q.lo!r}, {q.hi!r}]")
        q.check(q.default, f"{where}: param {q.name}'s default")


def algo_params(specs, values: dict | None = None) -> dict:
    """``ControlParams.algo`` for ``specs``: each declared parameter at its default, or at
    ``values[(algorithm, param)]`` (validated against its bounds), as float32 scalars."""
    values = dict(values or {})
    by_name = {s.name: s for s in specs}
    for (alg, name), v in values.items():
        declared = {q.name: q for q in lookup(by_name, alg, "algorithm").params}
        lookup(declared, name, f"parameter of algorithm {alg}").check(v, f"{alg}.{name}")
    return {s.name: {q.name: jnp.float32(values.get((s.name, q.name), q.default)) for q in s.params}
            for s in specs if s.params}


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
    params: tuple = ()  # Param, ...: the algorithm's own tunables (module docstring)
    files: tuple = ()  # names of the algorithm's file settings (module docstring)
    load: Callable = _no_files
    check_arenas: Callable = _any_arenas

    def param(self, p, name: str):
        """This algorithm's parameter ``name`` as ``p`` (ControlParams) carries it, or its
        declared default (float32) when ``p`` has none for it."""
        values = p.algo.get(self.name, {})
        if name in values:
            return values[name]
        declared = {q.name: q for q in self.params}
        if name not in declared:
            lookup(declared, name, f"parameter of algorithm {self.name}")
        return jnp.float32(declared[name].default)

    def defaults(self) -> dict:
        """``{param name: default}`` of the declared parameters."""
        return {q.name: float(q.default) for q in self.params}

    @property
    def display(self) -> str:
        return self.label or self.name
