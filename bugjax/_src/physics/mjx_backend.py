"""Batched MJX backend: pure, jit/vmap-able physics of the robot in many arenas at once.

API (all pure; ``model`` is one arena's :class:`ArenaModel`, ``data`` an ``mujoco.mjx.Data``)::

    batch = build(arenas, wall_slots=128, active_walls=None, rays="cast")  # B arenas, host side
    model = select_arena(batch, idx)          # one arena's geometry; idx may be traced (vmap)
    data = reset(model)                       # robot at the arena's start pose, at rest
    pose, ranges = observe(model, data)       # (3,) ground truth (x, y, yaw), (22,) ranges
    data = tick(model, data, command)         # command (2,) = (v, omega), one 0.1 s tick
    angles = wheels(model, data)              # (2,) left, right wheel angles (wheeled robot)

A sweep does, inside one jit, ``vmap`` over episodes of a ``lax.scan`` over ticks::

    def episode(idx):
        model = select_arena(batch, idx)
        def step(data, _):
            pose, ranges = observe(model, data)
            command = ...  # controller
            return tick(model, data, command), pose
        return lax.scan(step, reset(model), None, length=T)
    jax.jit(jax.vmap(episode))(arena_index)   # arena_index (E,) int32

``batch`` is closed over (or passed with ``in_axes=in_axes(batch)``). Arenas of one build share
every static field, so a new set of arenas with the same slot counts never recompiles.

Geometry. ``build`` packs each arena's walls into ``wall_slots`` box slots (``walls.pack``:
per-arena ``geom_pos`` / ``geom_size``; unused slots parked below the floor). MJX steps a small
robot model with ``active_walls`` wall slots: at the start of every tick, ``tick`` writes the
arena's ``active_walls`` walls nearest to the robot (exact point-box distance, ``lax.top_k``) into
that model's ``geom_pos``, ``geom_size``, ``geom_rbound`` and ``geom_aabb`` and runs the substeps
with ``lax.scan`` (sensors disabled inside the substeps). Why not step all slots: MJX's
``max_geom_pairs`` culling ranks pairs by bounding spheres, and a long wall's sphere (radius ~
half its length) can outrank the short wall the robot is touching (measured on generated arenas
0-19: a touching wall ranks as far down as 9th), silently dropping a contact; stepping all 128
slots without culling costs a contact row per slot every step. Nearest walls are exact whenever
no point of the arena is within ``walls.REACH`` (body radius + one tick at top speed + 2 cm) of
more than ``active_walls`` walls; ``build`` picks the fewest such count for the batch (at least 4)
or checks a given one per arena (``walls.check_capacity``). Each extra candidate costs 6-10 us per
episode-tick on CPU (``experiments/results/physics_levers.md``).

Obstacles. Turned boxes (``Arena.obstacles``) share the box slots with the walls, after them,
with a per-slot ``wall_yaw`` written into the geom's quaternion; round pillars (``Arena.pillars``)
get cylinder slots of their own (``pillar_pos``/``pillar_size``, ``pillar_slots`` of them, the
nearest ``active_pillars`` stepped, chosen as the walls are). A batch without turned boxes
(``rotated`` False) or without pillars (no pillar slots) compiles exactly the program it did
before obstacles existed. MJX's collision table has sphere-box (``sphere_convex``) and
sphere-cylinder (``sphere_cylinder``) for the robot's sphere collider, so both collide natively.

Sensing. ``rays="cast"`` (default) reads the 22 rangefinders with the 2-D ray cast of
``bugjax._src.physics.rays`` over all wall slots; ``rays="mjx"`` reads MJX's own rangefinder sensors
on a model holding all wall slots (kinematics + ``mjx.sensor_pos``). Both match MuJoCo C's
rangefinder to 1e-4 m at the same state (tests/test_physics_parity.py); on CPU the cast reads
4-12x faster and makes a whole tick ~2.8x faster at batch 64 (``bugjax bench physics --sense``). Ranges are from the body perimeter (the sites sit
2 cm inside it, see footbot.xml), in [0, ``RANGE_MAX``]; no hit reads ``RANGE_MAX``. Sensing
depends on ``data.qpos`` only, so it is valid right after ``reset`` or ``tick``.

Robots. ``robot="planar"`` (default, ``footbot.xml``) or ``"wheeled"`` (``footbot_wheeled.xml``:
two wheel hinges with velocity actuators, a caster, a floor plane with friction). The command maps
to the wheels with the true radius and base; ``tick(..., friction=mu)`` writes the episode's floor
friction into the floor geom (ignored by the planar robot, which has no floor contact). The wall
handling, rays and pose are the same for both.

Implementations. ``physics="jax"`` (default) steps MJX's JAX implementation; ``"warp"`` steps
MuJoCo Warp's kernels (``mjx.put_model(..., impl="warp")``, the ``bugjax[warp]`` extra). Warp
computes a world-body geom's pose once, when its data is made, so ``tick`` writes the nearest walls'
poses into the data (``geom_xpos``/``geom_xmat``) as well as into the model, and its contact buffer
is shared by the batch (``for_batch``). The two agree within the parity tests' bounds
(tests/test_physics_warp.py: 1e-4 m on the scripted room; 8 arenas over 300 ticks of contact
measured 7.5e-6 m apart on a CPU).

State. ``data.qpos[:3]`` is the world pose (x, y, yaw unwrapped), so a pose can be set with
``data.replace(qpos=data.qpos.at[:3].set(pose))``. Precision: in float32 (JAX's default) MJX
drifts ~2e-5 m from MuJoCo C (float64) over 300 ticks; with ``jax.enable_x64`` the two agree
to 1e-7 m.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
from typing import Sequence

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

with contextlib.redirect_stdout(io.StringIO()):  # MJX prints a line when its optional Warp backend is absent
    from mujoco import mjx

from bugjax._src import metrics
from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.physics import model as robot_model
from bugjax._src.physics import rays as raycast
from bugjax._src.physics import walls as wallslots
from bugjax._src.robot import BODY_RADIUS, ROBOTS

RAY_METHODS = {"cast": "cast", "mjx": "mjx"}
# MJX's implementations: "jax" (the default) or "warp" (MuJoCo Warp kernels through XLA's FFI;
# the extra ``bugjax[warp]``, a CUDA device for speed: on a CPU Warp runs but slowly).
PHYSICS = {"jax": "jax", "warp": "warp"}


@dataclasses.dataclass(frozen=True)
class ArenaModel:
    """Physics of one arena, or of a batch of B arenas (leading axis on the per-arena fields).

    Per arena: ``wall_pos``, ``wall_size`` (S, 3) box slots; ``start`` (3,) start pose
    (x, y, heading). Shared: ``physics`` the MJX robot model with ``active`` wall slots, ``sensor``
    the MJX model with all S slots (``rays="mjx"`` only, else None); ``wall_yaw`` (S,) slot yaws
    (read only when ``rotated``); ``pillar_pos``, ``pillar_size`` (P, 3) cylinder slots (P may
    be 0); ``ray_pos``/``ray_dir``
    (22, 3) rangefinder sites in the robot frame, ``ray_inset`` (22,) their depth inside the body. Static: ``rays``, ``substeps``, ``unroll`` (substeps fused per loop iteration), ``active_ids``
    and ``slot_ids`` (geom ids of the wall slots in ``physics`` / ``sensor``), ``qpos_ids`` (x, y,
    yaw), ``actuator_ids`` (forward, lateral, yaw; or left, right wheel), ``sensor_ids`` (22
    sensordata addresses), ``robot`` (``"planar"`` / ``"wheeled"``), ``wheel_ids`` (qpos of the
    left, right wheel hinges; empty for planar), ``floor_id`` (floor geom, -1 for planar), ``impl``
    (MJX's implementation, ``PHYSICS``) and ``warp`` (a Warp model's :class:`WarpData`, else None).
    """

    physics: mjx.Model
    sensor: mjx.Model | None
    wall_pos: jax.Array
    wall_size: jax.Array
    start: jax.Array
    ray_pos: jax.Array
    ray_dir: jax.Array
    ray_inset: jax.Array
    rays: str = dataclasses.field(metadata=dict(static=True))
    substeps: int = dataclasses.field(metadata=dict(static=True))
    active_ids: tuple = dataclasses.field(metadata=dict(static=True))
    slot_ids: tuple = dataclasses.field(metadata=dict(static=True))
    qpos_ids: tuple = dataclasses.field(metadata=dict(static=True))
    actuator_ids: tuple = dataclasses.field(metadata=dict(static=True))
    sensor_ids: tuple = dataclasses.field(metadata=dict(static=True))
    robot: str = dataclasses.field(default="planar", metadata=dict(static=True))
    wheel_ids: tuple = dataclasses.field(default=(), metadata=dict(static=True))
    floor_id: int = dataclasses.field(default=-1, metadata=dict(static=True))
    wall_yaw: jax.Array | None = None
    pillar_pos: jax.Array | None = None
    pillar_size: jax.Array | None = None
    rotated: bool = dataclasses.field(default=False, metadata=dict(static=True))
    pillar_ids: tuple = dataclasses.field(default=(), metadata=dict(static=True))
    unroll: int = dataclasses.field(default=1, metadata=dict(static=True))
    impl: str = dataclasses.field(default="jax", metadata=dict(static=True))
    warp: "WarpData | None" = dataclasses.field(default=None, metadata=dict(static=True))

    @property
    def num_arenas(self) -> int:
        """B for a batch (per-arena fields of rank 3), 1 for a single arena."""
        return self.wall_pos.shape[0] if self.wall_pos.ndim == 3 else 1

    def replace(self, **changes) -> "ArenaModel":
        return dataclasses.replace(self, **changes)


jax.tree_util.register_dataclass(ArenaModel)


@dataclasses.dataclass(frozen=True, eq=False)
class WarpData:
    """What MuJoCo Warp's ``mjx.Data`` is made from besides the ``mjx.Model``: the ``MjModel``
    (Warp makes its data from that alone), the contacts one world may hold (``contacts``), its
    constraint rows (``njmax``) and the worlds of the batch (``worlds``): Warp keeps one contact
    buffer for all worlds, so its size is the batch's (``for_batch``). Compared by identity."""

    mj: mujoco.MjModel
    contacts: int
    njmax: int
    worlds: int = 1

