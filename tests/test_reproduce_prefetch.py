"""``bugjax reproduce`` imports its report module in a background thread while the first launch
runs (``cli.reproduce.Prefetch``): the module it hands back is the imported one, started or not,
and an import that fails there raises where the module is used."""

from __future__ import annotations

import sys

import pytest

from bugjax._src.cli.reproduce import REPORT, Prefetch


def test_the_prefetched_module_is_the_module_started_or_not():
    started = Prefetch("colorsys")
    started.start()
    started.start()  # once
    assert started.module() is sys.modules["colorsys"]
    assert Prefetch("json").module() is sys.modules["json"]  # never started: imported where needed
    assert REPORT == "bugjax._src.report.build"


def test_a_failed_import_raises_where_the_module_is_needed():
    broken = Prefetch("bugjax._src.no_such_module")
    broken.start()
    with pytest.raises(ModuleNotFoundError):
        broken.module()
