"""The post step's pandas- and scipy-free pieces against independent references: the cell-list
pair search against brute force, and the CSV writer against the file pandas writes."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sphcore.post.point_pairs import min_pair_distance, pairs_within
from sphcore.post.tables import columns_csv_text, rows_to_columns


def _brute_pairs(points: np.ndarray, x: np.ndarray, radius: float) -> set[tuple[int, int]]:
    d = np.hypot(points[:, None, 0] - x[None, :, 0], points[:, None, 1] - x[None, :, 1])
    p, j = np.nonzero(d <= radius)
    return set(zip(p.tolist(), j.tolist(), strict=True))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pairs_within_equal_brute_force_and_come_sorted(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.05, 1.05, (700, 2))
    points = rng.uniform(0.0, 1.0, (300, 2))
    radius = 0.07
    p, j, d = pairs_within(points, x, radius)
    assert set(zip(p.tolist(), j.tolist(), strict=True)) == _brute_pairs(points, x, radius)
    assert len(p) == len(set(zip(p.tolist(), j.tolist(), strict=True)))  # no pair twice
    np.testing.assert_allclose(d, np.hypot(*(points[p] - x[j]).T), rtol=0, atol=0)
    key = p * len(x) + j
    assert np.all(np.diff(key) > 0), "pairs are ordered by point, then by particle"


def test_pairs_within_keeps_a_pair_at_exactly_the_radius() -> None:
    x = np.array([[0.0, 0.0], [0.5, 0.0], [0.5000001, 0.0]])
    p, j, _ = pairs_within(np.array([[0.0, 0.0]]), x, 0.5)
    assert j.tolist() == [0, 1]


def test_min_pair_distance_equals_brute_force() -> None:
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 1.0, (400, 2))
    x[17] = x[230] + [1e-6, -2e-6]  # one close pair far below the mean spacing
    d = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 1] - x[None, :, 1])
    np.fill_diagonal(d, np.inf)
    assert min_pair_distance(x) == d.min()
    # two points further apart than the first search radius (the mean spacing)
    assert min_pair_distance(np.array([[0.0, 0.0], [0.0, 3.0], [np.nan, 1.0]])) == 3.0
    assert math.isnan(min_pair_distance(np.array([[0.0, 0.0]])))


def test_csv_text_is_what_pandas_writes() -> None:
    rows = [
        {"scheme": "tvf", "n": 80, "relaxed": False, "e": 0.1, "count": 3, "note": "a,b"},
        {"scheme": "paper", "n": 20, "relaxed": True, "e": float("nan"), "count": None,
         "note": 'say "x"'},
        {"scheme": "paper", "n": np.int64(40), "relaxed": np.bool_(True), "e": 1e-20,
         "count": 5, "note": ""},
        {"scheme": "tvf", "n": 60, "relaxed": False, "e": np.float64(1 / 3), "count": 7},
    ]
    columns = rows_to_columns(rows)
    assert columns_csv_text(columns) == pd.DataFrame(rows).to_csv(index=False)
    floats = {"x": [0.1, -0.0, 1e16, 123456789.0, 2.5e-310], "k": [1, 2, 3, 4, 5]}
    assert columns_csv_text(floats) == pd.DataFrame(floats).to_csv(index=False)


def test_csv_columns_of_different_length_are_an_error() -> None:
    with pytest.raises(ValueError, match="different lengths"):
        columns_csv_text({"a": [1, 2], "b": [1]})
