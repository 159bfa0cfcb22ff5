"""The learned navigator's network: its observation, its architectures, its command.

One observation serves the environment (``bugjax.env``), training and the ``policy`` algorithm
of the sweeps, so a policy sees the same numbers wherever it runs (``observation``): the 22
noisy ranges, the bearing of the target from the estimate and the measured distance (``Obs``),
and the previous command. ``inputs`` scales it for the network (ranges over ``RANGE_MAX``, the
bearing as its sine and cosine, the distance over ``DISTANCE_SCALE``, the command over its
bounds); ``OBS_SPEC`` names that layout and a checkpoint records it.

Weights are a plain dict of arrays (a PyTree evosax ravels); the architecture is read from
their names and shapes, which are static under ``jit``:

- ``mlp``: two tanh layers of ``hidden`` units (``w1 b1 w2 b2``), then ``w_out b_out``;
- ``gru``: one GRU cell of ``hidden`` units (``w_x (27, 3H) w_h (H, 3H) b (3H,)``, gates
  update, reset, candidate), then ``w_out b_out``; its state rides in a ``HIDDEN_MAX`` vector.

The two outputs, tanh-bounded, become the command (``command``): forward speed in
[0, ``c_v``] and turn rate in [-``c_omega``, ``c_omega``], the bug controllers' speeds, then
``robot.clip_command``'s wheel limits like every command.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.errors import BugjaxError

ARCHITECTURES = ("mlp", "gru")
HIDDEN_MAX = 64  # units: the GRU state of the policy algorithm is a vector of this size
DISTANCE_SCALE = 10.0  # m: distances enter the network divided by this
N_OBS = robot.N_RAYS + 4  # ranges, bearing, distance, previous (v, omega)
N_INPUTS = robot.N_RAYS + 5  # ranges, sin and cos of the bearing, distance, previous command
OBS_SPEC = {"version": 1, "ranges": robot.N_RAYS, "range_scale": robot.RANGE_MAX, "bearing": "sin_cos",
            "distance_scale": DISTANCE_SCALE, "previous_command": 2, "v_max": robot.FORWARD_SPEED,
            "omega_max": robot.TURN_RATE}


def observation(ranges, bearing, distance, previous):
    """The policy's observation (``N_OBS``,): ranges (22,), bearing, distance, previous command (2,)."""
    return jnp.concatenate([jnp.asarray(ranges, jnp.float32), jnp.asarray(bearing, jnp.float32)[None],
                            jnp.asarray(distance, jnp.float32)[None], jnp.asarray(previous, jnp.float32)])


def inputs(obs):
    """The network's inputs (``N_INPUTS``,) from an observation (``OBS_SPEC``'s scaling)."""
    n = robot.N_RAYS
    ranges, bearing, distance, prev = obs[:n], obs[n], obs[n + 1], obs[n + 2:]
    scaled = prev / jnp.asarray([robot.FORWARD_SPEED, robot.TURN_RATE], jnp.float32)
    return jnp.concatenate([ranges / robot.RANGE_MAX, jnp.stack([jnp.sin(bearing), jnp.cos(bearing)]),
                            jnp.clip(distance / DISTANCE_SCALE, 0.0, 10.0)[None], scaled])


def shapes(architecture: str, hidden: int) -> dict:
    """``{name: shape}`` of the weights of ``architecture`` with ``hidden`` units."""
    h, i = int(hidden), N_INPUTS
    if architecture == "mlp":
        return {"w1": (i, h), "b1": (h,), "w2": (h, h), "b2": (h,), "w_out": (h, 2), "b_out": (2,)}
    return {"w_x": (i, 3 * h), "w_h": (h, 3 * h), "b": (3 * h,), "w_out": (h, 2), "b_out": (2,)}


def check_architecture(architecture, hidden) -> None:
    """One-line BugjaxError unless ``architecture`` is known and ``hidden`` in [1, ``HIDDEN_MAX``]."""
    if architecture not in ARCHITECTURES:
        raise BugjaxError(f"policy architecture must be one of {list(ARCHITECTURES)}, got {architecture!r}")
    if not (isinstance(hidden, int) and not isinstance(hidden, bool) and 1 <= hidden <= HIDDEN_MAX):
        raise BugjaxError(f"policy hidden units must be an integer in [1, {HIDDEN_MAX}], got {hidden!r}")


def init(key, architecture: str, hidden: int) -> dict:
    """Initial weights: Gaussian with 1/sqrt(fan-in) scale, zero biases (a random policy)."""
    check_architecture(architecture, hidden)
    out = {}
    for name, shape in shapes(architecture, hidden).items():
        key, sub = jax.random.split(key)
        scale = 0.0 if len(shape) == 1 else 1.0 / np.sqrt(shape[0])
        out[name] = scale * jax.random.normal(sub, shape, jnp.float32)
    return out


def describe(weights) -> tuple[str, int]:
    """``(architecture, hidden)`` of ``weights`` (read from their names and shapes)."""
    arch = "gru" if "w_h" in weights else "mlp"
    return arch, int(np.shape(weights["w_out"])[-2])


def apply(weights, state, obs):
    """One step of the network: ``(next state (HIDDEN_MAX,), action (2,) in [-1, 1])``; the MLP
    keeps a zero state."""
    arch, h = describe(weights)
    x = inputs(obs)
    if arch == "mlp":
        z = jnp.tanh(x @ weights["w1"] + weights["b1"])
        z = jnp.tanh(z @ weights["w2"] + weights["b2"])
        return jnp.zeros_like(state), jnp.tanh(z @ weights["w_out"] + weights["b_out"])
    prev = state[:h]
    gx = x @ weights["w_x"] + weights["b"]
    gh = prev @ weights["w_h"]
    update = jax.nn.sigmoid(gx[:h] + gh[:h])
    reset = jax.nn.sigmoid(gx[h:2 * h] + gh[h:2 * h])
    candidate = jnp.tanh(gx[2 * h:] + reset * gh[2 * h:])
    new = (1.0 - update) * prev + update * candidate
    return state.at[:h].set(new), jnp.tanh(new @ weights["w_out"] + weights["b_out"])


def command(action):
    """``(v, omega)`` of an action in [-1, 1]^2: v in [0, c_v], omega in [-c_omega, c_omega]."""
    v = 0.5 * (action[0] + 1.0) * robot.FORWARD_SPEED
    return jnp.asarray(v, jnp.float32), jnp.asarray(action[1] * robot.TURN_RATE, jnp.float32)
