"""The algorithm registry: the built-in specs in id order, the dispatch built from them, and the
fresh controller state of an episode (which holds each dispatched algorithm's extra state).

A ``Registry`` is the tuple of ``AlgorithmSpec`` a run knows, and the ids its compiled program
dispatches to (``Registry.only``); an episode's algorithm is its position (``state.algorithm``).
``BUILTIN`` holds the study's six (ids 0-5, pinned), then the survey's Bug1, DistBug, Rev1, Rev2,
the paper's proposal (fused loop detection), TangentBug, I-Bug and the learned ``policy``; a run with user algorithms
(``bugjax._src.control.user``) uses ``BUILTIN.extended(...)``, ids after the built-ins. Report
names, colours, CLI choices and figure panels all read ``BUILTIN``. The algorithm modules never
import this one.
"""


from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.control import state as S
from bugjax._src.control.algorithms import (
    alg1,
    alg2,
    bug1,
    bug2,
    com,
    com1,
    distbug,
    fused,
    ibug,
    policy,
    rev1,
    rev2,
    tangentbug,
    wf,
)
from bugjax._src.control.spec import AlgorithmSpec, check_params
from bugjax._src.errors import BugjaxError, lookup

_SPECS = (
    wf.SPEC,
    com.SPEC,
    com1.SPEC,
    bug2.SPEC,
    alg1.SPEC,
    alg2.SPEC,
    bug1.SPEC,
    distbug.SPEC,
    rev1.SPEC,
    rev2.SPEC,
    fused.SPEC,
    tangentbug.SPEC,
    ibug.SPEC,
    policy.SPEC,
)

_HOOKS = ("leave", "hit", "follow_boundary", "hit_side", "watch_turn", "leave_arc", "skip_first_turn", "motion_to_goal",
          "recognise", "turn_back", "stop")
_FLAGS = ("memory", "reversal_wins", "facing_wins")
# The declared output of every hook: a (shape, dtype) leaf, or a tuple of them for the hooks that
# return several values (``bugjax._src.control.contract`` checks user specs against it before a
# compile; ``Registry.call`` casts each result leaf to its dtype).
_B, _I, _F = ((), jnp.bool_), ((), jnp.int32), ((), jnp.float32)
HOOK_OUTPUTS = {"leave": _B, "hit": _B, "watch_turn": _B, "skip_first_turn": _B, "follow_boundary": _B,
                "hit_side": _I, "leave_arc": (_F, _F), "motion_to_goal": (_F, _F),
                "recognise": (_B, _B), "turn_back": _B, "stop": _B}
_HOOK_DTYPES = {h: (out[0][1] if isinstance(out[1], tuple) else out[1]) for h, out in HOOK_OUTPUTS.items()}
_EVENT_FIELDS = ("leave_event", "turn_back_event", "stop_event")


def _check(spec, where: str) -> AlgorithmSpec:
    """``spec`` if it is a well-formed AlgorithmSpec, else a one-line BugjaxError naming ``where``."""
    if not isinstance(spec, AlgorithmSpec):
        raise BugjaxError(f"{where}: is a {type(spec).__name__}, not a bugjax._src.control.spec.AlgorithmSpec")
    if not isinstance(spec.name, str) or not spec.name.isidentifier():
        raise BugjaxError(f"{where}: name must be an identifier string, got {spec.name!r}")
    for h in (*_HOOKS, "init_extra", "track"):
        if not callable(getattr(spec, h)):
            raise BugjaxError(f"{where}: {h} must be a function, got {type(getattr(spec, h)).__name__}")
    for flag in _FLAGS:
        if not isinstance(getattr(spec, flag), bool):
            raise BugjaxError(f"{where}: {flag} must be True or False, got {getattr(spec, flag)!r}")
    if not isinstance(spec.events, tuple) or not all(isinstance(e, str) for e in spec.events):
        raise BugjaxError(f"{where}: events must be a tuple of strings, got {spec.events!r}")
    for field in _EVENT_FIELDS:
        ev = getattr(spec, field)
        if not ((isinstance(ev, int) and 0 <= ev < len(S.EVENTS)) or (isinstance(ev, str) and ev in spec.events)):
            raise BugjaxError(f"{where}: {field} must be a code of bugjax._src.control.state.EVENTS or one of "
                              f"its events {list(spec.events)}, got {ev!r}")
    if not isinstance(spec.extra, dict):
        raise BugjaxError(f"{where}: extra must be a dict of field -> (shape, dtype), got {spec.extra!r}")
    for k, v in spec.extra.items():
        ok = isinstance(k, str) and isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], tuple)
        if not ok:
            raise BugjaxError(f"{where}: extra[{k!r}] must be (shape tuple, dtype), got {v!r}")
    check_params(spec, where)
    if not (isinstance(spec.files, tuple) and all(isinstance(f, str) and f.isidentifier() for f in spec.files)):
        raise BugjaxError(f"{where}: files must be a tuple of identifier strings, got {spec.files!r}")
    if set(spec.files) & {q.name for q in spec.params}:
        raise BugjaxError(f"{where}: a file setting has a param's name: {sorted(set(spec.files))}")
    for hook in ("load", "check_arenas"):
        if not callable(getattr(spec, hook)):
            raise BugjaxError(f"{where}: {hook} must be a function, got {type(getattr(spec, hook)).__name__}")
    return spec


