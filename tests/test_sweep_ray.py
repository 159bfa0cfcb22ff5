"""The Ray backend on a local two-CPU cluster: its table equals the local engine's, also when
a worker is killed mid-run, and it runs only where the versions and the backend agree.

The local reference runs in a subprocess that fills a persistent compilation cache; the Ray
workers read it, so the module pays for one compile.
"""

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import textwrap

import pandas as pd
import pytest
import ray

from bugjax._src import __version__
from bugjax._src.cli import main
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import engine, ray_backend, storage, toml_config

TINY = """
name = "raytiny"
algorithms = ["com", "bug2"]
time_limit = 8.0
chunk_size = 2

[arenas]
seeds = [0, 1, 2, 3]
"""


def _cache_env(root) -> dict:
    return {"JAX_COMPILATION_CACHE_DIR": str(root / "jax-cache"), "JAX_PLATFORMS": "cpu"}


def _run_local(root, toml: str, out: str) -> None:
    """The local engine in a subprocess (the installed package), filling the compilation cache."""
    script = textwrap.dedent(f"""
        from bugjax._src.sweep import engine, toml_config
        engine.run(toml_config.load({str(root / toml)!r}), {str(root / out)!r}, progress=False)
    """)
    env = {**os.environ, **_cache_env(root)}
    subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=900, cwd=root)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    root = tmp_path_factory.mktemp("ray")
    (root / "tiny.toml").write_text(TINY)
    _run_local(root, "tiny.toml", "local")
    here = os.getcwd()
    os.chdir(root)  # the workers start outside the checkout: they import the installed package
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
                 runtime_env={"env_vars": _cache_env(root)})
        yield root, toml_config.load(root / "tiny.toml")
    finally:
        ray.shutdown()
        os.chdir(here)


@pytest.mark.slow  # a local Ray cluster: about a minute on 2 cores; .ci/run runs it
def test_ray_table_equals_the_local_engine(cluster):
    root, config = cluster
    assert config.n_chunks == 4
    run = engine.run(config, root / "ray", progress=False, ray="auto")
    assert sorted(run.ran_chunks) == [0, 1, 2, 3]
    pd.testing.assert_frame_equal(storage.read_episodes(root / "ray"), storage.read_episodes(root / "local"),
                                  check_exact=True)
    assert storage.read_manifest(root / "ray")["config_hash"] == config.hash
    assert {i["device"] for i in storage.chunk_info(root / "ray")} == {"Ray, 2 workers of 1 x cpu (1 nodes)"}


@pytest.mark.slow  # a local Ray cluster: about a minute on 2 cores; .ci/run runs it
def test_killed_worker_loses_only_its_chunk(cluster, monkeypatch):
    """Resume a folder holding chunk 0; the worker handed chunk 2 is SIGKILLed at once."""
    root, config = cluster
    out = root / "killed"
    (out / storage.EPISODES).mkdir(parents=True)
    shutil.copy(root / "local" / storage.MANIFEST, out / storage.MANIFEST)
    shutil.copy(storage.chunk_path(root / "local", 0), storage.chunk_path(out, 0))
    killed, handed, final = [], [], []
    submit, close = ray_backend.RayBackend._submit, ray_backend.RayBackend.close

    def submit_and_kill(self, worker, index):
        handed.append(index)
        pid = ray.get(worker.info.remote())["pid"]
        ref = submit(self, worker, index)
        if index == 2 and not killed:
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
        return ref

    def close_and_look(self):
        final.extend(ray.get(w.info.remote())["pid"] for w in self.workers)
        close(self)

    monkeypatch.setattr(ray_backend.RayBackend, "_submit", submit_and_kill)
    monkeypatch.setattr(ray_backend.RayBackend, "close", close_and_look)
    assert main(["sweep", str(root / "tiny.toml"), "--out", str(out), "--ray", "auto", "--quiet"]) == 0
    assert sorted(handed) == [1, 2, 3]  # chunk 0 resumed; Ray, not the driver, ran chunk 2 again
    assert len(killed) == 1 and killed[0] not in final and len(final) == 2  # a new process took over
    pd.testing.assert_frame_equal(storage.read_episodes(out), storage.read_episodes(root / "local"),
                                  check_exact=True)