_PER_ARENA = ("wall_pos", "wall_size", "start", "wall_yaw", "pillar_pos", "pillar_size")


def build(
    arenas: Sequence,
    *,
    wall_slots: int | None = None,
    active_walls: int | None = None,
    rays: str = "cast",
    robot_xml: str | None = None,
    robot: str = "planar",
    unroll: int = 1,
    physics: str = "jax",
) -> ArenaModel:
    """Batched :class:`ArenaModel` of ``arenas`` (objects with ``walls`` (N, 4), ``wall_height``,
    ``start`` (2,), ``heading``, e.g. ``envgen.arena.Arena``); host-side numpy work, no compile.

    ``wall_slots=None`` gives ``WALL_SLOTS`` (128) box slots, or as many as the arena with the
    most walls and turned boxes needs. ``active_walls=None`` steps the fewest nearest walls that
    is exact for every arena of the batch (``walls.active_for``: 4 on all fig11 arenas); a number
    fixes it (checked per arena). Arenas may carry ``obstacles`` and ``pillars`` (module doc).
    ``robot`` names a ``bugjax._src.robot.ROBOTS`` model; ``robot_xml`` (MJCF text) overrides it (its
    ``<option>`` decides timestep, integrator and solver: ``model.with_options``). ``unroll``
    substeps of a tick are fused per iteration of the substep loop (``lax.scan(unroll=)``), 1 to
    the substep count: the same arithmetic, another schedule. ``physics``: MJX's implementation
    (``PHYSICS``); a ``"warp"`` model steps a batch only after ``for_batch``."""
    rays = lookup(RAY_METHODS, rays, "ray method")
    impl = lookup(PHYSICS, physics, "physics implementation")
    mjw = require_warp() if impl == "warp" else None
    arenas = list(arenas)
    if not arenas:
        raise BugjaxError("no arenas given; pass at least one arena")
    box_rows = [wallslots.boxes(a) for a in arenas]
    pillar_rows = [wallslots.pillars(a) for a in arenas]
    if wall_slots is None:
        wall_slots = max([robot_model.WALL_SLOTS] + [len(b) for b in box_rows])
    pillar_slots = max(len(p) for p in pillar_rows)
    rotated = any(bool(np.any(b[:, 4] != 0)) for b in box_rows)
    if rays == "mjx" and (rotated or pillar_slots):
        raise BugjaxError('rays="mjx" reads axis-aligned wall slots only; use rays="cast" for arenas '
                          "with turned boxes or pillars")
    picked = active_walls is None  # then exact for every arena by construction: no per-arena check
    if picked:
        active_walls = min(wallslots.active_for(arenas, wall_slots), wall_slots)
    if not 1 <= active_walls <= wall_slots:
        raise BugjaxError(f"active_walls must be in 1..wall_slots ({wall_slots}), got {active_walls}")

    robot = lookup(ROBOTS, robot, "robot")
    xml = robot_model.robot_xml(robot) if robot_xml is None else robot_xml
    active_pillars = wallslots.pillars_for(arenas, pillar_slots)
    physics_mj = robot_model.with_wall_slots(xml, active_walls, active_pillars)
    lay = robot_model.layout(physics_mj)
    # Substeps never read sensors (sense() casts its own rays): skipping them saves ~30 %.
    physics_mj.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    pos, size, start, yaw, ppos, psize = [], [], [], [], [], []
    for i, arena in enumerate(arenas):
        name = f"arena {i} (seed {getattr(arena, 'seed', None)})"
        if not picked:
            wallslots.check_capacity(wallslots.bounds(arena), active_walls, name)
        p, s = wallslots.pack(box_rows[i], float(arena.wall_height), wall_slots, name)
        pos.append(p)
        size.append(s)
        yaw.append(wallslots.pack_yaw(box_rows[i], wall_slots))
        p, s = wallslots.pack_pillars(pillar_rows[i], float(arena.wall_height), pillar_slots, name)
        ppos.append(p)
        psize.append(s)
        start.append([arena.start[0], arena.start[1], float(arena.heading)])
    n_sub = robot_model.substeps(physics_mj)
    if isinstance(unroll, bool) or not isinstance(unroll, int) or not 1 <= unroll <= n_sub:
        raise BugjaxError(f"unroll must be an integer in 1..{n_sub} (the substeps of a tick), got {unroll!r}")
    sensor, slot_ids = None, ()
    if rays == "mjx":
        sensor_mj = robot_model.with_wall_slots(xml, wall_slots)
        sensor = mjx.put_model(sensor_mj)
        slot_ids = tuple(int(i) for i in robot_model.layout(sensor_mj).slots)
    warp = None
    if impl == "warp":  # a contact per pair of geoms, four times over (boxes and cylinders on a plane)
        warp = WarpData(physics_mj, contacts=4 * physics_mj.ngeom, njmax=16 * physics_mj.ngeom)
    physics_mjx = mjx.put_model(physics_mj, impl=impl)
    return ArenaModel(
        physics=_quiet_solver_limits(physics_mjx, mjw.OverflowType) if impl == "warp" else physics_mjx,
        impl=impl,
        warp=warp,
        sensor=sensor,
        wall_pos=jnp.asarray(np.stack(pos)),
        wall_size=jnp.asarray(np.stack(size)),
        start=jnp.asarray(np.array(start)),
        ray_pos=jnp.asarray(lay.ray_pos),
        ray_dir=jnp.asarray(lay.ray_dir),
        ray_inset=jnp.asarray(lay.ray_inset),
        rays=rays,
        substeps=n_sub,
        unroll=unroll,
        active_ids=tuple(int(i) for i in lay.slots),
        slot_ids=slot_ids,
        qpos_ids=tuple(int(i) for i in lay.qpos),
        actuator_ids=tuple(int(i) for i in lay.actuators),
        sensor_ids=tuple(int(i) for i in lay.sensors),
        robot=lay.kind,
        wheel_ids=tuple(int(i) for i in lay.wheel_qpos),
        floor_id=lay.floor,
        wall_yaw=jnp.asarray(np.stack(yaw)),
        pillar_pos=jnp.asarray(np.stack(ppos).reshape(len(arenas), pillar_slots, 3)),
        pillar_size=jnp.asarray(np.stack(psize).reshape(len(arenas), pillar_slots, 3)),
        rotated=rotated,
        pillar_ids=tuple(int(i) for i in lay.pillar_slots),
    )


