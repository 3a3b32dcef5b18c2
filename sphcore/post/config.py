"""The ``postprocessing`` block of the study configuration (PostConfig, the keys each step
uses) and the names shared by the post modules: centrelines and table columns."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

LINES = ("v_horizontal", "u_vertical")
ID_COLUMNS = ("scheme", "case_id", "distribution", "n", "seed", "relaxed", "start")
PROFILE_COLUMNS = (*ID_COLUMNS, "line", "coordinate_over_L", "value_over_U", "source")


@dataclass(frozen=True)
class PostConfig:
    """The ``postprocessing`` block of the study configuration (all dimensionless)."""

    grid_n: int = 50  # interpolation grid points per side (cell-centred)
    average_last: int = 1  # average the last k stored states (1 = final state only)
    rel_floor: float = 0.01  # e_rel masked where |u_ref| < rel_floor U
    kernel_sum_min: float = 0.5  # mask points whose Shepard denominator S is below this
    band_halfwidth: float = 0.5  # particle band half-width around a centreline, units L/n
    profile_points: int = 101  # interpolated centreline points, walls included
    noise_fit_degree: int = 8  # D: Legendre degree along the line of the noise fit
    noise_cross_degree: int = 4  # C: degree of the across-band (offset) term of the fit
    dpi: int = 200  # PNG resolution of the figures
    claim_min_n: int = 40  # resolutions below are "too coarse" and left out of claims 1, 2, 6
    claim_fine_n: int = 60  # "fine" in claim 6 means n >= this
    claim_order_ratio: float = 1.0  # "noisier" (claims 1, 2): noise ratio must exceed this
    claim_clear_ratio: float = 1.2  # "clearly" (claims 3, 6): a ratio must exceed this
    claim_worse_ratio: float = 1.05  # "lowers quality" (claim 4): error ratio must exceed this
    claim_improvement: float = 0.10  # "no improvement" (claim 5): not lower by more than this
    spin_up_s: float = 0.05  # claims are judged at every stored instant from this time on [s]
    claim_average_last: int = 3  # the main verdict: metrics averaged over the last k instants
    steady_tolerance: float = 0.05  # steady: KE and error change < this over the last third
    corner_radius: float = 0.1  # lid-corner regions left out of one measure, in units of L
    hot_speed: float = 2.0  # a run ending with a particle faster than this [U] has an artefact
    noise_floor_margin: float = 2.0  # a noise within this factor of its fit floor is a bound
    animations: bool = True  # a GIF of the particles of every run
    animation_colour_by: str = "stripes"  # particle colour in the animations

    def __post_init__(self) -> None:
        ints = {"grid_n": 2, "average_last": 1, "profile_points": 3, "noise_fit_degree": 0,
                "noise_cross_degree": -1, "dpi": 50, "claim_min_n": 1, "claim_fine_n": 1,
                "claim_average_last": 1}
        for name, low in ints.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
                raise ValueError(f"postprocessing key '{name}' must be an integer >= {low}, "
                                 f"got {value!r}")
        positive = ("rel_floor", "kernel_sum_min", "band_halfwidth", "claim_order_ratio",
                    "claim_clear_ratio", "claim_worse_ratio", "steady_tolerance",
                    "corner_radius", "hot_speed", "noise_floor_margin")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"postprocessing key '{name}' must be a positive number, "
                                 f"got {value!r}")
        if not (isinstance(self.spin_up_s, int | float) and self.spin_up_s >= 0):
            raise ValueError(f"postprocessing key 'spin_up_s' must be >= 0, got "
                             f"{self.spin_up_s!r}")
        if not 0 <= self.claim_improvement < 1:
            raise ValueError("postprocessing key 'claim_improvement' must be in [0, 1), got "
                             f"{self.claim_improvement!r}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any] | None) -> PostConfig:
        """Build from a mapping (e.g. ``config["postprocessing"]``); unknown keys are errors."""
        values = dict(values or {})
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown postprocessing key(s) {unknown}; known keys: "
                             f"{sorted(known)}")
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


# Keys each workflow step depends on (so that e.g. changing dpi does not redo the fields).
FIELDS_KEYS = ("grid_n", "average_last", "rel_floor", "kernel_sum_min", "band_halfwidth",
               "profile_points", "noise_fit_degree", "noise_cross_degree")
CLAIM_KEYS = ("claim_min_n", "claim_fine_n", "claim_order_ratio", "claim_clear_ratio",
              "claim_worse_ratio", "claim_improvement", "spin_up_s", "claim_average_last",
              "steady_tolerance", "corner_radius", "hot_speed", "noise_floor_margin")
# the figures quote the claims' last-instants mean (study_tables.quoted_metrics)
FIGURE_KEYS = ("dpi", "claim_average_last")


def config_subset(values: Mapping[str, Any] | None, keys: Iterable[str]) -> dict[str, Any]:
    """The entries of a postprocessing block that one step uses (unknown keys are kept, so
    that ``PostConfig.from_dict`` still reports them)."""
    keys = set(keys)
    known = {f.name for f in dataclasses.fields(PostConfig)}
    return {k: v for k, v in dict(values or {}).items() if k in keys or k not in known}
