<!--
FootBot-like differential-drive robot (DESIGN.md section 3), planar variant.

Base: slide x, slide y, hinge yaw at the body origin (z = 0 on the floor). The only collider is a
sphere of the body radius centred at wall mid-height (walls are 0.5 m high, so z = 0.25): against
vertical walls its footprint is the body cylinder's, and MJX has no cylinder-box collision. The body
cylinder, chassis and wheels are visual only (contype/conaffinity 0, group 1).

Drive: three velocity actuators on the body-frame site "base" (site transmission, gear in the site
frame): "forward" = v along the heading, "lateral" = 0 (no-slip), "yaw" = omega. bugjax.physics
writes ctrl = (v, 0, omega) after bugjax.robot.clip_command. Gains give a 10 ms velocity time
constant (kv = mass / 0.01 for the slides, izz / 0.01 for yaw); the implicitfast integrator treats
the actuator damping implicitly, so this stays stable at the chosen timestep. "lateral" is a stiff
damper, not a constraint: on an arc the robot slips sideways at v omega 10 ms (at most 3 mm/s, the
velocity turns 0.5 deg off the heading; the circle keeps radius v / omega). The damping is
isotropic, so a robot pushing into a frictionless wall slides along it with the wall-parallel part
of its commanded velocity.

Sensing: 22 rangefinders on sites at z = 0.25 in the order of bugjax.robot.RAY_ANGLES (0: right
-90 deg, 1: left +90 deg, 2..21: front wedge over [-0.52, +0.52] rad, right to left), ray along the
site z-axis. The sites sit on a ring 2 cm inside the body perimeter (radius 0.065 m) on the ray's own
bearing, so the ray crosses the perimeter exactly 2 cm after its origin: bugjax.physics reports
(reading - 0.02 m) clamped to [0, 2], the distance from the perimeter with a 2 m range (hence the
2.02 m cutoff). The inset keeps every ray origin outside the walls while the robot presses into
one (peak penetration < 4 mm at full speed): a ray starting inside a box would read the distance to
the box's far face instead of 0. MuJoCo reports -1 for no hit; bugjax.physics reads it as 2 m.
Rangefinders ignore the robot's own body.

Walls: arenas add <geom class="wall" type="box" .../> to the worldbody (envgen.mjcf.arena_to_mjcf).
Walls and collider are frictionless (condim 1). The "wall" material is needed anyway: MJX
rangefinders crash on a model without any material.

Timestep: 0.01 s, 10 substeps per 0.1 s control tick (bugjax.physics.timing documents the
measurement). Solver: at most 4 Newton iterations of 4 line-search steps. The one frictionless
condim-1 contact converges within that (the wall probe and 64 fig11 episodes x 600 ticks are
bit-identical to MuJoCo's default 100/50 in the levers table of `bugjax bench parts`), and MJX pays every
line-search step under vmap whether it converged or not: the limit cuts its physics by ~35 %.
max_geom_pairs / max_contact_points bound MJX's contact work (bugjax.physics
overrides them to its number of active wall slots).
-->
<mujoco model="footbot">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" integrator="implicitfast" iterations="4" ls_iterations="4"/>

  <custom>
    <numeric name="max_geom_pairs" data="8"/>
    <numeric name="max_contact_points" data="8"/>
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
  </default>

  <worldbody>
    <body name="robot" pos="0 0 0">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0.15" mass="1.8" diaginertia="0.0065 0.0065 0.0065"/>
      <geom name="collider" type="sphere" size="0.085" pos="0 0 0.25" condim="1"
            contype="1" conaffinity="1" rgba="0 0 0 0" group="3"/>
      <geom name="body" class="visual" type="cylinder" size="0.085 0.075" pos="0 0 0.25"
            material="robot"/>
      <geom name="chassis" class="visual" type="cylinder" size="0.06 0.0825" pos="0 0 0.0925"
            material="robot"/>
      <geom name="wheel_left" class="visual" type="cylinder" size="0.029 0.008" pos="0 0.07 0.029"
            zaxis="0 1 0" material="wheel"/>
      <geom name="wheel_right" class="visual" type="cylinder" size="0.029 0.008" pos="0 -0.07 0.029"
            zaxis="0 1 0" material="wheel"/>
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

  <actuator>
    <velocity name="forward" site="base" gear="1 0 0 0 0 0" kv="180"/>
    <velocity name="lateral" site="base" gear="0 1 0 0 0 0" kv="180"/>
    <velocity name="yaw" site="base" gear="0 0 0 0 0 1" kv="0.65"/>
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