def select_arena(batch: ArenaModel, idx) -> ArenaModel:
    """Arena ``idx`` of ``batch`` (``idx`` may be a traced int, e.g. under ``vmap``)."""
    return batch.replace(**{f: getattr(batch, f)[idx] for f in _PER_ARENA})


def in_axes(batch: ArenaModel) -> ArenaModel:
    """``vmap`` in_axes tree mapping the per-arena fields of ``batch`` over axis 0."""
    axes = {f.name: None for f in dataclasses.fields(ArenaModel) if not f.metadata.get("static")}
    axes.update({f: 0 for f in _PER_ARENA})
    return batch.replace(**axes)


def require_warp():
    """MuJoCo Warp (the module MJX ships), its runtime ``warp-lang`` told not to print a banner
    when it starts; a one-line ``BugjaxError`` when ``warp-lang`` is not installed. The one place
    bugjax imports the optional extra."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            import mujoco.mjx.third_party.mujoco_warp as mjw
            import warp
    except ImportError as e:
        raise BugjaxError(f'physics "warp" needs warp-lang (pip install "bugjax[warp]"): {e}') from None
    warp.config.log_level = warp.LOG_WARNING  # no banner, no line per kernel module it loads
    return mjw


def _quiet_solver_limits(m: mjx.Model, overflow) -> mjx.Model:
    """A Warp model that does not print when its solver stops at the model's iteration limits
    (footbot.xml's ``iterations``/``ls_iterations``, which MuJoCo C and MJX's JAX implementation
    run to silently); Warp's warnings of a full contact or constraint buffer stay on. ``overflow``:
    MuJoCo Warp's ``OverflowType`` flags."""
    limits = int(overflow.ITERATIONS | overflow.LS_ITERATIONS)
    return m.replace(opt=m.opt.replace(_impl=m.opt._impl.replace(warn_overflow=m.opt._impl.warn_overflow & ~limits)))


