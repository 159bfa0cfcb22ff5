"""`bugjax explore` in a real browser (Debian's chromium + chromium-driver through Selenium).

A tiny MuJoCo C sweep (2 small arenas, com1 and wf, two odometry levels) is made by the module;
the test starts `bugjax explore` on it, filters the episode table, opens the paired view (com1
succeeded, wf failed), clicks a pair, waits for both replays and checks that each drawn true
path ends where the table row's final distance says and that the success labels match the rows.
A screenshot goes to the test's tmp folder (and to $BUGJAX_SCREENSHOT, the README's image, if set).
Marked slow: the sweep and the replays' compiles take minutes on a 2-core CPU.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

import bugjax
from bugjax._src.sweep import storage

pytestmark = pytest.mark.slow
CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver") or "/usr/bin/chromedriver"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--window-size=1500,1100")
CONFIG = """name = "tiny"
algorithms = ["com1", "wf"]
time_limit = 40.0
backend = "mujoco"
chunk_size = 8
[arenas]
seeds = [0, 1]
sizes = [8.0]
[noise]
odometry_sigma = [0.0, 0.1]
[episodes]
seeds = [0]
"""

webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (pip install '.[test]')")
if CHROMIUM is None or not Path(DRIVER).exists():
    pytest.skip("no browser: apt-get install chromium chromium-driver", allow_module_level=True)
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("explore")
    (root / "tiny.toml").write_text(CONFIG)
    bugjax.sweep(root / "tiny.toml", out=root / "tiny", progress=False)
    return root / "tiny"


@pytest.fixture(scope="module")
def server(sweep, tmp_path_factory):
    port = _free_port()
    exe = Path(sys.executable).with_name("bugjax")
    log = open(tmp_path_factory.mktemp("server") / "stderr.txt", "w+")  # a file: a full pipe would block it
    # a checkout edited while the test runs changes the code version; the page still opens
    proc = subprocess.Popen([str(exe), "explore", str(sweep), "--no-browser", "--port", str(port),
                             "--allow-other-versions"], stderr=log, text=True)
    url = f"http://127.0.0.1:{port}/"
    for _ in range(1200):  # the first import of jax and dash takes minutes on a busy 2-core machine
        try:
            urllib.request.urlopen(url, timeout=2)
            break
        except OSError:
            if proc.poll() is not None:
                log.seek(0)
                raise AssertionError(log.read())
            time.sleep(0.5)
    yield url
    proc.terminate()
    proc.wait(timeout=30)
    log.close()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    options = webdriver.ChromeOptions()
    for flag in (*FLAGS, f"--user-data-dir={tmp_path_factory.mktemp('chromium')}"):
        options.add_argument(flag)
    options.binary_location = CHROMIUM
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield driver
    driver.quit()


def _tab(driver, name: str) -> None:
    """Click the tab ``name`` once Dash has drawn it (the page renders in the browser, after load)."""
    xpath = f"//div[contains(@class, 'tab') and normalize-space()='{name}']"
    WebDriverWait(driver, 60).until(lambda d: d.find_element(By.XPATH, xpath)).click()


def _drawn_end(driver, panel: str):
    """The last point of the drawn true path and the target, read from the traces Plotly drew
    (``_fullData``: arrays decoded from their base64 form; None while the panel has none)."""
    data = driver.execute_script(
        f"const g = document.querySelector('#replay-{panel}-graph .js-plotly-plot'); if (!g || !g._fullData) return [];"
        "return g._fullData.map(t => ({meta: t.meta || '', x: Array.from(t.x || []), y: Array.from(t.y || []),"
        " text: t.text || ''}))")
    path = next((t for t in data if t["meta"] == "true-path-all"), None)
    marks = next((t for t in data if list(t["text"]) == ["S", "T"]), None)
    if path is None or marks is None or not path["x"]:
        return None
    return path["x"][-1], path["y"][-1], marks["x"][1], marks["y"][1]


def test_filter_pair_replay(server, sweep, browser, tmp_path):
    rows = storage.read_episodes(sweep).set_index("episode")
    wait = WebDriverWait(browser, 30)
    browser.get(server)
    _tab(browser, "Episodes")
    box = wait.until(lambda d: d.find_element(By.CSS_SELECTOR, ".ag-floating-filter[col-id='algorithm'] input"))
    box.send_keys("com1", Keys.ENTER)
    expected = f"{int((rows['algorithm'] == 'com1').sum())} episodes match"
    wait.until(lambda d: d.find_element(By.ID, "episodes-count").text == expected)
    _tab(browser, "Paired")
    pairs = rows.reset_index()
    ok = pairs[(pairs["algorithm"] == "com1") & pairs["success"]]
    bad = pairs[(pairs["algorithm"] == "wf") & ~pairs["success"]]
    joined = ok.merge(bad, on=["arena_index", "odometry_sigma", "seed"], suffixes=("_a", "_b"))
    assert len(joined), "the tiny sweep has no com1-succeeded, wf-failed pair"
    wait.until(lambda d: d.find_element(By.ID, "paired-count").text.startswith(f"{len(joined)} pairs"))
    cell = wait.until(lambda d: d.find_element(By.CSS_SELECTOR, "#paired-grid .ag-row[row-index='0'] .ag-cell"))
    cell.click()
    slow = WebDriverWait(browser, 900)
    for panel in ("a", "b"):
        slow.until(lambda d: d.find_element(By.ID, f"replay-{panel}-success").text in ("success", "failed"))
    title = browser.find_element(By.ID, "replay-a-title").text
    episodes = {"a": int(joined.iloc[0]["episode_a"]), "b": int(joined.iloc[0]["episode_b"])}
    assert f"episode {episodes['a']}:" in title
    for panel, episode in episodes.items():
        row = rows.loc[episode]
        x, y, tx, ty = slow.until(lambda d: _drawn_end(d, panel))
        assert math.isclose(math.hypot(x - tx, y - ty), row["final_distance"], abs_tol=0.02)
        label = browser.find_element(By.ID, f"replay-{panel}-success").text
        assert label == ("success" if row["success"] else "failed")
        assert browser.find_element(By.ID, f"replay-{panel}-warning").text == ""  # MuJoCo C both ways: exact
    assert (sweep / "replays" / f"episode-{episodes['a']:06d}" / "trajectory.csv").is_file()
    assert sorted(p.name for p in sweep.iterdir()) == ["episodes.parquet", "manifest.json", "replays"]
    browser.save_screenshot(str(tmp_path / "explorer.png"))
    if os.environ.get("BUGJAX_SCREENSHOT"):
        shutil.copy(tmp_path / "explorer.png", os.environ["BUGJAX_SCREENSHOT"])
    summary = json.loads((sweep / "replays" / f"episode-{episodes['b']:06d}" / "summary.json").read_text())
    assert summary["episode"] == episodes["b"]
