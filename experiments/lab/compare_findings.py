"""The paper's findings in two reports side by side: which verdicts changed, with both numbers.

    python experiments/lab/compare_findings.py BEFORE/findings.json AFTER/findings.json [--md FILE]

Each report's ``findings.json`` (``bugjax report``) maps a finding id to its verdict and the
evidence; the table lists every id of either report, the changed verdicts first.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from bugjax._src.errors import BugjaxError


def _load(path: str) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise BugjaxError(f"{path}: not a readable findings.json ({e})") from None


def table(before: dict, after: dict, names=("before", "after")) -> str:
    """A markdown table of the findings of both reports, changed verdicts first."""
    ids = list(before) + [k for k in after if k not in before]
    missing = {"status": "absent", "evidence": ""}
    rows = [(k, before.get(k, missing), after.get(k, missing)) for k in ids]
    rows.sort(key=lambda r: r[1]["status"] == r[2]["status"])
    counts = [sum(r[i]["status"] == "reproduced" for r in rows) for i in (1, 2)]
    out = [f"Reproduced: {counts[0]} of {sum(r[1]['status'] != 'absent' for r in rows)} ({names[0]}), "
           f"{counts[1]} of {sum(r[2]['status'] != 'absent' for r in rows)} ({names[1]}).", "",
           f"| finding | {names[0]} | {names[1]} | {names[0]}: numbers | {names[1]}: numbers |",
           "|---|---|---|---|---|"]
    for k, b, a in rows:
        mark = "" if b["status"] == a["status"] else " **(changed)**"
        out.append(f"| {k}{mark} | {b['status']} | {a['status']} | {b['evidence']} | {a['evidence']} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--names", nargs=2, default=("before", "after"))
    ap.add_argument("--md", help="write the table here (refused if it exists)")
    a = ap.parse_args(argv)
    try:
        text = table(_load(a.before), _load(a.after), tuple(a.names))
        if a.md:
            if Path(a.md).exists():
                raise BugjaxError(f"{a.md} exists; remove it or choose another --md")
            Path(a.md).write_text(text)
    except BugjaxError as e:
        print(f"error: {e}")
        return 2
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
