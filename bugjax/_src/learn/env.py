"""A functional navigation environment (gymnax/brax style) built from the sweep's own episode tick.

    env = Environment.of(arenas, ticks=3000)          # envgen arenas; or Environment(prepared, ticks)
    params = env.default_params(noise)                # NoiseParams of scalar leaves (vmap them)
    obs, state = env.reset(key, params)               # an arena and episode seed drawn from key
    obs, state = env.reset_to(params, arena, seed)    # or the sweep's episode (arena, episode seed)
    obs, state, reward, done, info = env.step(key, state, action, params)

Pure, jittable and vmappable. It is the sweep's episode with the controller taken out: the arena
batch and physics (``physics.mjx_backend``), the rangefinders, every noise model and the key
schedule (``rollout.core.sense``: odometry, distance, range noise, NLOS, from the episode key
folded with the tick), the metrics and the freeze of a finished episode (``rollout.core.conclude``)
and the arena's time limit, in the order ``rollout.mjx.step`` runs them. So an outside policy
that sends a bug's commands gets the bug's episode (``tests/test_env.py`` drives Com through it),
and the ``policy`` algorithm in a sweep sees what a policy saw in training.

- observation (``network.N_OBS``,): the 22 noisy ranges, the bearing of the target from the
  position estimate, the measured distance (from odometry, or the distance sensor's noise where
  the noise says so), the previous command (v, omega);
- action (2,): forward speed and turn rate (m/s, rad/s), clipped to the wheel limits by
  ``robot.clip_command`` in the physics tick, as every bug command is (non-finite values count
  as 0);
- reward: ``fitness.reward`` (progress to the target, a time penalty, a success bonus), whose
  episode sum is the training fitness;
- done: reached the target or out of time; a done episode stays frozen.

The ``key`` of ``step`` is not consumed: every draw of an episode comes from its key (set at
reset from the arena's seed and the episode seed), so an episode is the same in any batch.
``state.sensed.obs`` is the controller's full ``Obs`` (estimate, heading, noise) of this tick,
what a bug controller would be given.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from bugjax._src import noise as N
from bugjax._src.control import Registry, network
from bugjax._src.control.algorithms import policy
from bugjax._src.learn import fitness
from bugjax._src.physics import mjx_backend as P
from bugjax._src.rollout import core
from bugjax._src.rollout import mjx as R

# The episode state's controller part: a policy's (start, target; it never steps here).
_OUTSIDE = Registry((policy.SPEC,))


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class EnvParams:
    """What an episode varies in besides its arena: its noise (``NoiseParams``, scalar leaves)."""

    noise: N.NoiseParams


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class EnvState:
    """One episode between steps.

    carry    rollout.mjx.Carry  physics data and ``core.EpisodeState`` (estimate, metrics, key, tick)
    arena    () int32           the arena's index in the batch
    sensed   core.Sensed        this tick's sensing (``sensed.obs`` the controller's Obs)
    pose     (3,) float32       the true pose this tick was sensed at
    gap      () float32         the collider's clearance there (for the collision count)
    command  (2,) float32       the previous command sent
    start_d  () float32         true start-target distance (progress is a share of it)
    """

    carry: R.Carry
    arena: jax.Array
    sensed: core.Sensed
    pose: jax.Array
    gap: jax.Array
    command: jax.Array
    start_d: jax.Array


class Environment:
    """The environment over a prepared arena batch (``rollout.mjx.Arenas``), ``ticks`` at most
    per episode (and each arena's own limit when ``arenas.limit`` is set); ``nlos`` (static)
    counts the walls to the target for the NLOS distance error (needed only with NLOS noise)."""

    def __init__(self, arenas: R.Arenas, ticks: int, nlos: bool = False):
        self.arenas = arenas
        self.ticks = int(ticks)
        self.nlos = bool(nlos)

    @classmethod
    def of(cls, arenas, ticks: int, nlos: bool = False, **build_kwargs) -> Environment:
        """The environment over ``envgen`` arenas (``rollout.mjx.prepare``'s ``build_kwargs``)."""
        return cls(R.prepare(arenas, **build_kwargs), ticks, nlos)

    @property
    def n_arenas(self) -> int:
        return len(self.arenas)

    def default_params(self, noise: N.NoiseParams | None = None) -> EnvParams:
        return EnvParams(noise=N.make_noise() if noise is None else noise)

    def reset(self, key, params: EnvParams):
        """``(obs, state)`` of an episode in an arena drawn from ``key`` with an episode seed drawn from it."""
        k_arena, k_seed = jax.random.split(key)
        arena = jax.random.randint(k_arena, (), 0, self.n_arenas)
        seed = jax.random.randint(k_seed, (), 0, 2**31 - 1)
        return self.reset_to(params, arena, seed)

    def reset_to(self, params: EnvParams, arena, episode_seed):
        """``(obs, state)`` at t = 0 of the episode a sweep runs in ``arena`` with ``episode_seed``."""
        arena = jnp.asarray(arena, jnp.int32)
        carry = R.begin(self.arenas, arena, 0, episode_seed, 1, 1, _OUTSIDE)
        start_d = jnp.linalg.norm(self.arenas.target[arena] - carry.state.prev_xy)
        state = self._sense(params, arena, carry, jnp.zeros(2, jnp.float32), start_d)
        return self._obs(state), state

    def step(self, key, state: EnvState, action, params: EnvParams):
        """``(obs, state, reward, done, info)`` after sending ``action`` (v, omega) at this tick."""
        del key  # every draw comes from the episode's key (module docstring)
        model = P.select_arena(self.arenas.model, state.arena)
        es = state.carry.state
        action = jnp.asarray(action, jnp.float32)
        command = jnp.where(jnp.isfinite(action), action, 0.0)  # clipped by the physics, as a bug's
        nxt, command, _ = core.conclude(es, state.sensed, es.ctrl, command, state.pose, state.gap)
        over = es.tick >= self._limit(state.arena)
        nxt = jax.tree.map(lambda a, b: jnp.where(over, b, a), nxt, es)
        frozen = nxt.done | over
        moved = P.tick(model, state.carry.data, command, params.noise.floor_friction)
        data = jax.tree.map(lambda a, b: jnp.where(frozen, b, a), moved, state.carry.data)
        new = self._sense(params, state.arena, R.Carry(data, nxt), jnp.where(frozen, state.command, command),
                          state.start_d)
        done = nxt.done | (nxt.tick >= self._limit(state.arena))
        reward = fitness.reward(es.metrics, nxt.metrics, state.start_d, self.ticks)
        info = {"success": nxt.metrics.success, "ticks": nxt.metrics.ticks, "path_length": nxt.metrics.path_length,
                "final_distance": nxt.metrics.final_distance}
        return self._obs(new), new, reward, done, info

    def _limit(self, arena):
        if self.arenas.limit is None:
            return jnp.int32(self.ticks)
        return jnp.minimum(self.arenas.limit[arena], self.ticks)

    def _sense(self, params: EnvParams, arena, carry: R.Carry, command, start_d) -> EnvState:
        model = P.select_arena(self.arenas.model, arena)
        pose, ranges = P.observe(model, carry.data)
        target = self.arenas.target[arena]
        crossed = R.walls_crossed(model, pose[:2], target) if self.nlos else None
        sensed = core.sense(params.noise, carry.state, pose, ranges, P.wheels(model, carry.data), crossed)
        return EnvState(carry=carry, arena=arena, sensed=sensed, pose=pose, gap=P.clearance(model, pose[:2]),
                        command=jnp.asarray(command, jnp.float32), start_d=start_d)

    @staticmethod
    def _obs(state: EnvState):
        o = state.sensed.obs
        return network.observation(o.ranges, o.bearing, o.distance, state.command)
