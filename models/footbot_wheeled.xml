<!--
FootBot-like differential-drive robot (DESIGN.md section 3), wheeled variant: the pose comes from two
driven wheels on a floor, so odometry drift can come from the physics (wheel slip, calibration).

Base: slide x, slide y, hinge yaw (qpos 0..2, the pose, as in footbot.xml) and slide z, so gravity
loads the wheels and the caster. Pitch and roll are locked: the robot is 0.17 m wide with its mass
low, tipping is out of scope, and a locked tilt keeps the normal loads steady. Mass 1.8 kg and yaw
inertia as footbot.xml (the wheels' 0.05 kg each included in the total).

Wheels: bodies "wheel_left" / "wheel_right" at y = +/-0.07 (half base 0.07 m) on hinges about the
body y axis, collided as spheres of the wheel radius 0.029 m (MJX has plane-sphere but no
plane-cylinder-at-an-edge contact worth its cost; a sphere on a hinge touches the floor in one point
below its axle, as a thin wheel does). Drive: velocity actuators "wheel_left" / "wheel_right"
(ctrl = wheel angular speed, rad/s, from bugjax.robot.wheel_speeds after clip_command). Each
wheel joint has 0.0003 kg m^2 armature, the gearbox's reflected rotor inertia: without it the bare
wheel (1.7e-5 kg m^2) is so mobile at the contact that MuJoCo's soft friction lets the body and
the rim run at different speeds for half a second after every command step; much more (0.002)
stores so much momentum that a wheel still spinning when the body hits a wall demands friction
beyond mu x load and the pyramidal contact throws the robot off the floor. The motor torque limit
is 0.109 N m per wheel, about 3 m/s^2 for the robot with its armature: the acceleration the
floor's friction must carry, so on a slippery floor (friction 0.2) the wheels slip when the
command steps, and on friction 1 they do not. kv = 0.053 N m s gives a 20 ms velocity time
constant below the torque limit (armature + half the robot's mass at the rim, 0.00106 kg m^2).
Integrator Euler, not footbot.xml's implicitfast: MJX's implicitfast keeps a clamped velocity
actuator's damping in the implicit step while MuJoCo C drops it, so the two backends part at
every torque-limited start; with Euler the actuator is explicit (kv dt / inertia <= 1.7, stable).
Contact softness shortens the rolling radius by the floor penetration (0.18 mm at friction 1, under
0.01 mm at 0.2: the pyramidal cone's regularisation scales with the friction), so on friction 1
a wheel rolls 0.3 % less than 0.029 m x its angle, a load-dependent rolling radius as real tyres have.

Caster: a passive ball (sphere, radius 0.01 m) at the front, frictionless (condim 1, priority 2 over
the floor), as a ball caster rolls freely in every direction.

Floor: plane "ground" (contype/conaffinity 2: wheels and caster only; walls and the wall collider
use bit 1), condim 3, priority 1 so that its friction is the wheels' contact friction.
bugjax.physics writes the per-episode floor friction into geom_friction["ground"][0].

Rays, the wall collider (sphere, MJX has no cylinder-box collision) and the wall class are exactly
footbot.xml's; see that file for the sensing conventions.

Contacts MJX must handle: sphere-box (collider vs wall slots, condim 1), plane-sphere (ground vs
wheels, condim 3; ground vs caster, condim 1). Wheel-wheel is excluded; everything else is filtered
by contype/conaffinity or parent-child. bugjax.physics.model sets max_geom_pairs to the wall slots
and max_contact_points to the wall slots + the 3 floor contacts (MJX caps contacts per condim
group, and the caster shares condim 1 with the walls).

Timestep 0.01 s x 10 substeps as footbot.xml. Solver: Newton, at most 10 iterations of 10 line
search steps (frictional contacts need more than the planar robot's 4 x 4).
-->
<mujoco model="footbot_wheeled">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" integrator="Euler" iterations="10" ls_iterations="10"/>

  <custom>
    <numeric name="max_geom_pairs" data="8"/>
    <numeric name="max_contact_points" data="11"/>
  </custom>

  <asset>
    <material name="wall" rgba="0.55 0.55 0.6 1"/>
    <material name="robot" rgba="0.2 0.45 0.8 1"/>
    <material name="wheel" rgba="0.1 0.1 0.1 1"/>
    <material name="floor" rgba="0.9 0.9 0.88 1"/>
  </asset>

  <default>
    <default class="wall">
      <geom type="box" condim="1" contype="1" conaffinity="1" material="wall" group="0"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
    <default class="ray">
      <site size="0.005" group="4" rgba="1 0.3 0.1 1"/>
    </default>
    <default class="floor_contact">
      <geom contype="2" conaffinity="2" group="3"/>
    </default>
  </default>

  <worldbody>
    <geom name="ground" type="plane" size="0 0 0.05" condim="3" priority="1" friction="1 0.005 0.0001"
          contype="2" conaffinity="2" group="3" rgba="0 0 0 0"/>
    <body name="robot" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0.15" mass="1.7" diaginertia="0.0063 0.0063 0.0063"/>
      <geom name="collider" type="sphere" size="0.085" pos="0 0 0.25" condim="1"
            contype="1" conaffinity="1" rgba="0 0 0 0" group="3"/>
      <geom name="caster" class="floor_contact" type="sphere" size="0.01" pos="0.06 0 0.01" condim="1"
            priority="2" mass="0"/>
      <geom name="body" class="visual" type="cylinder" size="0.085 0.075" pos="0 0 0.25"
            material="robot"/>
      <geom name="chassis" class="visual" type="cylinder" size="0.06 0.0825" pos="0 0 0.0925"
            material="robot"/>
      <body name="wheel_left" pos="0 0.07 0.029">
        <joint name="wheel_left" type="hinge" axis="0 1 0" armature="0.0003"/>
        <geom name="wheel_left" class="floor_contact" type="sphere" size="0.029" mass="0.05"/>
        <geom name="tyre_left" class="visual" type="cylinder" size="0.029 0.008" zaxis="0 1 0" material="wheel"/>
      </body>
      <body name="wheel_right" pos="0 -0.07 0.029">
        <joint name="wheel_right" type="hinge" axis="0 1 0" armature="0.0003"/>
        <geom name="wheel_right" class="floor_contact" type="sphere" size="0.029" mass="0.05"/>
        <geom name="tyre_right" class="visual" type="cylinder" size="0.029 0.008" zaxis="0 1 0" material="wheel"/>
      </body>
      <site name="base" pos="0 0 0.25" size="0.01" group="4"/>
      <site name="ray_00" class="ray" pos="0.0000000000 -0.0650000000 0.25" zaxis="0.000000000000 -1.000000000000 0"/>
      <site name="ray_01" class="ray" pos="0.0000000000 0.0650000000 0.25" zaxis="0.000000000000 1.000000000000 0"/>
      <site name="ray_02" class="ray" pos="0.0564082467 -0.0322972090 0.25" zaxis="0.867819179678 -0.496880137844 0"/>
      <site name="ray_03" class="ray" pos="0.0580907294 -0.0291627701 0.25" zaxis="0.893703528658 -0.448658002117 0"/>
      <site name="ray_04" class="ray" pos="0.0595992086 -0.0259409779 0.25" zaxis="0.916910901418 -0.399091967923 0"/>
      <site name="ray_05" class="ray" pos="0.0609291659 -0.0226414828 0.25" zaxis="0.937371783199 -0.348330504066 0"/>
      <site name="ray_06" class="ray" pos="0.0620766176 -0.0192741679 0.25" zaxis="0.955024886009 -0.296525660110 0"/>
      <site name="ray_07" class="ray" pos="0.0630381266 -0.0158491197 0.25" zaxis="0.969817332206 -0.243832610931 0"/>
      <site name="ray_08" class="ray" pos="0.0638108128 -0.0123765975 0.25" zaxis="0.981704812881 -0.190409191915 0"/>
      <site name="ray_09" class="ray" pos="0.0643923618 -0.0088670027 0.25" zaxis="0.990651720587 -0.136415426176 0"/>
      <site name="ray_10" class="ray" pos="0.0647810316 -0.0053308479 0.25" zaxis="0.996631255988 -0.082013045231 0"/>
      <site name="ray_11" class="ray" pos="0.0649756580 -0.0017787253 0.25" zaxis="0.999625508141 -0.027365004550 0"/>
      <site name="ray_12" class="ray" pos="0.0649756580 0.0017787253 0.25" zaxis="0.999625508141 0.027365004550 0"/>
      <site name="ray_13" class="ray" pos="0.0647810316 0.0053308479 0.25" zaxis="0.996631255988 0.082013045231 0"/>
      <site name="ray_14" class="ray" pos="0.0643923618 0.0088670027 0.25" zaxis="0.990651720587 0.136415426176 0"/>
      <site name="ray_15" class="ray" pos="0.0638108128 0.0123765975 0.25" zaxis="0.981704812881 0.190409191915 0"/>
      <site name="ray_16" class="ray" pos="0.0630381266 0.0158491197 0.25" zaxis="0.969817332206 0.243832610931 0"/>
      <site name="ray_17" class="ray" pos="0.0620766176 0.0192741679 0.25" zaxis="0.955024886009 0.296525660110 0"/>
      <site name="ray_18" class="ray" pos="0.0609291659 0.0226414828 0.25" zaxis="0.937371783199 0.348330504066 0"/>
      <site name="ray_19" class="ray" pos="0.0595992086 0.0259409779 0.25" zaxis="0.916910901418 0.399091967923 0"/>
      <site name="ray_20" class="ray" pos="0.0580907294 0.0291627701 0.25" zaxis="0.893703528658 0.448658002117 0"/>
      <site name="ray_21" class="ray" pos="0.0564082467 0.0322972090 0.25" zaxis="0.867819179678 0.496880137844 0"/>
    </body>
  </worldbody>

  <contact>
    <exclude body1="wheel_left" body2="wheel_right"/>
  </contact>

  <actuator>
    <velocity name="wheel_left" joint="wheel_left" kv="0.053" forcerange="-0.109 0.109"/>
    <velocity name="wheel_right" joint="wheel_right" kv="0.053" forcerange="-0.109 0.109"/>
  </actuator>

  <sensor>
    <rangefinder name="ray_00" site="ray_00" cutoff="2.02"/>
    <rangefinder name="ray_01" site="ray_01" cutoff="2.02"/>
    <rangefinder name="ray_02" site="ray_02" cutoff="2.02"/>
    <rangefinder name="ray_03" site="ray_03" cutoff="2.02"/>
    <rangefinder name="ray_04" site="ray_04" cutoff="2.02"/>
    <rangefinder name="ray_05" site="ray_05" cutoff="2.02"/>
    <rangefinder name="ray_06" site="ray_06" cutoff="2.02"/>
    <rangefinder name="ray_07" site="ray_07" cutoff="2.02"/>
    <rangefinder name="ray_08" site="ray_08" cutoff="2.02"/>
    <rangefinder name="ray_09" site="ray_09" cutoff="2.02"/>
    <rangefinder name="ray_10" site="ray_10" cutoff="2.02"/>
    <rangefinder name="ray_11" site="ray_11" cutoff="2.02"/>
    <rangefinder name="ray_12" site="ray_12" cutoff="2.02"/>
    <rangefinder name="ray_13" site="ray_13" cutoff="2.02"/>
    <rangefinder name="ray_14" site="ray_14" cutoff="2.02"/>
    <rangefinder name="ray_15" site="ray_15" cutoff="2.02"/>
    <rangefinder name="ray_16" site="ray_16" cutoff="2.02"/>
    <rangefinder name="ray_17" site="ray_17" cutoff="2.02"/>
    <rangefinder name="ray_18" site="ray_18" cutoff="2.02"/>
    <rangefinder name="ray_19" site="ray_19" cutoff="2.02"/>
    <rangefinder name="ray_20" site="ray_20" cutoff="2.02"/>
    <rangefinder name="ray_21" site="ray_21" cutoff="2.02"/>
  </sensor>
</mujoco>
