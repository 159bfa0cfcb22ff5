"""`bugjax arena`: generate arenas (or import a ROS map) and write MJCF, PNG, JSON and a mesh.

For each seed S..S+N-1 (or for the imported map) it writes ``DIR/arena-<name>.xml`` (MuJoCo
model with the robot at the start), ``.png`` (top-down grid with start and target), ``.json``
(the arena, reloadable with ``envgen.io_json.load``) and, with ``--mesh``, the walls as
``.obj``/``.stl``/``.glb``. Existing files are never overwritten without ``--force``; if any
output exists, nothing is written.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import mujoco
from tqdm import tqdm

from bugjax._src import limits
from bugjax._src.errors import BugjaxError
from bugjax._src.limits import SEED_MAX  # as the sweep configs' seeds
from envgen import io_json, mesh, mjcf, png
from envgen.generate import generate
from envgen.rosmap import load_map
from envgen.spec import MAX_COUNTS, MAX_LENGTH, ArenaSpec

PROGRESS_MIN = 20  # show a progress bar from this many arenas on
# Most arenas per call: each takes 0.2-0.6 s (the MJCF load check included) and 20 kB of files
# on the 2-core development machine, so this bound is about an hour and 0.2 GB; larger sets
# belong in a sweep config, which generates its arenas as it needs them.
MAX_COUNT = 10_000


def register(p):
    p.description = ("Generate indoor arenas (McGuire et al. 2019, Appendix B) or import a ROS "
                     "map_server map, and write arena-<name>.xml/.png/.json (and a wall mesh).")
    p.add_argument("--seed", type=int, help="first generator seed (non-negative)")
    p.add_argument("--count", type=int, default=1, help="number of arenas, seeds S..S+N-1 (default 1)")
    p.add_argument("--size", type=float, default=None,
                   help="arena side in metres (default 14; start and target scale with it)")
    p.add_argument("--from-map", metavar="MAP.yaml", help="import a ROS map_server map instead")
    p.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"), help="robot start (m)")
    p.add_argument("--target", type=float, nargs=2, metavar=("X", "Y"), help="target (m)")
    p.add_argument("--heading", type=float, help="start heading (rad, counter-clockwise from +x)")
    p.add_argument("--max-walls", type=int, help="most wall boxes allowed (default 96)")
    add_obstacle_options(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    p.add_argument("--mesh", choices=("obj", "stl", "glb"), help="also write the walls as a mesh")
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.set_defaults(func=run)


def add_obstacle_options(p) -> None:
    """The free-standing obstacle options of a generated arena (``bugjax arena``, ``bugjax episode``)."""
    p.add_argument("--boxes", type=int, default=0, metavar="N",
                   help="furniture boxes per arena, placed in the rooms (default 0, the study's)")
    p.add_argument("--pillars", type=int, default=0, metavar="N", help="round pillars per arena (default 0)")
    p.add_argument("--obstacle-yaw", default="axis", metavar="RULE",
                   help="axis (boxes axis-aligned; default) or any (each box at a uniform random yaw)")


def obstacle_spec(spec, args):
    """``spec`` with the obstacle options of ``args`` (validated by ArenaSpec: one-line errors)."""

    limits.bound(args.boxes, "--boxes", limits.MAX_OBSTACLES, lo=0)
    limits.bound(args.pillars, "--pillars", limits.MAX_OBSTACLES, lo=0)
    return dataclasses.replace(spec, boxes=args.boxes, pillars=args.pillars, obstacle_yaw=args.obstacle_yaw)


def _jobs(args):
    """(name, make_arena) pairs for the requested arenas, after checking the arguments."""

    if (args.seed is None) == (args.from_map is None):
        raise BugjaxError("give either --seed S (generate) or --from-map MAP.yaml (import), not both or neither")
    if args.max_walls is not None and not 1 <= args.max_walls <= MAX_COUNTS["max_walls"]:
        raise BugjaxError(f"--max-walls must be in [1, {MAX_COUNTS['max_walls']}], got {args.max_walls}")
    if args.from_map is not None:
        if args.count != 1 or args.size is not None or args.boxes or args.pillars:
            raise BugjaxError("--count, --size, --boxes and --pillars apply to generated arenas, not to --from-map")
        path = Path(args.from_map)
        return [(f"arena-{path.stem}", lambda: load_map(path, args.start, args.target, args.heading,
                                                         max_walls=args.max_walls))]
    if not 0 <= args.seed <= SEED_MAX:
        raise BugjaxError(f"--seed must be in [0, {SEED_MAX}], got {args.seed}")
    if not 1 <= args.count <= MAX_COUNT:
        raise BugjaxError(f"--count must be in [1, {MAX_COUNT}], got {args.count}; "
                          "generate more arenas through a sweep config")
    if args.seed + args.count - 1 > SEED_MAX:
        raise BugjaxError(f"--seed {args.seed} --count {args.count} passes the largest seed {SEED_MAX}")
    spec = ArenaSpec()
    if args.size is not None:
        if not 0 < args.size <= MAX_LENGTH:
            raise BugjaxError(f"--size must be in (0, {MAX_LENGTH:g}] m, got {args.size:g}")
        spec = spec.with_size(args.size)
    changes = {k: v for k, v in (("start", args.start), ("target", args.target),
                                 ("heading", args.heading), ("max_walls", args.max_walls)) if v is not None}
    spec = obstacle_spec(dataclasses.replace(spec, **changes), args)
    spec.check_generator()
    return [(f"arena-{s}", lambda s=s: generate(spec, s)) for s in range(args.seed, args.seed + args.count)]


def run(args) -> int:
    jobs = _jobs(args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise BugjaxError(f"--out {out} exists and is not a folder; choose another path")
    suffixes = [".xml", ".png", ".json"] + ([f".{args.mesh}"] if args.mesh else [])
    if not args.force and out.is_dir():
        existing = [out / (name + suf) for name, _ in jobs for suf in suffixes if (out / (name + suf)).exists()]
        if existing:
            more = f" and {len(existing) - 1} more" if len(existing) > 1 else ""
            raise BugjaxError(f"{existing[0]}{more} already exist; pass --force to overwrite "
                              "or choose another --out (nothing was written)")

    out.mkdir(parents=True, exist_ok=True)
    walls = []
    bar = tqdm(jobs, desc="arenas", unit="arena", disable=len(jobs) < PROGRESS_MIN, file=sys.stderr)
    for name, make in bar:
        arena = make()
        xml = mjcf.arena_to_mjcf(arena)
        try:
            mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else "unknown error"
            raise BugjaxError(f"{name}: MJCF does not load in MuJoCo: {first}") from None
        files = {".xml": xml.encode("utf-8"), ".png": png.png_bytes(arena)}
        if args.mesh:
            files[f".{args.mesh}"] = mesh.mesh_bytes(arena, args.mesh)
        files[".json"] = io_json.dumps(arena).encode("utf-8")
        for suffix, data in files.items():
            io_json.write_bytes_atomic(out / (name + suffix), data)
        walls.append(len(arena.walls))
    kinds = " ".join(suffixes)
    if len(jobs) == 1:
        print(f"wrote {out / jobs[0][0]}{{{','.join(suffixes)}}} ({walls[0]} wall boxes, "
              f"optimal path {arena.optimal_length:.2f} m)")
    else:
        print(f"wrote {len(jobs)} arenas to {out}/ ({jobs[0][0]} .. {jobs[-1][0]}, {kinds}); "
              f"wall boxes mean {sum(walls) / len(walls):.1f}, max {max(walls)}")
    return 0
