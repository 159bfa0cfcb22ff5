"""The sweep's arenas generated in parallel worker processes are the ones generated here."""

from __future__ import annotations

import numpy as np

from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import toml_config


def test_parallel_generation_gives_the_serial_arenas_in_config_order():
    from envgen import ArenaSpec
    from envgen.generate import generate

    config = toml_config.parse({"name": "par", "algorithms": ["com"], "arenas": {"seeds": [7, 3, 11, 5]}},
                               source="par.toml")
    got = arena_io.arenas(config, workers=2, parallel_from=1)
    assert [a.seed for a in got] == [7, 3, 11, 5]
    for a in got:
        want = generate(ArenaSpec.from_dict(dict(config.spec)), a.seed)
        np.testing.assert_array_equal(a.walls, want.walls)
        np.testing.assert_array_equal(a.start, want.start)
        np.testing.assert_array_equal(a.target, want.target)
    assert arena_io.arenas(config)[2] is got[2]  # built once per process
