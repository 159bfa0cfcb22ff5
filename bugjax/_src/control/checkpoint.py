"""A learned policy on disk: its weights, architecture, observation spec and training config.

A checkpoint is one ``.npz`` file (numpy, no pickles): the weight arrays by name and ``meta``,
a JSON string with ``format``, ``architecture``, ``hidden``, ``observation`` (the
``network.OBS_SPEC`` it was trained with), ``training`` (the training config, as it was read)
and ``progress`` (generation, fitness). ``load`` refuses, in one line, a file that is not
one, an observation spec other than this code's, and weights that do not fit the architecture.
It is written to a temporary file and renamed, so a failed write leaves no half file.
"""

from __future__ import annotations

import dataclasses
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from bugjax._src.control import network
from bugjax._src.errors import BugjaxError

FORMAT = "bugjax-policy/1"


@dataclasses.dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint: ``weights`` {name: float32 array}, ``architecture``, ``hidden``,
    ``observation`` (spec), ``training`` (config dict) and ``progress`` (dict)."""

    weights: dict
    architecture: str
    hidden: int
    observation: dict
    training: dict
    progress: dict

    @property
    def n_weights(self) -> int:
        return int(sum(np.size(w) for w in self.weights.values()))


def save(path, weights: dict, training: dict, progress: dict | None = None) -> Path:
    """Write ``weights`` (architecture read from them) with ``training`` and ``progress`` to ``path``."""
    path = Path(path)
    arch, hidden = network.describe(weights)
    meta = {"format": FORMAT, "architecture": arch, "hidden": hidden, "observation": network.OBS_SPEC,
            "training": training, "progress": dict(progress or {})}
    arrays = {k: np.asarray(v, np.float32) for k, v in weights.items()}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        np.savez(fh, meta=np.asarray(json.dumps(meta, sort_keys=True, default=str)), **arrays)
    os.replace(tmp, path)
    return path


def load(path) -> Checkpoint:
    """The checkpoint at ``path``; a one-line BugjaxError if it is unreadable or does not match
    this code's observation spec or its own architecture."""
    path = Path(path)
    where = f"policy checkpoint {path}"
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            weights = {k: np.asarray(data[k], np.float32) for k in data.files if k != "meta"}
    except FileNotFoundError:
        raise BugjaxError(f"{where}: no such file") from None
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        raise BugjaxError(f"{where}: not a bugjax policy checkpoint ({type(exc).__name__})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise BugjaxError(f"{where}: format {meta.get('format') if isinstance(meta, dict) else None!r}, "
                          f"expected {FORMAT!r}")
    if meta.get("observation") != network.OBS_SPEC:
        raise BugjaxError(f"{where}: observation spec {meta.get('observation')} differs from this bugjax's "
                          f"{network.OBS_SPEC}; retrain the policy")
    arch, hidden = meta.get("architecture"), meta.get("hidden")
    try:
        network.check_architecture(arch, hidden)
    except BugjaxError as exc:
        raise BugjaxError(f"{where}: {exc}") from None
    want = network.shapes(arch, hidden)
    got = {k: tuple(v.shape) for k, v in weights.items()}
    if got != want:
        raise BugjaxError(f"{where}: weights {got} do not fit a {arch} of {hidden} units {want}")
    if not all(np.all(np.isfinite(v)) for v in weights.values()):
        raise BugjaxError(f"{where}: weights are not all finite")
    return Checkpoint(weights=weights, architecture=arch, hidden=hidden, observation=meta["observation"],
                      training=dict(meta.get("training") or {}), progress=dict(meta.get("progress") or {}))
