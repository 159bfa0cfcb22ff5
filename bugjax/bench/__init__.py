"""Performance benchmarks of the whole sweep (issue 6), behind ``bugjax bench``.

- ``bugjax.bench.host``: what a measurement ran on (device, versions, load), peak memory, and
  the timing helper every target uses (compile apart from run, repeated to a minimum time).
- ``bugjax.bench.workload``: ``bugjax bench sweep``, a sweep config's episodes (fig11 by
  default) through the sweep engine's own MJX program, beside the engine's MuJoCo C process
  pool (and MJX on the host CPU) running a sample of the same episodes, with their agreement.
- ``bugjax.bench.scaling``: ``bugjax bench scaling``, throughput of the sweep program against
  the batch size and against the number of wall slots, for a fixed number of ticks.
- ``bugjax.bench.parts``: ``bugjax bench parts``, jitted micro-benchmarks of the parts of one
  control tick (ray cast, nearest walls, physics substeps, controller, metrics), for the profile.
- ``bugjax.bench.levers``: the physics under other settings (active walls, timestep, solver
  limits): time, probe deviation on both backends, episode parity.
- ``bugjax.bench.mujoco_loop``: the MuJoCo C episode loop, part by part.
- ``bugjax.bench.episodes``: a workload's episodes as the rollout program's arguments.
- ``bugjax.bench.targets``: the command-line options and tables.

Rates are printed and written as JSON, never asserted. Importing this package imports neither
jax nor mujoco.
"""
