"""benchmarks/paired_speed.py: timing both sides of a comparison in every window cancels a
drift they share, the windows alternate which side goes first, each side keeps its best of the
repeats, and a real case runs through it."""

from __future__ import annotations

import math

import numpy as np
import pytest


@pytest.fixture(scope="module")
def paired():
    from benchmarks import paired_speed as module

    return module


def drifting_windows(ratio: float, windows: int = 16, seed: int = 3):
    """One-thread and two-thread times [s] of windows on a machine whose speed drifts by a
    factor 1 to 2 between windows (shared by both sides of a window), with 1 % noise of
    their own: the true speed-up is ``ratio`` in every window."""
    rng = np.random.default_rng(seed)
    drift = 1.0 + rng.uniform(0.0, 1.0, windows)
    one = 0.3 * drift * (1.0 + 0.01 * rng.standard_normal(windows))
    two = 0.3 / ratio * drift * (1.0 + 0.01 * rng.standard_normal(windows))
    return list(one), list(two)


def test_pairing_by_window_cancels_a_shared_drift(paired) -> None:
    from sphcore.post.statistics import ratio_interval

    one, two = drifting_windows(1.8)
    got = paired.paired_ratio(one, two)
    assert got.lo < 1.8 < got.hi
    assert got.hi - got.lo < 0.04  # the drift drops out: only the 1 % noise is left
    unpaired = ratio_interval(one, two, paired=False)
    # the same times resampled side by side carry the drift: an interval many times wider
    assert unpaired.hi - unpaired.lo > 5 * (got.hi - got.lo)


def test_windows_alternate_which_side_goes_first(paired) -> None:
    orders = paired.window_orders((1, 2), 6)
    assert orders == [(1, 2), (2, 1)] * 3
    assert sum(o[0] == "a" for o in paired.window_orders(("a", "b"), 7)) == 4


def test_each_window_keeps_the_best_of_its_repeats_in_the_call_order(paired) -> None:
    calls = []
    clock = iter([5.0, 3.0, 2.0, 4.0,   # window 0: side 1 twice, then side 2 twice
                  1.5, 1.0, 9.0, 8.0])  # window 1: side 2 first, then side 1

    def run(side):
        calls.append(side)
        return next(clock)

    times = paired.timed_windows(run, (1, 2), windows=2, repeats=2)
    assert calls == [1, 1, 2, 2, 2, 2, 1, 1]
    assert times == {1: [3.0, 8.0], 2: [2.0, 1.0]}


def test_a_real_case_gives_positive_paired_times_and_their_ratio(paired) -> None:
    r = paired.thread_speedup("paper", 20, "regular", windows=2, repeats=1)
    assert len(r["seconds_1"]) == len(r["seconds_2"]) == 2
    assert all(t > 0 and math.isfinite(t) for t in r["seconds_1"] + r["seconds_2"])
    assert r["speedup"] == pytest.approx(np.mean(r["seconds_1"]) / np.mean(r["seconds_2"]))
    assert r["particles"] > 400 and r["steps"] >= 10


def test_the_best_times_recover_the_idle_ratio_where_disturbance_slows_one_side(paired) -> None:
    # the machine drifts (factor 1 to 2) and in every odd window the second core is shared
    # (the two-thread run 1.4x slower); window 0 is the idle moment, both sides at their best
    rng = np.random.default_rng(5)
    drift = np.concatenate([[0.9], 1.0 + rng.uniform(0.0, 1.0, 11)])
    shared = np.where(np.arange(12) % 2 == 1, 1.4, 1.0)
    one = list(0.3 * drift)
    two = list(0.3 / 1.8 * drift * shared)
    assert paired.best_ratio(one, two) == pytest.approx(1.8, rel=1e-12)
    assert paired.paired_ratio(one, two).hi < 1.7  # the windows' means carry the disturbance
