"""One control tick of an episode, shared by both backends: truth -> noisy obs -> controller.

``advance(cparams, noise, es, pose, ranges, gap, wheels)`` (``sense``, the controller, then
``conclude``) takes the ground-truth pose and ranges the physics backend observed at this tick (and the collider's clearance, for the collision count,
and the wheel joints' angles for the ``encoders`` odometry model), updates the odometry estimate and the distance measurement, runs the controller and the metrics,
and returns the command for the next physics tick. Finished episodes freeze: once the target is
reached (or the controller stopped, mode ``STOPPED``) the controller, estimate and metrics stop
changing and the command is zero.

Per-tick keys: ``noise.tick_keys(es.key, es.tick)`` -> odometry, distance, controller;
``noise.sensor_keys(es.key, es.tick)`` -> range noise, NLOS (``perceive``, the sensor pipeline);
the beacon intensity has its own stream (``noise.intensity_key``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from bugjax._src import metrics as M
from bugjax._src import noise as N
from bugjax._src.control import (
    BUILTIN,
    ControlParams,
    ControlState,
    Registry,
    init_state,
    make_obs,
    step,
)
from bugjax._src.control import state as S


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class EpisodeState:
    """Everything an episode carries between ticks.

    ctrl     ControlState    the controller's memory
    odo_err  (2,) float32    odometry error: estimate = true position + odo_err
    prev_xy  (2,) float32    true position at the previous tick (for the displacement)
    enc_pose (3,) float32    encoder dead-reckoning estimate (x, y, yaw), yaw unwrapped
    enc_prev (2,) float32    encoder-counted wheel angles at the previous tick
    held     (2,) float32    the command the controller chose last (``timed``: sent at the next
                             tick under a pose delay, kept between the ticks of a longer period)
    key      (2,) uint32     the episode key (never consumed directly: ticks fold it in)
    tick     () int32        ticks observed so far
    metrics  Metrics         running per-episode metrics
    """

    ctrl: ControlState
    odo_err: jax.Array
    prev_xy: jax.Array
    enc_pose: jax.Array
    enc_prev: jax.Array
    held: jax.Array
    key: jax.Array
    tick: jax.Array
    metrics: M.Metrics

    @property
    def done(self):
        """Reached the target or stopped (``Metrics.ended``): frozen from here on."""
        return self.metrics.ended


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class TickRecord:
    """What one tick recorded (a trajectory is a TickRecord with a leading time axis).

    tick () int32; pose (3,) true (x, y, yaw); est_xy (2,); ranges (22,) as the controller read
    them (after the range noise); distance () measured;
    mode, wf_mode, side, event () int32 after this tick's controller step; command (2,) sent;
    hit_xy (2,) current hit point; n_hits () stored hit points; done () reached before this tick.
    """

    tick: jax.Array
    pose: jax.Array
    est_xy: jax.Array
    ranges: jax.Array
    distance: jax.Array
    mode: jax.Array
    wf_mode: jax.Array
    side: jax.Array
    event: jax.Array
    command: jax.Array
    hit_xy: jax.Array
    n_hits: jax.Array
    done: jax.Array


def begin(algorithm, start_xy, target_xy, key, side=1, capacity: int = S.HIT_CAPACITY,
          heading=0.0, registry: Registry = BUILTIN) -> EpisodeState:
    """Episode state at t = 0 (start and target known exactly); ``algorithm`` an id of ``registry``."""
    start = jnp.asarray(start_xy, jnp.float32)
    return EpisodeState(
        ctrl=init_state(algorithm, start, target_xy, side, capacity, heading, registry),
        odo_err=jnp.zeros(2, jnp.float32),
        prev_xy=start,
        enc_pose=jnp.concatenate([start, jnp.asarray(heading, jnp.float32)[None]]),
        enc_prev=jnp.zeros(2, jnp.float32),
        held=jnp.zeros(2, jnp.float32),
        key=key,
        tick=jnp.asarray(0, jnp.int32),
        metrics=M.empty(),
    )


def encoder_estimate(noise: N.NoiseParams, es: EpisodeState, wheels):
    """``(pose estimate (3,), counted angles (2,))`` of the ``encoders`` model at this tick: the
    previous estimate advanced by the counted wheel turns since the previous tick (the start
    pose exactly at tick 0, whatever the wheels read then)."""
    counted = N.encoder_angles(noise, wheels)
    moved = N.dead_reckon(es.enc_pose, counted - es.enc_prev, N.believed_geometry(noise, es.key))
    return jnp.where(es.tick == 0, es.enc_pose, moved), counted


def perceive(noise: N.NoiseParams, es: EpisodeState, k_dist, ranges, est_xy, crossed):
    """The sensor pipeline of this tick: ``(ranges (22,), distance ())`` as the controller gets
    them: the range noise on the true readings, and the distance from the estimate with its
    Gaussian noise (``k_dist``) and the NLOS error of ``crossed`` walls (exact at zero noise)."""
    k_range, k_nlos = N.sensor_keys(es.key, es.tick)
    distance = N.measured_distance(noise, k_dist, est_xy, es.ctrl.target_xy) + N.nlos_error(noise, k_nlos, crossed)
    return N.noisy_ranges(noise, k_range, ranges), distance


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Sensed:
    """What one tick's sensing gives (``sense``), before any controller runs.

    obs      Obs            the controller's view (noisy ranges, estimate, distance, bearing)
    err      (2,) float32   the odometry error after this tick's drift
    enc_pose (3,) float32   the encoder estimate of this tick; counted (2,) its wheel angles
    """

    obs: object
    err: jax.Array
    enc_pose: jax.Array
    counted: jax.Array


def sense(noise: N.NoiseParams, es: EpisodeState, pose, ranges, wheels=None, crossed=None) -> Sensed:
    """This tick's sensing from the ground truth: the odometry and encoder estimates, the range
    noise, the distance measurement and the beacon, as the controller (or a policy) gets them.
    ``wheels`` and ``crossed`` as in ``advance``."""
    crossed = jnp.zeros((), jnp.int32) if crossed is None else crossed
    wheels = jnp.zeros(2, jnp.float32) if wheels is None else jnp.asarray(wheels, jnp.float32)
    pose = jnp.asarray(pose, jnp.float32)
    ranges = jnp.asarray(ranges, jnp.float32)
    xy, yaw = pose[:2], pose[2]
    k_odo, k_dist, _ = N.tick_keys(es.key, es.tick)
    # No travel before the first tick: the start is known exactly (DESIGN.md section 5).
    err = jnp.where(es.tick == 0, 0.0, es.odo_err + N.odometry_drift(noise, k_odo, yaw))
    enc_pose, counted = encoder_estimate(noise, es, wheels)
    encoders = noise.odometry_model == N.ODOMETRY_MODELS["encoders"]
    est = jnp.where(encoders, enc_pose[:2], xy + err)
    est_yaw = jnp.where(encoders, enc_pose[2], yaw)
    target = es.ctrl.target_xy
    ranges, distance = perceive(noise, es, k_dist, ranges, est, crossed)
    intensity = N.measured_intensity(noise, N.intensity_key(es.key, es.tick), xy, target)
    obs = make_obs(ranges, est, est_yaw, target, distance, intensity, noise)
    return Sensed(obs=obs, err=err, enc_pose=enc_pose, counted=counted)


def conclude(es: EpisodeState, sensed: Sensed, ctrl, command, pose, gap, held=None):
    """The rest of a tick once ``command`` is chosen for ``sensed``: the metrics at the true
    ``pose``, the freeze of a finished episode, the next state. ``ctrl`` is the controller state
    after this tick (``es.ctrl`` for an outside policy); ``held`` the controller's latest choice
    (``timed``; None keeps ``es.held``). ``(next EpisodeState, command (2,), TickRecord)``."""
    pose = jnp.asarray(pose, jnp.float32)
    xy = pose[:2]
    dxy = xy - es.prev_xy
    hit_event = (ctrl.event == S.EV_HIT) | (ctrl.event == S.EV_HIT_KNOWN)
    metrics = M.update(es.metrics, es.tick, xy, dxy, es.ctrl.target_xy, hit_event, gap, ctrl.overflow,
                       ctrl.mode == S.STOPPED)
    stop = metrics.ended  # reached (or gave up) now or before: freeze
    # The controller freezes at the reaching tick, but keeps the tick it stopped at (mode STOPPED).
    frozen = metrics.success | es.metrics.stopped
    ctrl = jax.tree.map(lambda a, b: jnp.where(frozen, b, a), ctrl, es.ctrl)
    command = jnp.where(stop, 0.0, command)
    nxt = EpisodeState(
        ctrl=ctrl,
        odo_err=jnp.where(es.done, es.odo_err, sensed.err),
        prev_xy=jnp.where(es.done, es.prev_xy, xy),
        enc_pose=jnp.where(es.done, es.enc_pose, sensed.enc_pose),
        enc_prev=jnp.where(es.done, es.enc_prev, sensed.counted),
        held=es.held if held is None else jnp.where(es.done, es.held, held),
        key=es.key,
        tick=es.tick + 1,
        metrics=metrics,
    )
    obs = sensed.obs
    record = TickRecord(
        tick=es.tick,
        pose=pose,
        est_xy=obs.xy,
        ranges=obs.ranges,
        distance=obs.distance,
        mode=ctrl.mode,
        wf_mode=ctrl.wf_mode,
        side=ctrl.side,
        event=jnp.where(frozen, S.EV_NONE, ctrl.event).astype(jnp.int32),
        command=command,
        hit_xy=ctrl.hit_xy,
        n_hits=ctrl.n_hits,
        done=es.done,
    )
    return nxt, command, record


def advance(cparams: ControlParams, noise: N.NoiseParams, es: EpisodeState, pose, ranges, gap, wheels=None,
            registry: Registry = BUILTIN, crossed=None):
    """One tick: ``(next EpisodeState, command (2,), TickRecord)``: ``sense``, the controller's
    step, ``conclude``. ``wheels``: (2,) left and right wheel angles (needed by the ``encoders``
    odometry model; zeros when None); ``registry`` (static) holds the episode's algorithm;
    ``crossed``: the walls between the true position and the target (solid stretches of the
    segment, ``bugjax._src.physics.crossings``; 0 when None), for the NLOS distance error."""
    sensed = sense(noise, es, pose, ranges, wheels, crossed)
    ctrl, command = step(cparams, es.ctrl, sensed.obs, controller_key(es), registry)
    ctrl, command, held = timed(cparams, es, ctrl, command)
    return conclude(es, sensed, ctrl, command, pose, gap, held)


def timed(cparams: ControlParams, es: EpisodeState, ctrl, command):
    """The controller's timing against the physics tick: ``(ctrl, command sent, held)``.

    ``control_period`` N: the controller runs at the ticks t with t % N == 0 and its state and
    command stand still in between (no events); ``pose_delay`` 1: the command chosen at a tick is
    sent one tick later, i.e. the robot acts on the observation of the tick before. N = 1, delay 0
    (the defaults) is the study's bridge: one synchronous controller call per ARGoS tick on the
    pose sensed after the previous physics step, its command applied in the next one.
    """
    runs = (es.tick % jnp.maximum(cparams.control_period, 1)) == 0
    idle = dataclasses.replace(es.ctrl, event=jnp.zeros_like(es.ctrl.event) + S.EV_NONE)
    ctrl = jax.tree.map(lambda a, b: jnp.where(runs, a, b), ctrl, idle)
    chosen = jnp.where(runs, command, es.held)
    return ctrl, jnp.where(cparams.pose_delay > 0, es.held, chosen), chosen


def controller_key(es: EpisodeState):
    """The controller's key of this tick (``noise.tick_keys``'s third)."""
    return N.tick_keys(es.key, es.tick)[2]
