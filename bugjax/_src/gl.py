"""The OpenGL backend MuJoCo loads on import (``MUJOCO_GL``), checked before anything imports it.

An unavailable backend (e.g. osmesa without libosmesa) makes ``import mujoco`` raise deep in
whatever imported it first; ``bugjax`` checks it first of all, so the console script can say so in
one line (exit status 2) and a Python user gets a ``BugjaxError``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from bugjax._src.errors import BugjaxError


def check_backend() -> None:
    gl = os.environ.get("MUJOCO_GL")
    if not gl:
        return
    try:
        import mujoco  # noqa: F401  (the import itself is the check)
    except Exception as exc:  # noqa: BLE001 - any backend load failure is the same user problem
        message = (f"MuJoCo cannot load the OpenGL backend MUJOCO_GL={gl} ({type(exc).__name__}); use "
                   "MUJOCO_GL=egl (GPU or Mesa EGL), install OSMesa (apt-get install libosmesa6) for "
                   "MUJOCO_GL=osmesa, or unset MUJOCO_GL")
        if sys.argv[0] == "-m" or Path(sys.argv[0]).name in ("bugjax", "__main__.py"):  # the console script: one line, exit 2
            print(f"bugjax: error: {message}", file=sys.stderr)
            raise SystemExit(2) from None
        raise BugjaxError(message) from None
