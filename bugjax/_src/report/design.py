"""The study's design size: 200 arenas per noise level, one episode seed each (paper section 5.1).

An odometry study whose rows hold more gets the report's precision section, and the paper's own
study wins over a larger one where the report picks the result that stands for a study.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

STUDY_ARENAS = 200  # section 5.1: 200 generated environments
STUDY_SEEDS = 1  # "each BA will have one chance to navigate through the same environment"


def cells(axis: str) -> list[str]:
    return ["arena_index", "algorithm", axis]


def seeds_per_cell(rows: pd.DataFrame, axis: str) -> int:
    """The most episode seeds any (arena, algorithm, level) holds."""
    return int(rows.groupby(cells(axis))["seed"].nunique().max()) if len(rows) else 0


def exceeds(rows: pd.DataFrame, axis: str) -> bool:
    """Whether an odometry study's rows hold more than the study's design."""
    return rows["arena_index"].nunique() > STUDY_ARENAS or seeds_per_cell(rows, axis) > STUDY_SEEDS


def first_seed(rows: pd.DataFrame, axis: str) -> pd.DataFrame:
    """Each (arena, algorithm, level) cell's smallest episode seed: the study's one run per arena."""
    return rows[rows["seed"] == rows.groupby(cells(axis))["seed"].transform("min")]


def study_subset(rows: pd.DataFrame, axis: str) -> pd.DataFrame:
    """The study-sized part of ``rows``: the first 200 arena indices, each cell's smallest seed."""
    first = np.sort(rows["arena_index"].unique())[:STUDY_ARENAS]
    return first_seed(rows[rows["arena_index"].isin(first)], axis)
