"""`bugjax bench parts --levers`: what other physics settings would save, and what they would cost.

Each lever is a set of ``mjx_backend.build`` arguments (contact candidates) and MJCF
``<option>`` attributes (timestep, constraint-solver limits). For each, on the profile's
snapshot (``bugjax.bench.parts.snapshot``):

* time: the ``physics`` part (nearest walls + substeps, replaying the snapshot's commands)
  under the lever, all levers compiled first and raced against each other;
* probe: the largest distance between the scripted wall probe (``bugjax.physics.timing.SCRIPT``
  in its ``ROOM``: a full-speed hit, a slide along the wall, a corner turn) run with the lever
  and with the shipped settings, on MuJoCo C (float64) and on MJX;
* parity (``parity_ticks``): the snapshot's episodes run that many ticks from the start under
  the lever; how many keep the shipped settings' metrics, and how many bit for bit.

The first lever is the shipped model. Nothing here changes the shipped physics: a lever is
only measured; taking one is a change of ``models/footbot.xml`` or ``bugjax.physics``. Taken so
far (measured bit-identical): the solver limits and the fewest exact nearest walls.
"""

from __future__ import annotations

import re

import numpy as np

from bugjax.bench import host, parts

# (name, build_kwargs, MJCF <option> attributes). The first is the shipped model; the
# session-1 model (8 walls, MuJoCo's default Newton 100/50) is kept as the reference the shipped
# one was measured against.
LEVERS = (
    ("shipped (auto walls, 10 x 0.01 s, Newton 4/4)", {}, ""),
    ("8 active walls", {"active_walls": 8}, ""),
    ("16 active walls", {"active_walls": 16}, ""),
    ("timestep 0.02 s (5 substeps)", {}, 'timestep="0.02"'),
    ("solver Newton 100/50 (MuJoCo default)", {}, 'iterations="100" ls_iterations="50"'),
    ("8 walls + Newton 100/50 (before the levers)", {"active_walls": 8}, 'iterations="100" ls_iterations="50"'),
)


def with_option(xml: str, option: str) -> str:
    """``xml`` with the attributes of ``option`` (e.g. ``ls_iterations="8" timestep="0.02"``) set
    in its ``<option>``, replacing the model's own values of them."""
    start = xml.index("<option ")
    end = xml.index(">", start)
    tag = xml[start:end]
    for name, value in re.findall(r'(\w+)="([^"]*)"', option):
        attr = f'{name}="{value}"'
        if re.search(rf'\b{name}="[^"]*"', tag):
            tag = re.sub(rf'\b{name}="[^"]*"', attr, tag, count=1)
        else:
            tag = tag.replace("<option ", f"<option {attr} ", 1)
    return xml[:start] + tag + xml[end:]


def _probe_arena():
    from envgen.arena import from_boxes

    from bugjax.physics import timing

    return from_boxes(timing.ROOM, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)


def probe_deviation(option: str) -> float:
    """Largest distance (m) between MuJoCo C's probe run with ``option`` and with the shipped model."""
    from envgen.mjcf import arena_to_mjcf

    from bugjax.physics import timing
    from bugjax.physics.mujoco_backend import Episode

    xml = arena_to_mjcf(_probe_arena())
    ref = Episode(xml).run(timing.SCRIPT)[0]
    other = Episode(with_option(xml, option)).run(timing.SCRIPT)[0]
    return float(np.max(np.hypot(*(other[:, :2] - ref[:, :2]).T)))


def mjx_probe(option: str, **build_kwargs) -> np.ndarray:
    """MJX poses (T+1, 3) of the probe with ``option`` and ``build_kwargs``."""
    import jax

    from bugjax.physics import mjx_backend as P
    from bugjax.physics import model as robot_model
    from bugjax.physics import timing

    batch = P.build([_probe_arena()], robot_xml=with_option(robot_model.robot_xml(), option), **build_kwargs)
    model = P.select_arena(batch, 0)
    return np.asarray(jax.jit(lambda m: P.scripted(m, timing.SCRIPT)[0])(model))


def lever_rows(config, snap, k: int, levers=LEVERS, parity_ticks: int = 0, report=None) -> list[dict]:
    """One row per lever (see the module docstring); ``relative`` is the time over the first's."""
    import jax

    from bugjax.bench import workload
    from bugjax.errors import BugjaxError
    from bugjax.physics import mjx_backend as P
    from bugjax.physics import model as robot_model
    from bugjax.rollout import mjx as R
    from bugjax.sweep import arenas as arena_io

    data, _, _ = snap.carry
    b = len(snap.ep[0])
    rows, entries, substeps, reference, mjx_ref = [], {}, {}, None, None
    for name, kwargs, option in levers:
        row = {"lever": name, "option": option, **kwargs, "batch": b, "ticks": k}
        try:
            arenas = R.prepare(arena_io.arenas(config), robot_xml=with_option(robot_model.robot_xml(), option),
                               **kwargs)
        except BugjaxError as exc:  # e.g. too few active walls for some arena's crowded corner
            rows.append({**row, "skipped": str(exc)})
            continue

        def start(ep, q, v, commands):
            d = P.reset(P.select_arena(arenas.model, ep[0]))
            return d.replace(qpos=q, qvel=v), commands

        carry = jax.jit(jax.vmap(start))(snap.ep, data.qpos, data.qvel, snap.commands)
        entries[name] = (parts.programs(arenas, k)["physics"][1], (snap.ep, carry))
        substeps[name] = arenas.model.substeps
        poses = mjx_probe(option, **kwargs)
        mjx_ref = poses if mjx_ref is None else mjx_ref
        row.update(probe_deviation_m=probe_deviation(option) if option else 0.0,
                   mjx_probe_deviation_m=float(np.max(np.hypot(*(poses[:, :2] - mjx_ref[:, :2]).T))))
        if parity_ticks:
            cols = parts.episode_metrics(arenas, snap.args, parity_ticks)
            reference = cols if reference is None else reference
            a = workload.agreement(reference, cols, np.arange(b))
            row["parity"] = {"ticks": parity_ticks, **{key: a[key] for key in (
                "episodes", "same_success", "same", "identical", "max_path_rel")}}
        rows.append(row)
    raced = parts.raced(entries, b, k)
    for row in rows:
        if row["lever"] in raced:
            row.update(substeps=substeps[row["lever"]], **raced[row["lever"]])
            if report:
                report(row)
    base = next((r["us_per_episode_tick"] for r in rows if "seconds" in r), None)
    for r in rows:
        if "seconds" in r and base:
            r["relative"] = r["us_per_episode_tick"] / base
    return rows