@dataclasses.dataclass(frozen=True)
class Registry:
    """The algorithms a run knows, in id order, and the ids its compiled program dispatches to
    (``active``, ascending; None: all). Hashable: a static argument.

    Ids, names and event codes are always those of ``specs``; ``only`` narrows what is compiled.
    Under ``vmap`` a ``lax.switch`` evaluates every branch for every episode, so a program that
    dispatches only to its sweep's algorithms compiles faster and runs each tick for less.
    """

    specs: tuple
    active: tuple | None = None

    def __post_init__(self):
        names = [s.name for s in self.specs]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise BugjaxError(f"algorithm name {dup[0]!r} is used twice; give the spec another name")
        if self.active is not None and (not self.active or list(self.active) != sorted(set(self.active))
                                        or not all(0 <= i < len(self.specs) for i in self.active)):
            raise ValueError(f"active ids must be distinct ascending ids of the registry, got {self.active!r}")

    def only(self, algorithms) -> Registry:
        """This registry dispatching only to ``algorithms`` (names or ids; unknown names raise
        BugjaxError with the closest match)."""
        ids = sorted({int(a) if isinstance(a, (int, np.integer)) else self.id(a) for a in algorithms})
        self.check_ids(np.asarray(ids, np.int32))
        return dataclasses.replace(self, active=None if ids == list(range(len(self.specs))) else tuple(ids))

    @property
    def dispatched(self) -> tuple[int, ...]:
        """The ids the compiled program dispatches to."""
        return tuple(range(len(self.specs))) if self.active is None else self.active

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.specs)

    @property
    def ids(self) -> dict[str, int]:
        return {s.name: i for i, s in enumerate(self.specs)}

    def id(self, name: str) -> int:
        """The id of ``name``; an unknown name raises BugjaxError with the closest match."""
        return lookup(self.ids, name, "algorithm")

    def spec(self, name: str) -> AlgorithmSpec:
        return self.specs[self.id(name)]

    def extended(self, specs) -> Registry:
        """This registry with ``specs`` appended (ids after these)."""
        return Registry(self.specs + tuple(specs))

    @property
    def events(self) -> tuple[str, ...]:
        """Every event name: the built-in ``state.EVENTS``, then each algorithm's own in id order."""
        return S.EVENTS + tuple(e for s in self.specs for e in s.events)

    def event_code(self, spec: AlgorithmSpec, event) -> int:
        """Code of ``event`` (a built-in code, or a name from ``spec.events``)."""
        if isinstance(event, int):
            return event
        base = len(S.EVENTS)
        for s in self.specs:
            if s is spec:
                return base + s.events.index(event)
            base += len(s.events)
        raise KeyError(spec.name)

    def check_ids(self, ids) -> None:
        """BugjaxError unless every id in ``ids`` (host values; tracers are skipped) is registered
        and dispatched to."""
        a = _host(ids)
        if a is None:
            return
        bad = a[(a < 0) | (a >= len(self.specs))] if a.size else a
        if bad.size:
            raise BugjaxError(f"algorithm id {int(bad.flat[0])} is out of range: ids are 0..{len(self.specs) - 1} "
                              f"({', '.join(self.names)})")
        if self.active is not None and a.size:
            off = a[~np.isin(a, self.active)]
            if off.size:
                raise BugjaxError(f"algorithm {self.names[int(off.flat[0])]} (id {int(off.flat[0])}) is not in this "
                                  f"program; it runs {', '.join(self.names[i] for i in self.active)}")

    # Dispatch: every hook through one lax.switch on the algorithm's place among the dispatched.
    def call(self, hook: str, alg, *args):
        """``hook`` of algorithm ``alg`` applied to ``args``, results cast to the hook's dtype."""
        dtype = _HOOK_DTYPES[hook]

        def cast(fn):
            return lambda *a: jax.tree.map(lambda x: jnp.asarray(x).astype(dtype), fn(*a))

        branches = [cast(getattr(self.specs[i], hook)) for i in self.dispatched]
        if len(branches) == 1:
            return branches[0](*args)
        return jax.lax.switch(self._position(alg), branches, *args)

    def _position(self, alg):
        """The branch of id ``alg`` among the dispatched ones."""
        if self.active is None:
            return alg
        where = np.zeros(len(self.specs), np.int32)
        where[list(self.active)] = np.arange(len(self.active), dtype=np.int32)
        return jnp.asarray(where)[alg]

    def table(self, field: str, alg):
        return jnp.asarray([getattr(s, field) for s in self.specs])[alg]

    def leave_event(self, alg):
        return self.event_table("leave_event", alg)

    def event_table(self, field: str, alg):
        """The event code of ``field`` (``leave_event``, ``turn_back_event``, ``stop_event``) of ``alg``."""
        return jnp.asarray([self.event_code(s, getattr(s, field)) for s in self.specs], jnp.int32)[alg]

    def init_extra(self, start, target) -> dict:
        """The extra state of every dispatched algorithm that declares one, by name."""
        return {self.specs[i].name: self.specs[i].init_extra(start, target) for i in self.dispatched
                if self.specs[i].extra}

    def track(self, params, st, obs, f) -> dict:
        """Every dispatched algorithm's extra state after this tick; only the episode's own
        algorithm's ``track`` applies (the others keep theirs)."""
        out = {}
        for i in self.dispatched:
            s = self.specs[i]
            if s.extra:
                new = s.track(params, st, obs, f)
                new = st.extra[s.name] if new is None else new
                out[s.name] = jax.tree.map(lambda a, b: jnp.where(st.algorithm == i, a, b), new, st.extra[s.name])
        return out


