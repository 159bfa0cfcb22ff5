"""Every tutorial's code runs: the fenced blocks of docs/**/*.md and README.md, page by page.

Each page runs in a fresh temporary working folder, its blocks in document order:

- ```` ```python ```` blocks are executed in one namespace per page;
- a block with a ``title="NAME"`` (```` ```toml title="tiny.toml" ````, the Material theme shows the
  title) is written to the file ``NAME`` instead of being run: the configs and plug-ins the
  following commands use;
- ```` ```bash ```` blocks whose first line starts with ``bugjax `` run line by line as
  subprocesses (the venv's ``bugjax`` first on PATH); other bash blocks (installs) are shown only;
- a block right after ``<!-- skip: REASON -->`` is skipped (a full study sweep, a GPU, Ray, a
  display), and the reason is reported; keep that set small;
- a block right after ``<!-- needs: MODULE -->`` runs where ``MODULE`` (an optional extra) is
  installed and is skipped, with that reason, where it is not.

Every tutorial must run at least one block. Blocks are sized for a 2-core CPU: short episodes,
sweeps of a few arenas.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md")) + [ROOT / "README.md"]
TUTORIALS = sorted((DOCS / "tutorials").glob("*.md"))
FENCE = re.compile(r"^(?P<fence>```+)(?P<info>[^`]*)$")
SKIP = re.compile(r"^<!--\s*skip:\s*(?P<reason>.+?)\s*-->\s*$")
NEEDS = re.compile(r"^<!--\s*needs:\s*(?P<module>[\w.]+)\s*-->\s*$")
TITLE = re.compile(r"""\btitle=(["'])(?P<title>[^"']+)\1""")
MAX_SKIPPED = 8  # across all pages


@dataclass
class Block:
    lang: str
    title: str
    code: str
    line: int  # 1-based line of the opening fence
    skip: str  # the skip reason, "" if it runs
    needs: str = ""  # the optional module it needs, "" if none

    @property
    def kind(self) -> str:
        """``file``, ``python``, ``bugjax`` or ``shown`` (not run)."""
        if self.title:
            return "file"
        if self.lang == "python":
            return "python"
        if self.lang in ("bash", "sh", "shell", "console") and self.code.lstrip().startswith("bugjax "):
            return "bugjax"
        return "shown"


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a Markdown page, each with its skip marker."""
    lines = page.read_text().splitlines()
    out, i, last = [], 0, ""
    while i < len(lines):
        m = FENCE.match(lines[i].strip())
        if not m:
            if lines[i].strip():
                last = lines[i].strip()
            i += 1
            continue
        info, start, indent = m.group("info").strip(), i, len(lines[i]) - len(lines[i].lstrip())
        body, i = [], i + 1
        while i < len(lines) and lines[i].strip() != m.group("fence"):
            body.append(lines[i][indent:])
            i += 1
        title = TITLE.search(info)
        skip, needs = SKIP.match(last), NEEDS.match(last)
        out.append(Block(lang=info.split()[0] if info else "", title=title.group("title") if title else "",
                         code="\n".join(body) + "\n", line=start + 1, skip=skip.group("reason") if skip else "",
                         needs=needs.group("module") if needs else ""))
        last, i = "", i + 1
    return out


def _commands(code: str) -> list[list[str]]:
    """The commands of a bash block: one per line (``\\`` continues a line), comments dropped."""
    joined = re.sub(r"\\\n", " ", code)
    return [args for line in joined.splitlines() if (args := shlex.split(line, comments=True))]


def _env() -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["MPLBACKEND"] = "Agg"
    return env


def _name(page: Path) -> str:
    return str(page.relative_to(ROOT))


# Pages whose code runs sweeps and episodes for a minute or more on 2 cores: run with -m slow (.ci/run
# runs them), so the default suite stays within its time.
SLOW_PAGES = ("README.md", "own-algorithm.md", "reproduce.md", "debug-episode.md")


@pytest.mark.parametrize("page", [pytest.param(p, marks=pytest.mark.slow) if p.name in SLOW_PAGES else p
                                  for p in PAGES], ids=_name)
def test_page_code_runs(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {"__name__": "__docs__"}
    env = _env()
    for b in blocks(page):
        where = f"{_name(page)}:{b.line}"
        if b.skip:
            print(f"skipped {where}: {b.skip}")
            continue
        if b.needs and importlib.util.find_spec(b.needs) is None:
            print(f"skipped {where}: {b.needs} is not installed")
            continue
        if b.kind == "file":
            path = tmp_path / b.title
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(b.code)
        elif b.kind == "python":
            exec(compile(b.code, where, "exec"), namespace)
        elif b.kind == "bugjax":
            for args in _commands(b.code):
                assert args[0] == "bugjax", f"{where}: a bugjax block runs bugjax commands only, got {args[0]!r}"
                done = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
                assert done.returncode == 0, (f"{where}: `{shlex.join(args)}` exited {done.returncode}\n"
                                              f"{done.stdout[-2000:]}\n{done.stderr[-4000:]}")


@pytest.mark.parametrize("page", TUTORIALS, ids=_name)
def test_every_tutorial_runs_code(page):
    run = [b for b in blocks(page) if not b.skip and b.kind in ("python", "bugjax")]
    assert run, f"{_name(page)} runs none of its code blocks"


def test_skipped_blocks_are_few_and_say_why():
    skipped = [(p, b) for p in PAGES for b in blocks(p) if b.skip]
    assert len(skipped) <= MAX_SKIPPED, [f"{_name(p)}:{b.line} {b.skip}" for p, b in skipped]


def test_no_bugjax_command_is_left_out_unmarked():
    # a bash block that is only shown (it starts with an install) may not hide bugjax commands
    for p in PAGES:
        for b in blocks(p):
            if b.kind == "shown" and b.lang == "bash" and not b.skip:
                assert not re.search(r"^bugjax ", b.code, re.M), f"{_name(p)}:{b.line}: run it or mark it skip"
