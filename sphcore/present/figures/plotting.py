"""Matplotlib helpers shared by the figure modules: case-grid panels, notes, profile lines and
the study's colours; object API only (no pyplot, no global state), axes in x/L, y/L, u/U, v/U."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

RESOLUTIONS = (20, 40, 60, 80)
ABBREV = {"regular": "RE", "pseudorandom": "PR", "random": "RA"}
NAMES = {"regular": "regular", "pseudorandom": "pseudo-random", "random": "random"}
COLOURS = {"regular": "tab:blue", "pseudorandom": "tab:orange", "random": "tab:green",
           "relaxed": "tab:red"}
LINE_LABELS = {
    "v_horizontal": ("x/L", "v/U", "v/U along the horizontal centreline y = L/2"),
    "u_vertical": ("y/L", "u/U", "u/U along the vertical centreline x = L/2"),
}
Key = tuple[str, int]


def _note(ax: Axes, text: str) -> None:
    """Blank a panel and write a note in it."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=8,
            color="0.4", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


def _grid_figure(rows: int, cols: int, panel: float = 2.3, extra_right: float = 0.0,
                 sharex: bool = False, sharey: bool = False) -> tuple[Figure, np.ndarray]:
    # Unshared axes by default: blanking a missing panel must not strip its neighbours' ticks.
    fig = Figure(figsize=(cols * panel + 0.8 + extra_right, rows * panel + 0.6),
                 layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, sharex=sharex, sharey=sharey)
    return fig, axes


# the 4 x 3 grids (the paper's Figures 1-3): small panels and large type, since the report
# prints three schemes' grids side by side, each at a third of the text width
GRID_PANEL = 1.25  # [in]
GRID_FONT = {"title": 11, "label": 10, "ticks": 9}


def _label_grid(axes: np.ndarray, distributions: Sequence[str], resolutions: Sequence[int],
                xlabel: str = "x/L", ylabel: str = "y/L") -> None:
    for i, n in enumerate(resolutions):
        for j, d in enumerate(distributions):
            ax = axes[i, j]
            if i == 0:
                ax.set_title(NAMES.get(d, d), fontsize=GRID_FONT["title"])
            if i == len(resolutions) - 1:
                ax.set_xlabel(xlabel, fontsize=GRID_FONT["label"])
            if j == 0:
                ax.set_ylabel(f"{n}×{n}\n{ylabel}", fontsize=GRID_FONT["label"])
            ax.set_xticks([0, 0.5, 1], ["0", "0.5", "1"])
            ax.set_yticks([0, 0.5, 1], ["0", "0.5", "1"])
            ax.tick_params(labelleft=j == 0, labelbottom=i == len(resolutions) - 1,
                           labelsize=GRID_FONT["ticks"])


def _square(ax: Axes) -> None:
    ax.set_xlim(-0.03, 1.03)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xticks([0, 0.5, 1])
    ax.set_yticks([0, 0.5, 1])
    ax.set_aspect("equal")


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges of cell-centred coordinates."""
    c = np.asarray(centres, dtype=float)
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def _plot_profile(ax: Axes, sub: pd.DataFrame, line: str, colour: str, label: str,
                  dots: bool = True) -> None:
    """Interpolated line (and faint particle dots) of one case; u_vertical is drawn with the
    coordinate y/L upwards."""
    vertical = line == "u_vertical"
    for source in ("particle", "interpolated") if dots else ("interpolated",):
        s = sub[sub["source"] == source]
        if s.empty:
            continue
        x, y = s["coordinate_over_L"].to_numpy(), s["value_over_U"].to_numpy()
        if vertical:
            x, y = y, x
        if source == "particle":
            ax.plot(x, y, ".", ms=2.5, alpha=0.35, color=colour, rasterized=True)
        else:
            ax.plot(x, y, "-", lw=1.3, color=colour, label=label)


def _plot_reference(ax: Axes, sub: pd.DataFrame, line: str) -> bool:
    s = sub[sub["source"] == "reference"]
    if s.empty:
        return False
    x, y = s["coordinate_over_L"].to_numpy(), s["value_over_U"].to_numpy()
    if line == "u_vertical":
        x, y = y, x
    ax.plot(x, y, "k--", lw=1.2, label="reference")
    return True


def _line_axes(ax: Axes, line: str) -> None:
    coord, value, _ = LINE_LABELS[line]
    if line == "u_vertical":
        ax.set_xlabel(value)
        ax.set_ylabel(coord)
        ax.set_ylim(0, 1)
    else:
        ax.set_xlabel(coord)
        ax.set_ylabel(value)
        ax.set_xlim(0, 1)
    ax.grid(alpha=0.3)


def artefact_runs(df: pd.DataFrame) -> pd.Series:
    """True for the rows whose run belongs to an artefact group (the tables' ``artefact``
    column, bool or its CSV text); all False without the column."""
    if "artefact" not in df:
        return pd.Series(False, index=df.index)
    return df["artefact"].astype(str).str.lower().eq("true")

