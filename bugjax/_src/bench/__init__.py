"""Performance benchmarks behind ``bugjax bench`` (rates printed and written as JSON, never asserted).

- ``bugjax._src.bench.host``: the one timing helper (compile apart from run, repeated to a minimum
  time; ``race`` for parts timed against each other), the one device describer (device,
  versions, load, peak memory) and the one default batch list.
- ``bugjax._src.bench.workload``: ``bugjax bench sweep``, a sweep config's episodes (fig11 by
  default) through the sweep engine's own backends: the MJX program, the MuJoCo C workers and
  MJX on the host CPU, with their agreement.
- ``bugjax._src.bench.scaling``: ``bugjax bench scaling``, the episode program against the batch
  size and the number of wall slots.
- ``bugjax._src.bench.parts``: ``bugjax bench parts``, what each part of one control tick costs.
- ``bugjax._src.bench.physics``: ``bugjax bench physics``, physics and sensing alone on both backends.
- ``bugjax._src.bench.targets``: the command-line options and tables.

Importing this package imports neither jax nor mujoco.
"""
