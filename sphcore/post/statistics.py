"""Intervals the verdicts rest on: bootstrap intervals of a mean and of a ratio of means
(paired by seed where both sides have the same seeds), and the Wilson interval of a rate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CONFIDENCE = 0.95
BOOTSTRAP_SAMPLES = 4000
BOOTSTRAP_SEED = 20260101  # fixed: the same tables give the same intervals, in any order


@dataclass(frozen=True)
class Interval:
    """A point estimate with a (lo, hi) interval; n = the number of values behind it."""

    value: float
    lo: float
    hi: float
    n: int

    @property
    def spread(self) -> bool:
        """True when the interval comes from more than one value (a real spread)."""
        return self.n > 1 and math.isfinite(self.lo) and math.isfinite(self.hi)

    def above(self, threshold: float) -> bool:
        """The whole interval lies above threshold (the point value with one value;
        docs/postprocessing.md, "Parts and answers")."""
        return (self.lo if self.spread else self.value) > threshold

    def below(self, threshold: float) -> bool:
        """The whole interval lies below threshold (the point value with one value;
        docs/postprocessing.md, "Parts and answers")."""
        return (self.hi if self.spread else self.value) < threshold


def _rng() -> np.random.Generator:
    return np.random.default_rng(BOOTSTRAP_SEED)


def _clean(values) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    return a[np.isfinite(a)]


def mean_interval(values, confidence: float = CONFIDENCE,
                  samples: int = BOOTSTRAP_SAMPLES) -> Interval:
    """The mean and its percentile-bootstrap interval (NaN bounds with fewer than 2 values;
    docs/postprocessing.md, "Bootstrap interval of a mean")."""
    a = _clean(values)
    if a.size == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    if a.size == 1:
        return Interval(float(a[0]), math.nan, math.nan, 1)
    boot = a[_rng().integers(0, a.size, size=(samples, a.size))].mean(axis=1)
    q = (1.0 - confidence) / 2.0
    return Interval(float(a.mean()), float(np.quantile(boot, q)),
                    float(np.quantile(boot, 1.0 - q)), int(a.size))


def ratio_interval(num, den, paired: bool, confidence: float = CONFIDENCE,
                   samples: int = BOOTSTRAP_SAMPLES) -> Interval:
    """mean(num)/mean(den) with a percentile-bootstrap interval. ``paired``: num[k] and
    den[k] belong to the same seed and are resampled together (the seed-to-seed variation that
    both sides share then cancels); otherwise each side is resampled on its own. A side with a
    single value is held fixed; with single values on both sides the bounds are NaN
    (docs/postprocessing.md, "Bootstrap interval of a ratio")."""
    a, b = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    if paired:
        keep = np.isfinite(a) & np.isfinite(b)
        a, b = a[keep], b[keep]
    else:
        a, b = _clean(a), _clean(b)
    if a.size == 0 or b.size == 0 or b.mean() == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    value = float(a.mean() / b.mean())
    n = min(a.size, b.size) if paired else max(a.size, b.size)
    if max(a.size, b.size) < 2:
        return Interval(value, math.nan, math.nan, 1)
    rng = _rng()
    if paired:
        idx = rng.integers(0, a.size, size=(samples, a.size))
        boot = a[idx].mean(axis=1) / b[idx].mean(axis=1)
    else:
        ra = a[rng.integers(0, a.size, size=(samples, a.size))].mean(axis=1)
        rb = b[rng.integers(0, b.size, size=(samples, b.size))].mean(axis=1)
        boot = ra / rb
    q = (1.0 - confidence) / 2.0
    return Interval(value, float(np.quantile(boot, q)), float(np.quantile(boot, 1.0 - q)), n)


def wilson_interval(events: int, trials: int, confidence: float = CONFIDENCE) -> Interval:
    """The rate events/trials with its Wilson score interval (NaN for no trials;
    docs/postprocessing.md, "Wilson interval")."""
    if trials <= 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    z = _z(confidence)
    p = events / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z / (1 + z * z / trials) * math.sqrt(p * (1 - p) / trials
                                                 + z * z / (4 * trials * trials))
    return Interval(p, max(0.0, centre - half), min(1.0, centre + half), trials)


def _z(confidence: float) -> float:
    """Two-sided standard normal quantile (1.96 for 95 %), by bisection on erf."""
    target = 1.0 - (1.0 - confidence) / 2.0
    lo, hi = 0.0, 10.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if 0.5 * (1.0 + math.erf(mid / math.sqrt(2.0))) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