@pytest.mark.slow  # a local Ray cluster: about a minute on 2 cores; .ci/run runs it
def test_version_mismatch_and_mujoco_are_refused_before_writing(cluster, monkeypatch, capsys):
    root, config = cluster
    mujoco = root / "mujoco"
    assert main(["sweep", str(root / "tiny.toml"), "--out", str(mujoco), "--ray", "auto", "--backend", "mujoco",
                 "--quiet"]) == 2
    assert "--ray runs the mjx backend" in capsys.readouterr().err and not mujoco.exists()
    monkeypatch.setattr(ray_backend, "versions", lambda config: {"package_version": "0.0.0"})
    with pytest.raises(BugjaxError, match=rf"runs \{{.*'code_version': '\w+'.*'package_version': '{re.escape(__version__)}'.*install the same"):
        engine.run(config, root / "mixed", devices=1, progress=False, ray="auto")
    assert not (root / "mixed").exists()


def test_an_address_where_nothing_listens_fails_fast():
    with socket.socket() as listening:
        listening.bind(("127.0.0.1", 0))
        listening.listen()
        ray_backend._check_reachable(f"127.0.0.1:{listening.getsockname()[1]}")
        with socket.socket() as closed:
            closed.bind(("127.0.0.1", 0))
            port = closed.getsockname()[1]
    with pytest.raises(BugjaxError, match=rf"--ray ray://127.0.0.1:{port}: nothing answers there"):
        ray_backend._check_reachable(f"ray://127.0.0.1:{port}")


@pytest.mark.slow
def test_ray_trajectories_equal_the_local_engine(cluster):
    """The trajectory subset is recorded by the worker that runs its chunk, in the chunk's program."""
    root, _ = cluster
    (root / "traj.toml").write_text(TINY + '[trajectories]\narenas = [1]\nalgorithms = ["bug2"]\nevery = 1\n')
    _run_local(root, "traj.toml", "traj_local")
    engine.run(toml_config.load(root / "traj.toml"), root / "traj_ray", progress=False, ray="auto")
    local, remote = (pd.read_parquet(root / d / storage.TRAJECTORIES) for d in ("traj_local", "traj_ray"))
    assert local["episode"].nunique() == 1 and len(local) > 10
    pd.testing.assert_frame_equal(remote, local, check_exact=True)


def test_a_worker_turns_the_compile_cache_on_in_its_own_folder_unless_the_driver_runs_without(tmp_path, monkeypatch):
    """In process, no cluster: what a worker does with the cache before its first compile."""
    from bugjax._src import compile_cache
    from bugjax._src.sweep import arenas as arena_io

    (tmp_path / "tiny.toml").write_text(TINY)
    config = toml_config.load(tmp_path / "tiny.toml")
    arenas = arena_io.arenas(config, progress=False)
    monkeypatch.delenv(compile_cache.JAX_ENV, raising=False)
    monkeypatch.setenv(compile_cache.ENV, str(tmp_path / "node"))
    try:
        assert ray_backend.ChunkWorker(config, arenas, cache=True).info()["compile_cache"] == str(tmp_path / "node")
        assert (tmp_path / "node").is_dir()
        assert ray_backend.ChunkWorker(config, arenas, cache=False).info()["compile_cache"] is None
        monkeypatch.setenv(compile_cache.JAX_ENV, str(tmp_path / "cluster"))  # the cluster's runtime_env names one
        assert ray_backend.ChunkWorker(config, arenas).info()["compile_cache"] == str(tmp_path / "cluster")
    finally:
        compile_cache.disable()


def test_without_ray_bugjax_imports_and_ray_is_one_line(tmp_path):
    """Ray is an optional extra: an install without it imports and runs everything else, and
    ``--ray`` says what to install (ray's import is blocked in a fresh interpreter)."""
    code = ("import sys; sys.modules['ray'] = None; import bugjax; from bugjax._src.cli import main; "
            "sys.exit(main(['sweep', 'quick', '--out', sys.argv[1], '--ray', 'auto']))")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "out")], capture_output=True, text=True,
                         timeout=300, cwd=tmp_path)  # outside the checkout: the installed package
    assert out.returncode == 2, out.stderr
    assert out.stderr.strip().splitlines() == ["bugjax sweep: error: --ray needs Ray: pip install 'bugjax[ray]'"]
    assert not (tmp_path / "out").exists()
