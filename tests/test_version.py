"""The results version: one value for one code, whatever the install; refused resumes across versions."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bugjax
import envgen
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import engine, storage, toml_config, version

SCRIPT = "import bugjax; from bugjax._src.sweep import version; print(bugjax.__file__); print(version.code_version())"


@pytest.fixture()
def source_copy(tmp_path):
    """The installed ``bugjax`` and ``envgen`` packages copied into a plain source tree."""
    for package in (bugjax, envgen):
        src = Path(package.__file__).parent
        shutil.copytree(src, tmp_path / src.name, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def _version_in(tree: Path) -> str:
    """The code version a fresh interpreter computes from the source tree ``tree`` on PYTHONPATH
    (ahead of the installed package, which a check of ``bugjax.__file__`` confirms)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, cwd=tree, check=True, capture_output=True,
                         text=True, timeout=120).stdout.split()
    assert Path(out[0]).is_relative_to(tree)
    return out[1]


def test_version_is_the_same_from_the_install_and_a_source_tree(source_copy):
    # this process runs the installed package (editable in a checkout, the wheel in CI)
    assert _version_in(source_copy) == version.code_version()
    # line endings and files outside the versioned set do not count
    obs = source_copy / "bugjax" / "_src" / "control" / "obs.py"
    obs.write_bytes(obs.read_bytes().replace(b"\n", b"\r\n"))
    (source_copy / "bugjax" / "_src" / "sweep" / "extra.py").write_text("X = 1\n")
    build = source_copy / "bugjax" / "_src" / "report" / "build.py"
    build.write_text(build.read_text() + "# rewritten\n")
    assert _version_in(source_copy) == version.code_version()


@pytest.mark.parametrize("changed", ["bugjax/_src/control/params.py", "bugjax/_src/physics/mjx_backend.py",
                                     "bugjax/_src/rollout/core.py", "bugjax/_src/noise.py", "envgen/generate.py"])
def test_a_changed_source_changes_the_version(source_copy, changed):
    path = source_copy / changed
    path.write_text(path.read_text() + "# one more line\n")
    assert _version_in(source_copy) != version.code_version()


def test_a_new_module_in_a_versioned_package_changes_the_version(source_copy):
    (source_copy / "bugjax" / "_src" / "physics" / "wheels.py").write_text("RADIUS = 0.03\n")
    assert _version_in(source_copy) != version.code_version()


TINY = {"name": "v", "algorithms": ["com"], "time_limit": 1.0, "arenas": {"seeds": [0]}}


def _folder_with_chunk(root: Path, config, chunk_version: str) -> Path:
    """A sweep folder of ``config`` whose one chunk claims ``chunk_version`` (no compute)."""
    storage.create(root, engine.manifest(config))
    columns = {f.name: np.zeros(1, dtype=object if str(f.type) == "string" else None) for f in storage.SCHEMA}
    strings = [f.name for f in storage.SCHEMA if str(f.type) == "string"]
    columns.update({k: np.array([""], dtype=object) for k in strings})
    columns["success"] = columns["unstable"] = columns["overflow"] = np.zeros(1, bool)
    storage.write_chunk(root, 0, columns, {"config_hash": config.hash, "code_version": chunk_version})
    return root


def test_resume_over_another_code_version_is_refused(tmp_path, monkeypatch):
    config = toml_config.parse(TINY)
    folder = _folder_with_chunk(tmp_path / "sweep", config, version.code_version())
    assert storage.check(folder, engine.manifest(config)) == "resume"
    assert storage.chunk_done(folder, 0, config.hash, 1, version.code_version())
    before = (folder / storage.MANIFEST).read_text()
    monkeypatch.setattr(version, "code_version", lambda: "0123456789abcdef")
    old = storage.read_manifest(folder)["code_version"]
    with pytest.raises(BugjaxError, match=rf"^{folder} holds results of code version {old}, this code is version "
                                          r"0123456789abcdef .*pass --force to replace them$"):
        engine.run(config, folder, progress=False)
    assert (folder / storage.MANIFEST).read_text() == before
    assert not storage.chunk_done(folder, 0, config.hash, 1, "0123456789abcdef")
    assert storage.check(folder, engine.manifest(config), force=True) == "replace"


def test_a_chunk_of_another_version_under_a_matching_manifest_is_refused(tmp_path):
    config = toml_config.parse(TINY)
    folder = _folder_with_chunk(tmp_path / "sweep", config, "fedcba9876543210")
    with pytest.raises(BugjaxError, match=rf"code version fedcba9876543210, this code is version "
                                          rf"{version.code_version()}"):
        storage.check(folder, engine.manifest(config))


def test_manifest_records_the_version_and_every_controller_value():
    from bugjax._src.control import ControlParams

    config = toml_config.parse({**TINY, "control": {"d_ref": 0.45}})
    m = engine.manifest(config)
    assert m["code_version"] == version.code_version() and len(m["code_version"]) == 16
    assert m["control"]["d_ref"] == 0.45 and m["control"]["t_d"] == ControlParams().t_d
    assert m["config"]["control"] == m["control"] and m["config"]["control_overrides"] == {"d_ref": 0.45}


def test_config_hash_and_version_are_the_same_in_another_process(tmp_path):
    config = toml_config.load("fig11_odometry")
    script = ("from bugjax._src.sweep import engine, toml_config; "
              "m = engine.manifest(toml_config.load('fig11_odometry')); "
              "print(m['config_hash'], m['code_version'])")
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True,
                         timeout=300, cwd=tmp_path).stdout.split()  # outside the checkout: the installed package
    assert out == [config.hash, version.code_version()]
