"""The paper's Figures 1-5: initial layouts, absolute and relative error maps, the two
centreline profiles; each builder takes data (never paths) and returns a Figure."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from sphcore.params import DISTRIBUTIONS
from sphcore.present.figures.plotting import (
    ABBREV,
    COLOURS,
    GRID_FONT,
    GRID_PANEL,
    LINE_LABELS,
    RESOLUTIONS,
    Key,
    _edges,
    _grid_figure,
    _label_grid,
    _line_axes,
    _note,
    _plot_profile,
    _plot_reference,
    _square,
)


def fig_initial(layouts: Mapping[Key, tuple[np.ndarray, np.ndarray]],
                distributions: Sequence[str] = DISTRIBUTIONS,
                resolutions: Sequence[int] = RESOLUTIONS) -> Figure:
    """Figure 1: initial layouts, rows = resolutions, columns = distributions.

    ``layouts[(distribution, n)] = (fluid (N, 2), walls (W, 2))`` in x/L, y/L.
    """
    fig, axes = _grid_figure(len(resolutions), len(distributions), panel=GRID_PANEL)
    for i, n in enumerate(resolutions):
        size = max(0.15, 16.0 / n)  # marker area [pt^2] for panels of GRID_PANEL
        for j, d in enumerate(distributions):
            ax = axes[i, j]
            if (d, n) not in layouts:
                _note(ax, f"{d}_{n}: no run")
                continue
            fluid, walls = layouts[(d, n)]
            lid = walls[:, 1] >= walls[:, 1].max() - 1e-9 if walls.size else np.zeros(0, bool)
            ax.scatter(fluid[:, 0], fluid[:, 1], s=size, c="tab:blue", lw=0, rasterized=True)
            ax.scatter(walls[~lid, 0], walls[~lid, 1], s=size, c="tab:red", marker="s", lw=0,
                       rasterized=True)
            ax.scatter(walls[lid, 0], walls[lid, 1], s=size, c="tab:orange", marker="s", lw=0,
                       rasterized=True)
            _square(ax)
    _label_grid(axes, distributions, resolutions)
    if layouts:
        handles = [Line2D([], [], ls="", marker=m, color=c, ms=5) for m, c in
                   (("o", "tab:blue"), ("s", "tab:red"), ("s", "tab:orange"))]
        fig.legend(handles, ["fluid particles", "wall particles", "lid particles (at U)"],
                   loc="outside lower center", ncols=3, fontsize=GRID_FONT["label"],
                   frameon=False, handletextpad=0.2, columnspacing=0.8)
    fig.suptitle("Initial particle distributions", fontsize=GRID_FONT["title"] + 1)
    return fig


def fig_error_field(fields: Mapping[Key, tuple[np.ndarray, np.ndarray]], kind: str = "abs",
                    distributions: Sequence[str] = DISTRIBUTIONS,
                    resolutions: Sequence[int] = RESOLUTIONS,
                    vmax: float | None = None) -> Figure:
    """Figures 2 (kind "abs") and 3 (kind "rel"): error maps on one shared colour scale.

    ``fields[(distribution, n)] = (grid (G,), values (G, G) [iy, ix])``, NaN where masked.
    The scale runs from 0 to ``vmax`` (default: the 99th percentile over all panels, so that
    a few hot spots, e.g. the 80² lid corners of the paper scheme at 2 U, do not make the
    other panels one colour; values above it show the top colour and the bar an arrow).
    """
    label = {"abs": r"speed error $|s_{SPH} - s_{ref}| / U$",
             "rel": r"relative speed error $|s_{SPH} - s_{ref}| / s_{ref}$"}[kind]
    values = [v[np.isfinite(v)] for _, v in fields.values()]
    allv = np.concatenate(values) if values else np.array([])
    if vmax is None:
        if allv.size == 0:
            vmax = 1.0
        else:
            vmax = float(np.percentile(allv, 99))
    norm = Normalize(vmin=0.0, vmax=vmax if vmax > 0 else 1.0)
    fig, axes = _grid_figure(len(resolutions), len(distributions), panel=GRID_PANEL)
    mappable = None
    for i, n in enumerate(resolutions):
        for j, d in enumerate(distributions):
            ax = axes[i, j]
            if (d, n) not in fields:
                _note(ax, f"{d}_{n}: no run")
                continue
            grid, val = fields[(d, n)]
            edges = _edges(grid)
            mappable = ax.pcolormesh(edges, edges, np.ma.masked_invalid(val), norm=norm,
                                     cmap="viridis", shading="flat", rasterized=True)
            _square(ax)
    _label_grid(axes, distributions, resolutions)
    if mappable is None:
        mappable = ScalarMappable(norm=norm, cmap="viridis")
    extend = "max" if allv.size and allv.max() > norm.vmax else "neither"
    # the colour bar below the grid keeps the figure portrait: three schemes print side by side
    cbar = fig.colorbar(mappable, ax=axes.ravel().tolist(), location="bottom", shrink=0.9,
                        aspect=30, extend=extend)
    cbar.set_label(label, fontsize=GRID_FONT["label"])
    cbar.ax.tick_params(labelsize=GRID_FONT["ticks"] + 1)
    cbar.ax.xaxis.set_major_locator(MaxNLocator(5))
    title = {"abs": "Speed error", "rel": "Relative speed error"}[kind]
    fig.suptitle(f"{title}, SPH against the reference", fontsize=GRID_FONT["title"] + 1)
    return fig


def first_cases(table: pd.DataFrame, relaxed: bool = False) -> pd.DataFrame:
    """Rows of the lowest seed per (distribution, n) among cases with the given relaxed flag."""
    if table.empty:
        return table
    sub = table[table["relaxed"].astype(bool) == relaxed]
    first = sub.groupby(["distribution", "n"])["seed"].transform("min")
    return sub[sub["seed"] == first]


def fig_centreline(profiles: pd.DataFrame, line: str,
                   resolutions: Sequence[int] = RESOLUTIONS,
                   distributions: Sequence[str] = DISTRIBUTIONS) -> Figure:
    """Figures 4 (line "v_horizontal") and 5 ("u_vertical"): one panel per resolution, the
    distributions as interpolated lines plus faint particle-band dots, and the reference.

    ``profiles``: the tidy table of ``post.tables.profile_frame`` (several cases concatenated).
    """
    # one row: printed at the text width with three schemes stacked, each panel stays readable
    fig, axes = _grid_figure(1, max(len(resolutions), 1), panel=2.6)
    base = first_cases(profiles[profiles["line"] == line]) if not profiles.empty else profiles
    legend: tuple[list, list] = ([], [])
    for k, ax in enumerate(axes.ravel()):
        if k >= len(resolutions):
            ax.set_visible(False)
            continue
        n = resolutions[k]
        at_n = base[base["n"] == n] if not base.empty else base
        drawn = False
        ref_drawn = False
        for d in distributions:
            sub = at_n[at_n["distribution"] == d]
            if sub.empty:
                continue
            _plot_profile(ax, sub, line, COLOURS.get(d, "0.3"), ABBREV.get(d, d))
            drawn = True
            if not ref_drawn:
                ref_drawn = _plot_reference(ax, sub, line)
        if not drawn:
            _note(ax, f"n = {n}: no run")
            continue
        _line_axes(ax, line)
        ax.set_title(f"{n}×{n}", fontsize=11)
        ax.tick_params(labelsize=9)
        handles = ax.get_legend_handles_labels()
        if len(handles[1]) > len(legend[1]):
            legend = handles
    if legend[1]:
        # one key for the figure: the same layouts and reference in every panel
        fig.legend(*legend, loc="outside lower center", ncol=len(legend[1]), fontsize=10,
                   frameon=False)
    fig.suptitle(LINE_LABELS[line][2], fontsize=12)
    return fig
