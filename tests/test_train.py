"""Training: the tutorial's CPU example learns, resumes, and its policy runs in a sweep.

The example of ``docs/tutorials/learned.md`` (its ``tiny_train.toml`` and ``tiny_vs_bugs.toml``
blocks, as written there) runs through the CLI: 6 generations, then ``--resume`` to its 10.
Noise is off and every generation uses all its arenas, so each generation scores the same
episodes: the best fitness of the last generation must beat the initial population's best, a
check that fails if the fitness, the strategy or the weights' path to the episodes break. The
checkpoint then runs beside Com and I-Bug in ``bugjax sweep``. About 2.5 minutes on 2 cores.
"""

import csv
import json
import re
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from bugjax._src.cli import main
from bugjax._src.control import checkpoint

pytest.importorskip("evosax")
PAGE = Path(__file__).parent.parent / "docs" / "tutorials" / "learned.md"


def _block(title: str) -> str:
    m = re.search(rf'```toml title="{re.escape(title)}"\n(.*?)```', PAGE.read_text(), re.DOTALL)
    assert m, f"{PAGE.name} has no {title} block"
    return m.group(1)


@pytest.mark.slow
def test_the_tutorial_training_learns_resumes_and_runs_beside_the_bugs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("tiny_train.toml", "tiny_vs_bugs.toml"):
        (tmp_path / name).write_text(_block(name))
    assert main(["train", "tiny_train.toml", "--out", "tiny_run", "--generations", "6", "--quiet"]) == 0
    with open("tiny_run/log.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 6
    assert main(["train", "tiny_train.toml", "--out", "tiny_run", "--resume", "--quiet"]) == 0
    with open("tiny_run/log.csv") as fh:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    assert [int(r["generation"]) for r in rows] == list(range(10))
    assert rows[-1]["best"] > rows[0]["best"], rows
    summary = json.loads(Path("tiny_run/train.json").read_text())
    assert summary["episodes"] == 10 * 13 * 3 and summary["config"]["strategy"] == "open_es"
    ckpt = checkpoint.load("tiny_run/policy.npz")
    assert (ckpt.architecture, ckpt.hidden, ckpt.progress["generation"]) == ("gru", 8, 9)
    assert Path("tiny_run/learning_curve.png").stat().st_size > 0
    assert main(["sweep", "tiny_vs_bugs.toml", "--set", "policy.checkpoint=tiny_run/policy.npz",
                 "--out", "tiny_sweep", "--quiet"]) == 0
    table = pq.read_table("tiny_sweep/episodes.parquet").to_pandas()
    assert sorted(table.algorithm.unique()) == ["com", "ibug", "policy"] and len(table) == 9
