"""The regimes of a study side by side: the layout effect (random over regular) against time
over each regime's horizon (sphcore.post.regimes)."""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from sphcore.post.regimes import quoted_resolutions
from sphcore.present.figures.headline import _label_scheme_panel
from sphcore.present.figures.plotting import _grid_figure

REGIME_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b")


def fig_regimes(effect: pd.DataFrame) -> Figure:
    """Noise ratio (top) and field-error ratio (bottom), random start over regular lattice,
    against t U/L; one column per scheme, one colour per regime, 60^2 dashed and 80^2 solid
    (the two finest resolutions when the study has not both); ratio 1 (no layout effect) as
    a grey line."""
    resolutions = quoted_resolutions(effect)
    styles = dict(zip(resolutions, ("dashed", "solid"), strict=False))
    schemes = list(dict.fromkeys(effect["scheme"])) or [""]
    regimes = list(dict.fromkeys(effect["regime"]))
    colours = dict(zip(regimes, REGIME_COLOURS * 3, strict=False))
    rows = (("noise_ratio", "centreline noise, random / regular"),
            ("error_ratio", "field error, random / regular"))
    fig, axes = _grid_figure(len(rows), len(schemes), panel=3.2)
    for i, (col, label) in enumerate(rows):
        for j, scheme in enumerate(schemes):
            ax = axes[i, j]
            for regime in regimes:
                for n in resolutions:
                    g = effect[(effect["scheme"] == scheme) & (effect["regime"] == regime)
                               & (effect["n"] == n)].sort_values("instant")
                    if g.empty:
                        continue
                    re_ = g["reynolds"].iloc[0]
                    ax.plot(g["t_U_over_L"], g[col], color=colours[regime],
                            ls=styles[n], lw=1.3, marker=".", ms=3,
                            label=f"Re = {re_:g}, {n}²")
            ax.axhline(1.0, color="0.5", lw=0.8)
            ax.set_xscale("log")
            ax.set_yscale("log")
            _label_scheme_panel(ax, i, j, len(rows), scheme, "time t U/L", label)
    axes[0, -1].legend(fontsize=6, loc="upper right")
    fig.suptitle("The layout effect over each regime's horizon (1 = no effect)")
    return fig
