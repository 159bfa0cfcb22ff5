"""Single-episode debugging outputs: per-tick table, transition log, top-down plot, video, viewer.

``bugjax._src.episode.run.run_episode_to(...)`` runs one episode (MuJoCo C or MJX) and writes, into a
fresh output folder, ``trajectory.csv``, ``summary.json``, ``trajectory.png``,
``transitions.log`` and optionally an MP4 video; ``bugjax episode`` is its CLI.
"""
