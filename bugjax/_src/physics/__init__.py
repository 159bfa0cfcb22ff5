"""Physics backends of the robot: batched MJX (pure JAX) and MuJoCo C (one episode, CPU).

- ``bugjax._src.physics.mjx_backend``: ``build(arenas)`` -> batched ``ArenaModel``;
  ``select_arena(batch, idx)``, ``reset(model)``, ``observe(model, data)``,
  ``tick(model, data, command)``, ``sense``, ``pose``, ``scripted`` (module docstring: the sweep
  pattern of vmap over episodes and scan over ticks).
- ``bugjax._src.physics.mujoco_backend``: ``Episode(mjcf)`` / ``Episode.from_arena(arena)`` with
  ``tick(command)``, ``observe()``, ``model``, ``data``; pausable after every tick.
- ``bugjax._src.physics.model``: the robot MJCF with wall slots, index layout, timing constants.
- ``bugjax._src.physics.rays``: the hand-written 2-D ray cast (default rangefinder path).
- ``bugjax._src.physics.crossings``: walls (solid stretches of the union of the arena's shapes)
  crossed by the robot-target segment (NLOS ranging).
- ``bugjax._src.physics.walls``: arena walls as slot arrays, nearest-wall capacity check.
- ``bugjax._src.physics.timing``: the timestep measurement.

Both backends share the tick structure: the command (v, omega) is clipped by
``bugjax._src.robot.clip_command`` and held for one 0.1 s control tick of ``substeps`` physics steps
(0.01 s x 10); ``observe`` returns the ground-truth pose (x, y, yaw) and the 22 rangefinder
ranges (from the body perimeter, 2 m cap, no hit = 2 m) of the current state. Importing this
package does not import jax or mujoco; import the submodule you need.
"""
