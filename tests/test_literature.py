"""The survey's environments (experiments/literature): they load, and Fig. 3's is a trap for Com
that Bug2 gets out of, as the paper's text says of its Fig. 3 (MuJoCo C, zero noise, in conftest's
lockstep batch)."""

from importlib import resources

import pytest

from envgen import io_json

NAMES = ("fig2_simple", "fig3_challenging", "fig4_direction")


def _arena(name):
    return io_json.loads((resources.files("bugjax.experiments") / "literature" / f"{name}.json").read_text(), name)


@pytest.mark.parametrize("name", NAMES)
def test_literature_arena_round_trips(name):
    a = _arena(name)
    assert a.seed is None and a.source.startswith("paper Fig.")
    assert io_json.loads(io_json.dumps(a)) == a


def test_fig3_traps_com_and_not_bug2(lockstep):
    a = _arena("fig3_challenging")
    com, bug2 = (r.summary for r in lockstep([(a, "com", None, 0), (a, "bug2", None, 0)], ticks=1500))
    assert not com["success"] and com["hit_count"] >= 5  # it keeps re-hitting the baffle
    assert bug2["success"]