def _host(x):
    """``x`` as a host array, or None while tracing (validated where it entered)."""
    try:
        return np.asarray(x)
    except jax.errors.ConcretizationTypeError:
        return None
    except jax.errors.TracerArrayConversionError:
        return None


def check_side(side) -> None:
    """BugjaxError unless the wall-following side (host values; tracers are skipped) is -1 or +1."""
    a = _host(side)
    if a is None:
        return
    bad = a[(a != -1) & (a != 1)] if a.size else a
    if bad.size:
        raise BugjaxError(f"wall-following side must be -1 (wall on the left) or +1 (wall on the right), "
                          f"got {bad.flat[0]!r}")


BUILTIN = Registry(tuple(_check(s, f"bugjax._src.control.algorithms.{s.name}") for s in _SPECS))
ALGORITHMS: dict[str, int] = BUILTIN.ids
ALGORITHM_NAMES = BUILTIN.names  # id -> name
NAMES = {s.name: s.display for s in BUILTIN.specs}  # report names
COLORS = {s.name: s.color for s in BUILTIN.specs}


def algorithm_id(name: str) -> int:
    """The id of built-in algorithm ``name``; an unknown name raises BugjaxError with the closest."""
    return BUILTIN.id(name)


def init_state(algorithm, start_xy, target_xy, side=1, capacity: int = S.HIT_CAPACITY,
               heading=0.0, registry=None) -> S.ControlState:
    """Fresh state at t = 0: turning toward the target, as the study code starts every algorithm
    (``wf`` with ``ControlParams.wf_start`` 1 switches to FORWARD on its first tick).

    ``algorithm`` is an id of ``registry`` (default the built-ins) and ``side`` -1 or +1; host
    values out of range raise BugjaxError (traced values are checked where they entered)."""
    registry = BUILTIN if registry is None else registry
    registry.check_ids(algorithm)
    check_side(side)
    f32 = jnp.float32
    start = jnp.asarray(start_xy, f32)
    target = jnp.asarray(target_xy, f32)
    side = jnp.asarray(side, jnp.int32)
    zero2 = jnp.zeros(2, f32)
    return S.ControlState(
        algorithm=jnp.asarray(algorithm, jnp.int32),
        mode=jnp.asarray(S.ROTATE_TO_TARGET, jnp.int32),
        wf_mode=jnp.asarray(S.WF_ALIGN, jnp.int32),
        side=side,
        init_side=side,
        arc=jnp.asarray(False),
        yaw_ref=jnp.asarray(0.0, f32),
        corner=zero2,
        prev_yaw=jnp.asarray(heading, f32),
        prev_v=jnp.asarray(0.0, f32),
        prev_rs=jnp.asarray(0.0, f32),
        man=jnp.zeros(3, f32),
        timer=jnp.asarray(0, jnp.int32),
        comp=jnp.asarray(0, jnp.int32),
        first_turn=jnp.asarray(True),
        hit_xy=start,
        d_hit=jnp.asarray(jnp.inf, f32),
        leave_xy=start + 1e3,
        hits=jnp.zeros((capacity, 2), f32),
        sigs=jnp.zeros((capacity, robot.N_RAYS), f32),
        hit_sig=jnp.zeros(robot.N_RAYS, f32),
        sig_pending=jnp.asarray(False),
        n_hits=jnp.asarray(0, jnp.int32),
        overflow=jnp.asarray(False),
        reversed=jnp.asarray(False),
        fn=jnp.asarray(False),
        start_xy=start,
        target_xy=target,
        mline_prev=S.mline_signed(start, target, start),
        event=jnp.asarray(S.EV_NONE, jnp.int32),
        tick=jnp.asarray(0, jnp.int32),
        fp_mass=jnp.asarray(0.0, f32),
        wf_ticks=jnp.asarray(0, jnp.int32),
        extra=registry.init_extra(start, target),
    )
