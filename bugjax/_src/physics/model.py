"""The robot MJCF as a MuJoCo model with wall slots, and the timing both backends share.

``models/footbot.xml`` (package data ``bugjax.models``) is the planar robot, ``footbot_wheeled.xml``
the wheeled one (``bugjax._src.robot.ROBOTS``); both share the rays, collider and wall class. The MJX
backend compiles it with a fixed number of box geoms of class ``wall`` (``wall_<i>``, parked far
below the floor) through ``mujoco.MjSpec``; arenas then write their boxes into those slots. The
MuJoCo C backend compiles the arena's own MJCF (``envgen.mjcf.arena_to_mjcf``), which uses the same
``wall`` class, so both see the same physics.

Timing: one control tick is ``bugjax._src.robot.CONTROL_DT`` = 0.1 s of ``substeps(model)`` physics steps
of ``model.opt.timestep``: 0.01 s x 10, set in footbot.xml. ``bugjax._src.physics.timing`` holds the
measurement (full-speed head-on hit of a 2 cm wall, scripted wall slide): 0.02 s x 5 lets the
robot sink 12.9 mm into the wall (the contact time constant 0.02 s is clamped to 2 dt); 0.01 s x 10
peaks at 3.6 mm, rests at 0.76 mm, never tunnels and ends the 300-tick script 1.8 mm from a 1 ms
reference; 0.005 s x 20 is no better at the wall (5.3 mm peak) for twice the steps.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
from xml.etree import ElementTree as ET

import mujoco
import numpy as np

from bugjax._src import robot
from bugjax._src.errors import BugjaxError

ROBOT_BODY = "robot"
WALL_CLASS = "wall"
PARK_Z = -100.0  # m: z of unused wall slots, far below the floor and out of every ray's reach
WALL_SLOTS = 128  # default wall slots per arena in a batch
ACTUATORS = ("forward", "lateral", "yaw")  # planar: body-frame velocity actuators
WHEELS = ("wheel_left", "wheel_right")  # wheeled: hinge joints and their velocity actuators
FLOOR = "ground"  # wheeled: the collidable floor plane whose friction is swept


def robot_xml(name: str = "footbot.xml") -> str:
    """Text of a robot MJCF shipped in ``bugjax.models`` (a file name, or a ``robot.ROBOTS`` key)."""
    name = robot.ROBOTS.get(name, name)
    resource = importlib.resources.files("bugjax.models").joinpath(name)
    if not resource.is_file():
        known = ", ".join(f"{k} ({v})" for k, v in robot.ROBOTS.items())
        raise BugjaxError(f"robot model {name!r} is not in bugjax.models; use one of {known}")
    return resource.read_text()


def with_options(xml: str, options: dict | None) -> str:
    """``xml`` (a robot or arena MJCF) with the ``<option>`` attributes ``options`` (name -> value,
    e.g. ``{"timestep": 0.02, "integrator": "Euler"}``) set, for both backends alike: the MJX
    backend takes the text as ``build(robot_xml=...)``, MuJoCo C as ``arena_to_mjcf(robot=...)``.
    Values MuJoCo does not accept fail when the model compiles."""
    if not options:
        return xml
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as exc:
        raise BugjaxError(f"MJCF does not parse: {exc}; fix the model file") from None
    option = root.find("option")
    if option is None:
        option = ET.Element("option")
        root.insert(0, option)
    for name, value in options.items():
        option.set(str(name), str(value))
    return ET.tostring(root, encoding="unicode")


def floor_contacts(model: mujoco.MjModel) -> int:
    """How many robot geoms can touch a plane of the world body (contype/conaffinity match)."""
    planes = [g for g in range(model.ngeom)
              if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE and model.geom_bodyid[g] == 0]
    movers = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    return sum(bool((model.geom_contype[p] & model.geom_conaffinity[g])
                    | (model.geom_contype[g] & model.geom_conaffinity[p])) for p in planes for g in movers)


def with_wall_slots(xml: str, slots: int, pillars: int = 0) -> mujoco.MjModel:
    """Compile ``xml`` (a robot or arena MJCF) plus ``slots`` parked wall boxes named ``slot_<i>``
    and ``pillars`` parked wall cylinders named ``pslot_<i>`` (round pillars; MJX collides the
    sphere collider with both: sphere-box and sphere-cylinder are in its collision table).

    The MJX custom numerics ``max_geom_pairs`` / ``max_contact_points`` are set to the slot count
    (plus the floor contacts for the wheeled robot), so MJX collides the collider with every slot
    (no culling by bounding spheres) and keeps one contact per slot and per wheel or caster: MJX
    caps contacts per condim group, and the caster's frictionless contact shares condim 1 with the
    walls; plane pairs are never culled by ``max_geom_pairs``.
    """
    if slots < 1:
        raise BugjaxError(f"wall slots must be >= 1, got {slots}")
    spec = mujoco.MjSpec.from_string(xml)
    wall = spec.find_default(WALL_CLASS)
    if wall is None:
        raise BugjaxError(f"the model has no <default class={WALL_CLASS!r}>; use models/footbot.xml")
    for i in range(slots):
        geom = spec.worldbody.add_geom(wall)
        geom.name = f"slot_{i}"
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = [0.05, 0.05, 0.05]
        geom.pos = [0.0, 0.0, PARK_Z - i]
    for i in range(pillars):
        geom = spec.worldbody.add_geom(wall)
        geom.name = f"pslot_{i}"
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [0.05, 0.05, 0.0]
        geom.pos = [0.0, 0.0, PARK_Z - slots - i]
    extra = floor_contacts(spec.compile())
    total = slots + pillars
    for name, count in (("max_geom_pairs", total), ("max_contact_points", total + extra)):
        numeric = spec.numeric(name)
        if numeric is None:
            numeric = spec.add_numeric()
            numeric.name = name
        numeric.data = [float(count)]
    return spec.compile()


def substeps(model: mujoco.MjModel) -> int:
    """Physics steps per control tick; the timestep must divide ``CONTROL_DT``."""
    n = int(round(robot.CONTROL_DT / model.opt.timestep))
    if n < 1 or abs(n * model.opt.timestep - robot.CONTROL_DT) > 1e-9:
        raise BugjaxError(
            f"timestep {model.opt.timestep} s does not divide the {robot.CONTROL_DT} s control tick;"
            " pick e.g. 0.01 or 0.005"
        )
    return n


@dataclasses.dataclass(frozen=True)
class Layout:
    """Indices into a compiled robot model that both backends read (all numpy, static).

    ``kind``: ``"planar"`` or ``"wheeled"`` (a model with ``WHEELS`` actuators); ``qpos``: (3,)
    qpos addresses of slide x, slide y, hinge yaw; ``actuators``: ids of forward, lateral, yaw
    (planar, (3,)) or of the left and right wheel (wheeled, (2,)); ``wheel_qpos``: (2,) qpos
    addresses of the left and right wheel hinges (empty for planar); ``floor``: geom id of the
    ``FLOOR`` plane (-1 for planar); ``sensors``: (22,) sensordata addresses in ray order; ``ray_pos`` and
    ``ray_dir``: (22, 3) site positions and z-axes in the robot frame; ``ray_inset``: (22,) how far
    inside the body perimeter each ray starts (footbot.xml: 0.02 m); ``slots``: geom ids of the
    ``slot_<i>`` wall slots (empty for an arena MJCF); ``pillar_slots``: of the ``pslot_<i>``
    cylinder slots; ``body``: robot body id.
    """

    body: int
    qpos: np.ndarray
    actuators: np.ndarray
    sensors: np.ndarray
    ray_pos: np.ndarray
    ray_dir: np.ndarray
    ray_inset: np.ndarray
    slots: np.ndarray
    kind: str = "planar"
    wheel_qpos: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, int))
    floor: int = -1
    pillar_slots: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, int))


def layout(model: mujoco.MjModel) -> Layout:
    """The :class:`Layout` of ``model``; a BugjaxError names what a non-robot model lacks."""

    def ident(kind, name):
        i = mujoco.mj_name2id(model, kind, name)
        if i < 0:
            raise BugjaxError(f"the model has no {kind.name[6:].lower()} {name!r}; build it from models/footbot.xml")
        return i

    body = ident(mujoco.mjtObj.mjOBJ_BODY, ROBOT_BODY)
    joints = [ident(mujoco.mjtObj.mjOBJ_JOINT, n) for n in ("x", "y", "yaw")]
    wheeled = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, WHEELS[0]) >= 0
    acts = [ident(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in (WHEELS if wheeled else ACTUATORS)]
    wheel_qpos = [model.jnt_qposadr[ident(mujoco.mjtObj.mjOBJ_JOINT, n)] for n in WHEELS] if wheeled else []
    floor = ident(mujoco.mjtObj.mjOBJ_GEOM, FLOOR) if wheeled else -1
    sensors = [ident(mujoco.mjtObj.mjOBJ_SENSOR, f"ray_{i:02d}") for i in range(robot.N_RAYS)]
    sites = [ident(mujoco.mjtObj.mjOBJ_SITE, f"ray_{i:02d}") for i in range(robot.N_RAYS)]
    if model.sensor_type[sensors].tolist() != [mujoco.mjtSensor.mjSENS_RANGEFINDER] * robot.N_RAYS:
        raise BugjaxError("sensors ray_00..ray_21 must be rangefinders; use models/footbot.xml")
    if any(model.site_bodyid[s] != body for s in sites):
        raise BugjaxError("rangefinder sites must sit on the robot body; use models/footbot.xml")
    ray_dir = np.empty((robot.N_RAYS, 3))
    for k, s in enumerate(sites):
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, model.site_quat[s])
        ray_dir[k] = mat.reshape(3, 3)[:, 2]
    ray_pos = model.site_pos[sites].copy()
    inset = robot.BODY_RADIUS - np.hypot(ray_pos[:, 0], ray_pos[:, 1])
    bearing = np.arctan2(ray_pos[:, 1], ray_pos[:, 0])
    if np.any(inset < 0) or np.any(np.abs(np.angle(np.exp(1j * (np.arctan2(ray_dir[:, 1], ray_dir[:, 0]) - bearing)))) > 1e-9):
        raise BugjaxError("rangefinder sites must lie inside the body on their ray's bearing; use models/footbot.xml")
    slots = [i for i in range(model.ngeom) if (model.geom(i).name or "").startswith("slot_")]
    pillar_slots = [i for i in range(model.ngeom) if (model.geom(i).name or "").startswith("pslot_")]
    return Layout(
        body=body,
        qpos=np.array([model.jnt_qposadr[j] for j in joints]),
        actuators=np.array(acts),
        sensors=np.array([model.sensor_adr[s] for s in sensors]),
        ray_pos=ray_pos,
        ray_dir=ray_dir,
        ray_inset=inset,
        slots=np.array(slots, dtype=int),
        kind="wheeled" if wheeled else "planar",
        wheel_qpos=np.array(wheel_qpos, dtype=int),
        floor=int(floor),
        pillar_slots=np.array(pillar_slots, dtype=int),
    )


def ranges(raw, inset, xp=np):
    """Distances from the body perimeter, in [0, RANGE_MAX], from raw ray lengths measured from the
    sites (``inset`` inside the perimeter); a negative or infinite raw length (no hit) reads
    ``RANGE_MAX``. Used by both backends, so their readings mean the same."""
    hit = (raw >= 0) & (raw < xp.inf)
    return xp.where(hit, xp.clip(raw - inset, 0.0, robot.RANGE_MAX), robot.RANGE_MAX)


def control(v, omega, xp=np, kind: str = "planar"):
    """Actuator controls for the command ``(v, omega)`` after clipping: (forward, lateral, yaw)
    for the planar robot, (left, right) wheel angular speeds (true radius and base) for the wheeled."""
    v, omega = robot.clip_command(v, omega, xp)
    if kind == "wheeled":
        return xp.stack(robot.wheel_speeds(v, omega, xp), axis=-1)
    return xp.stack([v, xp.zeros_like(v), omega], axis=-1)