def for_batch(model: ArenaModel, worlds: int) -> ArenaModel:
    """``model`` ready to step ``worlds`` episodes at once: a Warp model's contact buffer, which
    serves the whole batch, sized for them (the JAX implementation's model is returned as it is)."""
    if model.impl != "warp":
        return model
    return model.replace(warp=dataclasses.replace(model.warp, worlds=int(worlds)))


def _warp_data(spec: WarpData) -> mjx.Data:
    """Warp's ``mjx.Data`` for one world of a batch of ``spec.worlds``; its all-zero arrays are
    made in the program (``jnp.zeros``), not carried into it as constants of the contact buffer's size."""
    data = mjx.make_data(spec.mj, impl="warp", naconmax=spec.contacts * spec.worlds, njmax=spec.njmax)

    def made_here(x):
        if isinstance(x, jax.core.Tracer) or np.any(np.asarray(x)):
            return x
        return jnp.zeros(x.shape, x.dtype)

    return jax.tree.map(made_here, data)


def reset(model: ArenaModel) -> mjx.Data:
    """MJX data with the robot at rest at the arena's start pose."""
    data = _warp_data(model.warp) if model.impl == "warp" else mjx.make_data(model.physics)
    qpos = data.qpos.at[jnp.array(model.qpos_ids)].set(model.start.astype(data.qpos.dtype))
    return data.replace(qpos=qpos)


