"""The figures that show the schemes side by side: error and noise against n (fig_schemes)
and over time (fig_over_time), one column per scheme; each takes data and returns a Figure."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from sphcore.params import DISTRIBUTIONS
from sphcore.post.claim_sample import NOISE_FLOOR
from sphcore.present.figures.plotting import ABBREV, COLOURS, NAMES, _grid_figure, artefact_runs
from sphcore.present.names import SCHEME_TITLES

HEADLINE_METRICS = (("common_rms_error_over_U",
                     "field error: RMS of |s_SPH − s_ref| / U\n(s the speed; common mask)"),
                    ("profile_noise_over_U", "centreline noise / U"))


def _label_scheme_panel(ax: Any, i: int, j: int, rows: int, scheme: str, xlabel: str,
                        ylabel: str) -> None:
    """Grid, the scheme's title on the top row, the x label on the bottom row and the y label
    in the first column of a metric-by-scheme panel grid (row i, column j)."""
    ax.grid(alpha=0.3, which="both")
    if i == 0:
        ax.set_title(SCHEME_TITLES.get(scheme, scheme), fontsize=10)
    if i == rows - 1:
        ax.set_xlabel(xlabel)
    if j == 0:
        ax.set_ylabel(ylabel, fontsize=8)


def fig_schemes(metrics: pd.DataFrame, distributions: Sequence[str] = DISTRIBUTIONS) -> Figure:
    """The study's answer in one figure: field error on the common mask (top) and centreline
    noise (bottom) against n for each layout, one column per scheme, shared y-axes per row;
    with several seeds the mean and the min-max range as error bars. Runs of an artefact
    group (the ``artefact`` column) are open markers; the bottom row shows the noise's
    measurement floor (the fit on the reference) as a grey dashed line. Relaxed twins and
    diverged runs are left out."""
    from matplotlib.lines import Line2D

    base = metrics[(~metrics["relaxed"].astype(bool)) & (metrics["status"] == "complete")]
    if "start" in base:
        base = base[base["start"] == "layout"]
    schemes = _registry_order(dict.fromkeys(base["scheme"])) or [""]
    fig, axes = _grid_figure(len(HEADLINE_METRICS), len(schemes), panel=3.2)
    several = bool(len(base)) and int(base.groupby(["scheme", "distribution", "n"]).size()
                                       .max()) > 1
    flagged = artefact_runs(base)
    ns = sorted({int(n) for n in base["n"]})
    for i, (metric, label) in enumerate(HEADLINE_METRICS):
        for j, scheme in enumerate(schemes):
            ax = axes[i, j]
            sub = base[base["scheme"] == scheme]
            for d in distributions:
                mine = sub[sub["distribution"] == d]
                if metric not in mine:
                    continue
                g = mine.groupby("n")[metric].agg(["mean", "min", "max"])
                if g.empty:
                    continue
                colour = COLOURS.get(d, "0.3")
                if several:
                    err = np.vstack([g["mean"] - g["min"], g["max"] - g["mean"]])
                    ax.errorbar(g.index, g["mean"], yerr=err, marker="o", ms=4, capsize=2,
                                color=colour)
                else:
                    ax.plot(g.index, g["mean"], marker="o", ms=4, color=colour)
                odd = sorted({int(n) for n in mine.loc[flagged[mine.index], "n"]})
                if odd:
                    ax.plot(odd, g.loc[odd, "mean"], ls="none", marker="o", ms=6,
                            markerfacecolor="white", markeredgecolor=colour, zorder=3)
            if metric == "profile_noise_over_U" and NOISE_FLOOR in sub:
                # the lattice's floor: the denominator the verdicts test against it
                floor = sub[sub["distribution"] == "regular"].groupby("n")[NOISE_FLOOR].mean()
                ax.plot(floor.index, floor, color="0.45", ls="--", lw=1.0)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xticks(ns, [str(n) for n in ns])
            ax.xaxis.set_minor_formatter(NullFormatter())
            _label_scheme_panel(ax, i, j, len(HEADLINE_METRICS), scheme,
                                "n (fluid particles per side)", label)
        lows = [ax.get_ylim()[0] for ax in axes[i]]
        highs = [ax.get_ylim()[1] for ax in axes[i]]
        for ax in axes[i]:
            ax.set_ylim(min(lows), max(highs))
    keys = [Line2D([], [], color=COLOURS.get(d, "0.3"), marker="o", ms=4, label=NAMES.get(d, d))
            for d in distributions]
    keys.append(Line2D([], [], ls="none", marker="o", ms=6, markerfacecolor="white",
                       markeredgecolor="0.3", label="artefact run (section 4)"))
    keys.append(Line2D([], [], color="0.45", ls="--", lw=1.0,
                       label="lattice's noise measurement floor"))
    fig.legend(handles=keys, loc="outside lower center", ncol=len(keys), fontsize=8,
               frameon=False)
    fig.suptitle("Error and noise against resolution, by layout and scheme")
    return fig


def fig_over_time(series: pd.DataFrame, distributions: Sequence[str] = DISTRIBUTIONS,
                  spin_up_s: float | None = None) -> Figure:
    """Field error on the common mask (top) and centreline noise (bottom) against time for
    every layout (colour) and n (line style, darker = finer), one column per scheme; the
    spin-up time after which claims are judged as a dashed line. Relaxed twins left out."""
    base = series[~series["relaxed"].astype(bool)]
    if "start" in base:
        base = base[base["start"] == "layout"]
    schemes = _registry_order(dict.fromkeys(base["scheme"])) or [""]
    metrics = (("common_rms_error_over_U", "field error on the common mask / U"),
               ("profile_noise_over_U", "centreline noise / U"))
    fig, axes = _grid_figure(len(metrics), len(schemes), panel=3.2)
    ns = sorted({int(n) for n in base["n"]})
    styles = dict(zip(ns, ("dotted", "dashdot", "dashed", "solid", "solid"), strict=False))
    for i, (metric, label) in enumerate(metrics):
        for j, scheme in enumerate(schemes):
            ax = axes[i, j]
            sub = base[base["scheme"] == scheme]
            for d in distributions:
                for n in ns:
                    g = sub[(sub["distribution"] == d) & (sub["n"] == n)]
                    if g.empty or metric not in g:
                        continue
                    mean = g.groupby("instant").agg(t=("time_s", "mean"), v=(metric, "mean"))
                    ax.plot(mean["t"], mean["v"], color=COLOURS.get(d, "0.3"),
                            linestyle=styles.get(n, "solid"), lw=1.0 + 0.3 * ns.index(n),
                            label=f"{ABBREV.get(d, d)} {n}²")
            if spin_up_s is not None:
                ax.axvline(spin_up_s, color="0.5", lw=0.8, ls="--")
            ax.set_yscale("log")
            _label_scheme_panel(ax, i, j, len(metrics), scheme, "time t [s]", label)
    # one key for the colours (layouts), one for the line styles (n), below the panels
    from matplotlib.lines import Line2D

    keys = [Line2D([], [], color=COLOURS.get(d, "0.3"), lw=1.6, label=NAMES.get(d, d))
            for d in distributions]
    keys += [Line2D([], [], color="0.25", linestyle=styles.get(n, "solid"),
                    lw=1.0 + 0.3 * ns.index(n), label=f"{n}²") for n in ns]
    fig.legend(handles=keys, loc="outside lower center", ncol=len(keys), fontsize=8,
               frameon=False)
    fig.suptitle("Error and noise over time (claims are judged right of the dashed line)")
    return fig


def _registry_order(schemes: Sequence[str]) -> list[str]:
    """The schemes in the registry's order (paper, tvf, delta), unknown ones after."""
    known = list(SCHEME_TITLES)
    return sorted(schemes, key=lambda s: known.index(s) if s in known else len(known))
