"""The plug-in contract: what every hook of an ``AlgorithmSpec`` must return, checked before a compile.

``check(spec, where)`` runs each hook of ``spec`` once under ``jax.eval_shape`` on representative
abstract inputs (``ControlParams`` scalars, its ``algo`` holding every declared parameter, a ``ControlState`` from ``init_state``, an ``Obs``,
the ``Features`` and ``LeaveContext`` of a tick, the ``known``/``fp`` flags) and compares each
result with the hook's declared output (``registry.HOOK_OUTPUTS``: shape and dtype; ``init_extra``
and ``track`` the spec's ``extra`` fields, ``track`` also None). Nothing is compiled and no
arithmetic runs, so it costs milliseconds. A result of another shape or structure, a dtype that
does not cast to the declared one within its kind (a float for a bool rule), or an exception
raised by the rule is a one-line BugjaxError naming ``where`` (the algorithm and its file) and the
hook; the rule's own exception is chained, so ``bugjax --debug`` shows its traceback.

The user registry (``bugjax._src.control.user``) checks every loaded spec; the built-ins are
checked by a test (``tests/test_contract.py``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.control.obs import features, make_obs
from bugjax._src.control.params import batched, default_params
from bugjax._src.control.registry import BUILTIN, HOOK_OUTPUTS, init_state
from bugjax._src.control.spec import LeaveContext, algo_params
from bugjax._src.errors import BugjaxError

_F32, _BOOL = jnp.float32, jnp.bool_


def _sds(shape, dtype):
    return jax.ShapeDtypeStruct(tuple(shape), jnp.dtype(dtype))


def _fmt(x) -> str:
    """``bool[]``, ``float32[3]``, ``(float32[], float32[])`` or the type of a non-array."""
    if isinstance(x, (tuple, list)):
        return "(" + ", ".join(_fmt(v) for v in x) + ")"
    if isinstance(x, dict):
        return "{" + ", ".join(f"{k!r}: {_fmt(v)}" for k, v in x.items()) + "}"
    if hasattr(x, "shape") and hasattr(x, "dtype"):
        return f"{jnp.dtype(x.dtype).name}[{','.join(map(str, x.shape))}]"
    return type(x).__name__


def _fits(got, want) -> bool:
    """``got`` (an eval_shape leaf) has ``want``'s shape and a dtype that casts to it within its kind."""
    if not (hasattr(got, "shape") and hasattr(got, "dtype")):
        return False
    shape, dtype = want
    return tuple(got.shape) == tuple(shape) and bool(jnp.can_cast(got.dtype, jnp.dtype(dtype), casting="same_kind"))


def _matches(got, want) -> bool:
    """Whether ``got`` has the structure and leaves of the declared ``want``: a (shape, dtype) pair, a
    tuple of them (a tuple or list of as many results), or a dict of them (the same keys)."""
    if isinstance(want, dict):
        return isinstance(got, dict) and set(got) == set(want) and all(_matches(got[k], want[k]) for k in want)
    if isinstance(want[1], tuple):
        return isinstance(got, (tuple, list)) and len(got) == len(want) and all(
            _matches(g, w) for g, w in zip(got, want))
    return _fits(got, want)


def _declared(want) -> str:
    if isinstance(want, dict):
        return "{" + ", ".join(f"{k!r}: {_declared(v)}" for k, v in want.items()) + "}"
    if isinstance(want[1], tuple):
        return "(" + ", ".join(_declared(w) for w in want) + ")"
    return f"{jnp.dtype(want[1]).name}[{','.join(map(str, want[0]))}]"


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else "(no message)"


def _eval(where: str, hook: str, fn, *args):
    """``jax.eval_shape(fn, *args)``; an exception the rule raises becomes a one-line BugjaxError."""
    try:
        return jax.eval_shape(fn, *args)
    except BugjaxError:
        raise
    except Exception as exc:  # the user's code: any failure is reported, in one line
        raise BugjaxError(f"{where}: hook {hook} raised {type(exc).__name__}: {_first_line(exc)}") from exc


def _expect(where: str, hook: str, got, want, none_ok: bool = False) -> None:
    if none_ok and got is None:
        return
    if not _matches(got, want):
        also = " or None" if none_ok else ""
        raise BugjaxError(f"{where}: {hook} returned {_fmt(got)}, expected {_declared(want)}{also}")


def inputs(spec=None):
    """Abstract (params, state, obs, features, ctx, known, fp) of one episode's tick, the state of
    ``BUILTIN`` extended by ``spec`` (its ``init_extra`` traced) with ``spec``'s id."""
    registry = BUILTIN if spec is None or any(s is spec for s in BUILTIN.specs) else BUILTIN.extended([spec])
    alg = 0 if spec is None else next(i for i, s in enumerate(registry.specs) if s is spec)
    concrete = dataclasses.replace(default_params(), algo=algo_params(registry.specs))  # declared params' defaults
    params = jax.tree.map(lambda x: _sds(np.shape(x)[1:], x.dtype), batched(concrete, 1))
    xy = _sds((2,), _F32)
    state = jax.eval_shape(lambda a, b: init_state(alg, a, b, registry=registry), xy, xy)
    scalar = _sds((), _F32)
    obs = jax.eval_shape(make_obs, _sds((robot.N_RAYS,), _F32), xy, scalar, xy, scalar)
    f = jax.eval_shape(features, params, obs.ranges, state.side)
    flag = _sds((), _BOOL)
    ctx = LeaveContext(f=f, e=scalar, closer=flag, away_h=flag, away_l=flag, free=flag)
    return params, state, obs, f, ctx, flag, flag


def check(spec, where: str):
    """``spec`` if every hook returns its declared output on abstract inputs, else a one-line
    BugjaxError (``where``: the algorithm and its file, e.g. ``algorithm near_com (./near_com.py)``)."""
    extra = {k: (tuple(v[0]), v[1]) for k, v in spec.extra.items()}
    xy = _sds((2,), _F32)
    if extra:
        _expect(where, "init_extra", _eval(where, "init_extra", spec.init_extra, xy, xy), extra)
    try:
        p, st, obs, f, ctx, known, fp = inputs(spec)
    except BugjaxError:
        raise
    except Exception as exc:  # init_extra passed above; what is left is the spec's extra declaration
        raise BugjaxError(f"{where}: its initial state does not build: {type(exc).__name__}: "
                          f"{_first_line(exc)}") from exc
    args = {
        "leave": (p, st, obs, ctx), "hit": (p, f), "follow_boundary": (p, st, obs, f),
        "hit_side": (p, st, obs, known), "watch_turn": (p,), "leave_arc": (p,), "skip_first_turn": (p,),
        "motion_to_goal": (p, st, obs), "recognise": (p, st, obs, known, fp), "turn_back": (p, st, obs, ctx),
        "stop": (p, st, obs, f),
    }
    for hook, want in HOOK_OUTPUTS.items():
        _expect(where, hook, _eval(where, hook, getattr(spec, hook), *args[hook]), want)
    if extra:
        _expect(where, "track", _eval(where, "track", spec.track, p, st, obs, f), extra, none_ok=True)
    return spec