def pose(data: mjx.Data, model: ArenaModel | None = None) -> jax.Array:
    """Ground-truth (x, y, yaw) (3,), yaw wrapped to [-pi, pi)."""
    ids = jnp.array((0, 1, 2) if model is None else model.qpos_ids)
    x, y, yaw = data.qpos[ids]
    return jnp.stack([x, y, jnp.mod(yaw + jnp.pi, 2 * jnp.pi) - jnp.pi])


def _live(model: ArenaModel) -> jax.Array:
    """(S,) which wall slots hold a wall (parked slots sit below the floor)."""
    return model.wall_pos[:, 2] + model.wall_size[:, 2] > 0


def _wall_distance(model: ArenaModel, xy) -> jax.Array:
    """(S,) distance from ``xy`` to each wall box in the plane; parked slots read inf."""
    d = xy - model.wall_pos[:, :2]
    if model.rotated:  # into each box's frame
        c, s = jnp.cos(model.wall_yaw), jnp.sin(model.wall_yaw)
        d = jnp.stack([c * d[:, 0] + s * d[:, 1], c * d[:, 1] - s * d[:, 0]], axis=-1)
    return jnp.where(_live(model), metrics.box_distances(0.0, model.wall_size[:, :2], d), jnp.inf)


def _pillar_distance(model: ArenaModel, xy) -> jax.Array:
    """(P,) distance from ``xy`` to each pillar's circle; parked slots read inf."""
    d = jnp.linalg.norm(xy - model.pillar_pos[:, :2], axis=-1) - model.pillar_size[:, 0]
    live = model.pillar_pos[:, 2] + model.pillar_size[:, 1] > 0
    return jnp.where(live, jnp.maximum(d, 0.0), jnp.inf)


