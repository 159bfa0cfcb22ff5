"""The before/after findings table: changed verdicts first, counts per report, bad input refused."""

import json

from conftest import lab

cf = lab("compare_findings")


def test_changed_verdicts_lead_and_counts(tmp_path):
    before = {"a": {"status": "reproduced", "evidence": "x 1"}, "b": {"status": "not reproduced", "evidence": "y 2"}}
    after = {"a": {"status": "reproduced", "evidence": "x 3"}, "b": {"status": "reproduced", "evidence": "y 4"},
             "c": {"status": "not reproduced", "evidence": "z"}}
    text = cf.table(before, after)
    assert text.splitlines()[0] == "Reproduced: 1 of 2 (before), 2 of 3 (after)."
    rows = [l for l in text.splitlines() if l.startswith("| ") and "---" not in l][1:]
    assert rows[0].startswith("| b **(changed)** | not reproduced | reproduced | y 2 | y 4 |")
    assert any(r.startswith("| c **(changed)** | absent |") for r in rows)
    assert rows[-1].startswith("| a | reproduced | reproduced |")


def test_unreadable_file_and_existing_output(tmp_path, capsys):
    good = tmp_path / "f.json"
    good.write_text(json.dumps({"a": {"status": "reproduced", "evidence": ""}}))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert cf.main([str(good), str(bad)]) == 2
    assert "bad.json: not a readable findings.json" in capsys.readouterr().out
    out = tmp_path / "t.md"
    out.write_text("keep")
    assert cf.main([str(good), str(good), "--md", str(out)]) == 2
    assert out.read_text() == "keep"
