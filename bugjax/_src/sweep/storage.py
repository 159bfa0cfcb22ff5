"""Sweep results on disk: a manifest and a Parquet dataset written chunk by chunk.

Layout of a sweep folder ``DIR``::

    DIR/manifest.json                       the validated config, its hash, code version, sizes
    DIR/episodes.parquet/part-00000.parquet one file per chunk, one row per episode
    DIR/trajectories.parquet                optional per-tick trajectories of the chosen subset

``DIR/episodes.parquet`` is a Parquet dataset directory: ``pandas.read_parquet`` and
``pyarrow.parquet.read_table`` read it as one table. Every file is written to a hidden
temporary name in the same folder and renamed into place (atomic on POSIX), so an
interrupted run leaves only whole chunks; hidden names are ignored by Parquet readers.
A chunk counts as done when its file exists, carries the current config hash and code version
and has the expected number of rows; resuming skips done chunks. A folder holding another
config's results, or results of another code version (``bugjax._src.sweep.version``), is refused
with both hashes or versions named, unless ``force``, which clears them first (only once the new
sweep's arenas are built, so a bad config never costs old results).

Readers (``read_manifest``, ``read_episodes``, ``chunk_info``; ``bugjax report``) turn a bad file
into one line naming it and the fix, and never touch the other files: a missing manifest, one that
is not JSON or not a bugjax manifest, a sweep or chunk of another table format (``FORMAT``, also in
each chunk's metadata), a chunk that is corrupt (``bugjax sweep`` on the folder recomputes just
it) or that is not a bugjax episode table.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from bugjax._src.errors import BugjaxError
from bugjax._src.sweep.config import DEFAULT_FP_MODEL
from bugjax._src.sweep.version import UNVERSIONED

FORMAT = 1
MANIFEST = "manifest.json"
EPISODES = "episodes.parquet"
TRAJECTORIES = "trajectories.parquet"

NOISE_COLUMNS = ("odometry_sigma", "p_fp", "p_fn", "distance_sigma")
# Wheeled-robot columns and the defaults that tables written before them are read with.
WHEEL_DEFAULTS = {"robot": "planar", "wheel_radius_mismatch": 0.0, "wheel_base_error": 0.0, "encoder_ticks": 0.0,
                  "calibration_sigma": 0.0, "floor_friction": 1.0}
# Sensor-noise columns (range noise, NLOS, the aliasing scale), likewise defaulted for older tables.
SENSOR_DEFAULTS = {"range_sigma": 0.0, "range_dropout": 0.0, "range_spurious": 0.0, "nlos_bias": 0.0,
                   "nlos_sigma": 0.0, "alias_scale": 0.1}
# The second length metric's columns (bugjax._src.metrics.LENGTH_METRICS), NaN in older tables.
LENGTH_DEFAULTS = {c: float("nan") for c in ("normalised_length_bugjax", "study_path_length", "study_length",
                                              "study_optimal_length", "normalised_length_study",
                                              "normalised_length_study_path")}
DEFAULTED = {**WHEEL_DEFAULTS, **SENSOR_DEFAULTS, **LENGTH_DEFAULTS, "params": "{}"}  # params: no algorithm parameters
METRIC_COLUMNS = (
    ("success", pa.bool_()),
    ("time_to_goal", pa.float64()),  # s; NaN when the goal was not reached
    ("path_length", pa.float64()),  # m, ground truth, until success or timeout
    ("optimal_length", pa.float64()),  # m, 8-connected grid shortest path
    ("normalised_length", pa.float64()),  # the config's length metric (bugjax._src.metrics.LENGTH_METRICS)
    ("normalised_length_bugjax", pa.float64()),  # path / optimal_length; null in older tables
    ("study_path_length", pa.float64()),  # m, the study's logged path (until the last tick outside 1 m)
    ("study_length", pa.float64()),  # m, that plus the closest approach to the target
    ("study_optimal_length", pa.float64()),  # m, the study's unpadded A* between its fixed pixels
    ("normalised_length_study", pa.float64()),  # study_length / study_optimal_length
    ("normalised_length_study_path", pa.float64()),  # study_path_length / study_optimal_length
    ("hit_count", pa.int32()),
    ("collision_count", pa.int32()),
    ("final_distance", pa.float64()),  # m to the target at the end of the episode
    ("unstable", pa.bool_()),  # NaN state or physics instability seen
    ("ticks", pa.int32()),  # control ticks run (until success or the time limit)
    ("overflow", pa.bool_()),  # the hit-point memory overflowed
    ("stopped", pa.bool_()),  # the controller gave up (Bug1: target unreachable); null in older tables
)
SCHEMA = pa.schema(
    [
        ("config_hash", pa.string()),
        ("code_version", pa.string()),  # bugjax._src.sweep.version; absent from older tables: "unversioned"
        ("control", pa.string()),  # JSON of every ControlParams value the episode ran with
        ("package_version", pa.string()),
        ("sweep", pa.string()),
        ("backend", pa.string()),
        ("chunk", pa.int32()),
        ("episode", pa.int64()),  # position in the flattened sweep
        ("arena_index", pa.int32()),  # position in the config's arena list
        ("arena_seed", pa.int64()),  # null for arenas read from files
        ("arena_file", pa.string()),  # "" for generated arenas
        ("algorithm", pa.string()),
        ("odometry_model", pa.string()),
        ("fp_model", pa.string()),  # absent from tables written before it existed: read as "tick"
        *[(c, pa.float64()) for c in NOISE_COLUMNS],
        ("robot", pa.string()),
        *[(c, pa.float64()) for c in list(WHEEL_DEFAULTS)[1:]],
        *[(c, pa.float64()) for c in SENSOR_DEFAULTS],
        ("params", pa.string()),  # JSON of the algorithm's own parameters ({"radius": 2.0}); older: "{}"
        ("seed", pa.int64()),  # episode seed
        *METRIC_COLUMNS,
    ]
)


def _atomic_write(path: Path, write) -> None:
    """Call ``write(tmp_path)`` then rename the temporary file onto ``path``."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(path: Path, obj) -> None:
    _atomic_write(path, lambda tmp: Path(tmp).write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n"))


def config_name(root: Path) -> str:
    """The config name in ``root``'s manifest if it is readable, else ``CONFIG`` (for messages)."""
    try:
        name = json.loads((Path(root) / MANIFEST).read_text()).get("name")
    except (OSError, ValueError, AttributeError):
        return "CONFIG"
    return name if isinstance(name, str) and name else "CONFIG"


def _rerun(root: Path, force: bool = False) -> str:
    return f"run 'bugjax sweep {config_name(root)} --out {root}{' --force' if force else ''}'"


def read_manifest(root: Path) -> dict:
    """``root``'s manifest; a missing one, one that is not JSON or not a bugjax manifest, and one of
    another format version are each a one-line BugjaxError naming the file."""
    path = Path(root) / MANIFEST
    try:
        manifest = json.loads(path.read_text())
    except FileNotFoundError:
        raise BugjaxError(f"{root}: no {MANIFEST}; run `bugjax sweep CONFIG --out {root}` first") from None
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise BugjaxError(f"{path}: unreadable manifest ({why}); rerun `bugjax sweep CONFIG --out {root} --force` "
                          "or choose another folder") from None
    except json.JSONDecodeError as exc:
        raise BugjaxError(f"{path}: not JSON ({exc.msg} at line {exc.lineno}), so not a bugjax sweep manifest; "
                          f"rerun `bugjax sweep CONFIG --out {root} --force` or choose another folder") from None
    if not isinstance(manifest, dict) or "config_hash" not in manifest or "format" not in manifest:
        raise BugjaxError(f"{path}: not a bugjax sweep manifest; choose another folder, or rerun "
                          f"`bugjax sweep CONFIG --out {root} --force`")
    if manifest["format"] != FORMAT:
        raise BugjaxError(f"{path}: a sweep of table format {manifest['format']!r}, this bugjax reads format "
                          f"{FORMAT}; rerun `bugjax sweep {config_name(root)} --out {root} --force` with this "
                          "version")
    missing = [k for k in ("name", "n_episodes") if k not in manifest]
    if missing:
        raise BugjaxError(f"{path}: manifest lacks {', '.join(missing)}; rerun `bugjax sweep CONFIG --out {root} "
                          "--force`")
    return manifest


def _chunk_metadata(root: Path, path: Path) -> dict:
    """The key-value metadata of chunk ``path``; a corrupt chunk, a table that is not a bugjax
    episode table and one of another format version are each a one-line BugjaxError naming it."""
    try:
        kv = pq.read_metadata(path).metadata or {}
    except (OSError, pa.ArrowException) as exc:
        raise BugjaxError(f"{path} is corrupt ({_reason(exc)}): {_rerun(root)} to recompute it "
                          "(the other chunks are kept)") from None
    if b"config_hash" not in kv:
        raise BugjaxError(f"{path} is not a bugjax episode table (no config hash in its metadata); move it out "
                          f"of {path.parent}")
    fmt = kv.get(b"format", str(FORMAT).encode()).decode()
    if fmt != str(FORMAT):
        raise BugjaxError(f"{path} is a table of format {fmt}, this bugjax reads format {FORMAT}; "
                          f"{_rerun(root, force=True)} with this version")
    return kv


def _reason(exc: BaseException) -> str:
    """The first sentence of ``exc``'s message (pyarrow's run on to a second)."""
    text = str(exc).strip().splitlines()
    return text[0].split(". ")[0].rstrip(".") if text else type(exc).__name__


def chunk_path(root: Path, index: int) -> Path:
    return Path(root) / EPISODES / f"part-{index:05d}.parquet"


def _versions(root: Path, manifest: dict) -> set[str]:
    """The code versions of the manifest and of every chunk on disk (old ones: ``unversioned``)."""
    found = {manifest.get("code_version", UNVERSIONED)}
    for path in sorted((Path(root) / EPISODES).glob("part-*.parquet")):
        try:
            kv = pq.read_metadata(path).metadata or {}
        except (OSError, pa.ArrowException):
            continue  # an unreadable chunk is not done and runs again
        found.add(kv.get(b"code_version", UNVERSIONED.encode()).decode())
    return found


def check(root: Path, manifest: dict, force: bool = False) -> str:
    """What writing ``manifest``'s sweep into ``root`` means, without writing anything.

    ``"new"`` (no results there), ``"resume"`` (results of the same config hash and code version,
    and the same chunk size unless the manifest's is ``"auto"``) or ``"replace"`` (another config's or code version's results, or files that are not a sweep,
    and ``force``); without ``force`` the last case raises a BugjaxError naming both hashes or
    both code versions.
    """
    root = Path(root)
    if not any((root / name).exists() for name in (MANIFEST, EPISODES, TRAJECTORIES)):
        return "new"
    try:
        old = read_manifest(root)
        if old["config_hash"] != manifest["config_hash"]:
            why = f"holds results of another config (hash {old['config_hash']}, this one {manifest['config_hash']})"
        elif others := sorted(_versions(root, old) - {manifest.get("code_version", UNVERSIONED)}):
            why = (f"holds results of code version {', '.join(others)}, this code is version "
                   f"{manifest.get('code_version', UNVERSIONED)} (the controller, rollout, physics or generator "
                   "changed)")
        else:
            # "auto" resumes with the chunk size on disk (the engine reads it from the manifest)
            if manifest.get("chunk_size") not in ("auto", old.get("chunk_size")):
                raise BugjaxError(
                    f"{root} was run with chunk_size {old.get('chunk_size')}, this run asks for "
                    f"{manifest.get('chunk_size')}; pass --chunk-size {old.get('chunk_size')} to resume or --force "
                    "to start over")
            return "resume"
    except BugjaxError as exc:
        why = f"is not a resumable sweep ({exc})"
    if not force:
        raise BugjaxError(f"{root} {why}; choose another --out or pass --force to replace them")
    return "replace"


def create(root: Path, manifest: dict, replace: bool = False) -> None:
    """Start a sweep folder: remove an old sweep's files when ``replace``, write the manifest."""
    root = Path(root)
    if replace:
        for p in (root / MANIFEST, root / EPISODES, root / TRAJECTORIES):
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
    (root / EPISODES).mkdir(parents=True, exist_ok=True)
    write_json(root / MANIFEST, manifest)


def prepare(root: Path, manifest: dict, force: bool = False) -> str:
    """:func:`check`, then :func:`create` unless resuming; returns the check's answer."""
    status = check(root, manifest, force)
    if status != "resume":
        create(root, manifest, replace=status == "replace")
    return status


def chunk_done(root: Path, index: int, config_hash: str, n_rows: int, code_version: str) -> bool:
    """Whether chunk ``index`` is on disk, whole, and from this config and code version."""
    path = chunk_path(root, index)
    if not path.exists():
        return False
    try:
        meta = pq.read_metadata(path)
    except (OSError, pa.ArrowException):
        return False
    kv = meta.metadata or {}
    return (meta.num_rows == n_rows and kv.get(b"config_hash", b"").decode() == config_hash
            and kv.get(b"code_version", b"").decode() == code_version)


def write_chunk(root: Path, index: int, columns: dict[str, np.ndarray], info: dict) -> Path:
    """Write one chunk's rows (``columns`` as in :data:`SCHEMA`) atomically; ``info`` goes in its metadata.
    The wheeled-robot, sensor-noise and second length-metric columns may be left out: they are then
    the defaults."""
    n = len(next(iter(columns.values()))) if columns else 0
    columns = {**{k: np.full(n, v, dtype=object if isinstance(v, str) else np.float64)
                  for k, v in DEFAULTED.items() if k not in columns}, **columns}
    missing = [f.name for f in SCHEMA if f.name not in columns]
    if missing:
        raise ValueError(f"chunk {index} lacks columns {missing}")
    arrays = [pa.array(columns[f.name], type=f.type, from_pandas=True) for f in SCHEMA]
    meta = {"format": str(FORMAT), **{k: (v if isinstance(v, str) else json.dumps(v)) for k, v in info.items()}}
    table = pa.Table.from_arrays(arrays, schema=SCHEMA.with_metadata(meta))
    path = chunk_path(root, index)
    _atomic_write(path, lambda tmp: pq.write_table(table, tmp, compression="zstd"))
    return path


def chunk_info(root: Path) -> list[dict]:
    """The ``info`` metadata of every chunk on disk, in chunk order."""
    out = []
    for path in sorted((Path(root) / EPISODES).glob("part-*.parquet")):
        kv = _chunk_metadata(root, path)
        out.append({k.decode(): v.decode() for k, v in kv.items() if not k.startswith(b"ARROW")})
    return out


TRAJECTORY_SCHEMA = pa.schema(
    [
        ("episode", pa.int64()),
        ("tick", pa.int32()),
        ("x", pa.float32()), ("y", pa.float32()), ("yaw", pa.float32()),  # ground truth
        ("est_x", pa.float32()), ("est_y", pa.float32()),  # odometry estimate
        ("distance", pa.float32()),  # measured distance to the target
        ("mode", pa.int32()), ("wf_mode", pa.int32()), ("side", pa.int32()), ("event", pa.int32()),
    ]
)


def trajectories_done(root: Path, trajectory_hash: str) -> bool:
    path = Path(root) / TRAJECTORIES
    try:
        kv = pq.read_metadata(path).metadata or {}
    except (OSError, pa.ArrowException):
        return False
    return kv.get(b"trajectory_hash", b"").decode() == trajectory_hash


def write_trajectories(root: Path, columns: dict[str, np.ndarray], info: dict) -> Path:
    """Write the long-format trajectory table (one row per recorded tick) atomically."""
    arrays = [pa.array(columns[f.name], type=f.type) for f in TRAJECTORY_SCHEMA]
    table = pa.Table.from_arrays(arrays, schema=TRAJECTORY_SCHEMA.with_metadata(info))
    path = Path(root) / TRAJECTORIES
    _atomic_write(path, lambda tmp: pq.write_table(table, tmp, compression="zstd"))
    return path


def read_episodes(root: Path):
    """All episode rows of the sweep in ``root`` as a pandas DataFrame, ordered by episode.

    Chunks written before a column existed read it as null; ``fp_model`` then becomes its
    default ``"tick"``, the only model there was, and ``code_version`` becomes ``"unversioned"``
    (a version of its own: ``bugjax report`` does not mix it with versioned tables).
    """
    folder = Path(root) / EPISODES
    if not folder.is_dir() or not any(folder.glob("part-*.parquet")):
        raise BugjaxError(f"{root}: no episode results yet; run `bugjax sweep CONFIG --out {root}`")
    tables = []
    for path in sorted(folder.glob("part-*.parquet")):  # one by one: a bad chunk is named, the others kept
        _chunk_metadata(root, path)
        try:
            tables.append(pq.read_table(path, schema=SCHEMA))
        except (OSError, pa.ArrowException) as exc:
            raise BugjaxError(f"{path} is corrupt or not of this table's schema ({_reason(exc)}): {_rerun(root)} "
                              "to recompute it (the other chunks are kept)") from None
    df = pa.concat_tables(tables).to_pandas()
    df["fp_model"] = df["fp_model"].fillna(DEFAULT_FP_MODEL)
    df["code_version"] = df["code_version"].fillna(UNVERSIONED)
    df["control"] = df["control"].fillna("")
    df["stopped"] = df["stopped"].fillna(False).astype(bool)
    for column, default in DEFAULTED.items():
        df[column] = df[column].fillna(default)
    return df.sort_values("episode", kind="stable").reset_index(drop=True)