def clearance(model: ArenaModel, xy) -> jax.Array:
    """The collider's gap to the nearest live wall, turned box or pillar (m; inf without any),
    for the collision metric (``bugjax._src.metrics.clearance`` where all boxes are axis-aligned)."""
    near = jnp.min(_wall_distance(model, xy), initial=jnp.inf)
    if model.pillar_ids:
        near = jnp.minimum(near, jnp.min(_pillar_distance(model, xy), initial=jnp.inf))
    return near - BODY_RADIUS


def _with_walls(m: mjx.Model, ids: tuple, pos, size, yaw=None) -> mjx.Model:
    """``m`` with the boxes ``pos``/``size`` (n, 3) (turned by ``yaw`` (n,) about z when given)
    written into geom slots ``ids`` (n,)."""
    ids = np.array(ids)
    aabb = jnp.concatenate([jnp.zeros_like(size), size], axis=-1).reshape((-1,) + m.geom_aabb.shape[1:])
    m = m.replace(
        geom_pos=m.geom_pos.at[ids].set(pos),
        geom_size=m.geom_size.at[ids].set(size),
        geom_rbound=m.geom_rbound.at[ids].set(jnp.linalg.norm(size, axis=-1)),
        geom_aabb=m.geom_aabb.at[ids].set(aabb),
    )
    if yaw is not None:
        zero = jnp.zeros_like(yaw)
        quat = jnp.stack([jnp.cos(yaw / 2), zero, zero, jnp.sin(yaw / 2)], axis=-1).astype(m.geom_quat.dtype)
        m = m.replace(geom_quat=m.geom_quat.at[ids].set(quat))
    return m


def _with_pillars(m: mjx.Model, ids: tuple, pos, size) -> mjx.Model:
    """``m`` with the cylinders ``pos``/``size`` (n, 3), size (r, h/2, 0), in geom slots ``ids``."""
    ids = np.array(ids)
    r, h = size[:, 0], size[:, 1]
    aabb = jnp.concatenate([jnp.zeros_like(size), jnp.stack([r, r, h], axis=-1)], axis=-1)
    aabb = aabb.reshape((-1,) + m.geom_aabb.shape[1:])
    return m.replace(
        geom_pos=m.geom_pos.at[ids].set(pos),
        geom_size=m.geom_size.at[ids].set(size),
        geom_rbound=m.geom_rbound.at[ids].set(jnp.sqrt(r * r + h * h)),
        geom_aabb=m.geom_aabb.at[ids].set(aabb),
    )


def local_physics(model: ArenaModel, data: mjx.Data) -> mjx.Model:
    """The MJX robot model holding the arena's walls (and pillars) nearest to the robot."""
    xy = data.qpos[jnp.array(model.qpos_ids[:2])]
    _, nearest = jax.lax.top_k(-_wall_distance(model, xy), len(model.active_ids))
    yaw = model.wall_yaw[nearest] if model.rotated else None
    m = _with_walls(model.physics, model.active_ids, model.wall_pos[nearest], model.wall_size[nearest], yaw)
    if model.pillar_ids:
        _, near = jax.lax.top_k(-_pillar_distance(model, xy), len(model.pillar_ids))
        m = _with_pillars(m, model.pillar_ids, model.pillar_pos[near], model.pillar_size[near])
    return m


