"""A sweep folder's manifest: the config and its hash, the code version, the full controller
parameters and the sizes; the Ray workers check their versions against the driver's with it."""

from __future__ import annotations

import time

from bugjax._src import __version__
from bugjax._src.sweep import storage, version
from bugjax._src.sweep.config import SweepConfig


def manifest(config: SweepConfig) -> dict:
    """The sweep folder's manifest: the config and its hash, the code version, the full
    ``ControlParams`` (defaults included) and the sizes."""
    return {
        "format": storage.FORMAT,
        "name": config.name,
        "config_hash": config.hash,
        "code_version": version.code_version(),
        "control": config.control_values(),
        "config": config.to_dict(),
        "package_version": __version__,
        "n_episodes": config.n_episodes,
        "chunk_size": config.chunk_size,
        "n_chunks": None if config.auto_chunk else config.n_chunks,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def versions(config: SweepConfig) -> dict:
    """The manifest's version fields on this process (the package, and the code if recorded)."""
    return {k: v for k, v in manifest(config).items() if "version" in k}
