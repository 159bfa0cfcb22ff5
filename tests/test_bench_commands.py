"""``bugjax bench targets`` reads the phases the commands print: the engine's phase line and the
report's, summed over the sweeps of one process."""

from bugjax._src.bench import commands
from bugjax._src.cli.sweep import phases_line


def test_the_printed_phase_lines_read_back():
    fig11 = {"setup": 0.04, "arenas": 1.9, "sizing": 12.3, "program": 0.5, "compile": 0.0, "chunks": 16.1,
             "write": 0.2, "trajectories": 0.7}
    union = {"setup": 0.1, "arenas": 3.0, "chunks": 20.0}
    stderr = "\n".join([
        "device: NVIDIA H100 80GB HBM3",
        phases_line("fig11_odometry", 31.7, fig11),
        "fig13_recognition: ran 2200 episodes in 3 chunks in 5.0 s",
        phases_line("reproduce", 3.5, {"arenas": 2.5, "program": 1.0}, "before the sweeps"),
        phases_line("union of fig13_recognition, fig14_distance", 24.0, union),
        "wrote out/report/report.md in 4.2 s",
    ])
    got = commands.phases(stderr)
    assert set(got) == set(fig11) | {"report"}
    before = {"arenas": 2.5, "program": 1.0}
    for name in fig11:
        assert abs(got[name] - fig11[name] - union.get(name, 0.0) - before.get(name, 0.0)) < 0.051, name  # to 0.1 s
    assert got["report"] == 4.2