def tick(model: ArenaModel, data: mjx.Data, command, friction=None) -> mjx.Data:
    """Advance one control tick: ``substeps`` MJX steps under the clipped command (v, omega).

    ``friction``: the floor's sliding friction coefficient for this episode (wheeled robot; None
    keeps the model's)."""
    command = jnp.asarray(command, dtype=data.qpos.dtype)
    ctrl = robot_model.control(command[0], command[1], jnp, model.robot)
    data = data.replace(ctrl=data.ctrl.at[jnp.array(model.actuator_ids)].set(ctrl))
    physics = local_physics(model, data)
    if model.floor_id >= 0 and friction is not None:
        mu = jnp.asarray(friction, physics.geom_friction.dtype)
        physics = physics.replace(geom_friction=physics.geom_friction.at[model.floor_id, 0].set(mu))

    if model.impl == "warp":  # Warp places static geoms once, when its data is made: place them here
        data = _placed(physics, data, model.active_ids + model.pillar_ids)

    def substep(d, _):
        return mjx.step(physics, d), None

    data, _ = jax.lax.scan(substep, data, None, length=model.substeps, unroll=model.unroll)
    return data


def _placed(m: mjx.Model, data: mjx.Data, ids: tuple) -> mjx.Data:
    """``data`` with the world-body geoms ``ids`` at the model's ``geom_pos`` and ``geom_quat``
    (turns about z only, as ``_with_walls`` writes them)."""
    ids = np.array(ids)
    quat = m.geom_quat[ids]
    yaw = 2.0 * jnp.arctan2(quat[:, 3], quat[:, 0])
    c, s, zero, one = jnp.cos(yaw), jnp.sin(yaw), jnp.zeros_like(yaw), jnp.ones_like(yaw)
    mat = jnp.stack([c, -s, zero, s, c, zero, zero, zero, one], axis=-1).reshape(-1, 3, 3)
    return data.replace(geom_xpos=data.geom_xpos.at[ids].set(m.geom_pos[ids]),
                        geom_xmat=data.geom_xmat.at[ids].set(mat.astype(data.geom_xmat.dtype)))


def wheels(model: ArenaModel, data: mjx.Data) -> jax.Array:
    """(2,) left and right wheel joint angles, rad (zeros for the planar robot, which has none)."""
    if not model.wheel_ids:
        return jnp.zeros(2, data.qpos.dtype)
    return data.qpos[jnp.array(model.wheel_ids)]


def _sense_cast(model: ArenaModel, data: mjx.Data) -> jax.Array:
    x, y, yaw = data.qpos[jnp.array(model.qpos_ids)]
    origin, direction = raycast.rays_world(x, y, yaw, model.ray_pos, model.ray_dir)
    raw = raycast.cast(origin, direction, model.wall_pos, model.wall_size,
                       model.wall_yaw if model.rotated else None)
    if model.pillar_ids:
        raw = jnp.minimum(raw, raycast.cast_circles(origin, direction, model.pillar_pos, model.pillar_size))
    return raw


def _sense_mjx(model: ArenaModel, data: mjx.Data) -> jax.Array:
    m = _with_walls(model.sensor, model.slot_ids, model.wall_pos, model.wall_size)
    d = mjx.make_data(m)
    d = d.replace(qpos=d.qpos.at[jnp.array(model.qpos_ids)].set(data.qpos[jnp.array(model.qpos_ids)]))
    d = mjx.sensor_pos(m, mjx.kinematics(m, d))
    return d.sensordata[jnp.array(model.sensor_ids)]


def sense(model: ArenaModel, data: mjx.Data) -> jax.Array:
    """(22,) rangefinder distances from the body perimeter in ``bugjax._src.robot.RAY_ANGLES`` order,
    in [0, RANGE_MAX] (no hit reads ``RANGE_MAX``)."""
    raw = _sense_cast(model, data) if model.rays == "cast" else _sense_mjx(model, data)
    return robot_model.ranges(raw, model.ray_inset, jnp)


def observe(model: ArenaModel, data: mjx.Data) -> tuple[jax.Array, jax.Array]:
    """(pose (3,), ranges (22,)) of the current state."""
    return pose(data, model), sense(model, data)


def scripted(model: ArenaModel, commands) -> tuple[jax.Array, jax.Array]:
    """Run a fixed command sequence (T, 2) from the start pose; (poses, ranges) of shape (T+1, 3)
    and (T+1, 22), row t observed after t ticks. For tests, benchmarks and replays."""

    def step(data, command):
        obs = observe(model, data)
        return tick(model, data, command), obs

    data, (poses, ranges) = jax.lax.scan(step, reset(model), jnp.asarray(commands))
    last_pose, last_ranges = observe(model, data)
    return jnp.concatenate([poses, last_pose[None]]), jnp.concatenate([ranges, last_ranges[None]])
