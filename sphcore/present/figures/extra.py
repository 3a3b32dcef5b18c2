"""The figures beyond the paper's: kinetic-energy history, convergence with resolution, the
effect of pre-relaxation and the reference flow; each takes data and returns a Figure."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import NullFormatter

from sphcore.params import DISTRIBUTIONS
from sphcore.post.metrics import loglog_slope
from sphcore.present.figures.plotting import (
    ABBREV,
    COLOURS,
    NAMES,
    _edges,
    _grid_figure,
    _line_axes,
    _note,
    _plot_profile,
    _plot_reference,
    artefact_runs,
)
from sphcore.present.names import SCHEME_TITLES


def fig_history(curves: Sequence[Mapping[str, Any]],
                distributions: Sequence[str] = DISTRIBUTIONS) -> Figure:
    """Kinetic energy against time of every case, one panel per distribution, on a log scale:
    at 80^2 single particles near the top-right corner flare up to hundreds of U for a few
    steps, which a linear axis would show as the only feature.

    ``curves``: mappings with keys case_id, distribution, n, relaxed, t (time [s]),
    ke (E_k / (rho0 U^2 L^2 / 2)).
    """
    fig, axes = _grid_figure(1, len(distributions), panel=3.0)
    ns = sorted({int(c["n"]) for c in curves})
    cmap = matplotlib.colormaps["viridis"]
    colour = {n: cmap(0.85 * i / max(len(ns) - 1, 1)) for i, n in enumerate(ns)}
    for j, d in enumerate(distributions):
        ax = axes[0, j]
        mine = [c for c in curves if c["distribution"] == d]
        if not mine:
            _note(ax, f"{d}: no run")
            continue
        for c in sorted(mine, key=lambda c: (c["n"], c["relaxed"], c["case_id"])):
            ax.plot(c["t"], c["ke"], ls="--" if c["relaxed"] else "-",
                    color=colour[int(c["n"])], lw=1.0, label=str(c["case_id"]))
        ax.set_title(NAMES.get(d, d), fontsize=11)
        ax.set_xlabel("time t [s]", fontsize=10)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel(r"$E_k / (\rho_0 U^2 L^2 / 2)$", fontsize=10)
    if ns:
        # one key for the figure: colour = resolution, dashed = the pre-relaxed start
        keys = [Line2D([], [], color=colour[n], lw=1.5) for n in ns]
        names = [f"{n}²" for n in ns]
        if any(c["relaxed"] for c in curves):
            keys.append(Line2D([], [], color="0.3", ls="--", lw=1.5))
            names.append("pre-relaxed start")
        fig.legend(keys, names, loc="outside lower center", ncol=len(names), fontsize=10,
                   frameon=False)
    fig.suptitle("Kinetic energy of the fluid")
    return fig


# metric column, panel title, y-axis label in words (dimensionless: divided by U)
CONVERGENCE_METRICS = (
    ("common_rms_error_over_U", "field error (common mask)",
     "RMS of |s_SPH − s_ref| / U (s the speed)"),
    ("v_horizontal_rms_error_over_U", "RMS error of v/U on y = L/2",
     "RMS error of v on the horizontal centreline / U"),
    ("u_vertical_rms_error_over_U", "RMS error of u/U on x = L/2",
     "RMS error of u on the vertical centreline / U"),
)


def fig_convergence(metrics: pd.DataFrame,
                    distributions: Sequence[str] = DISTRIBUTIONS) -> Figure:
    """Errors against n (log-log) per distribution, mean ± std over seeds, the fitted slope
    of log(error) against log(n) in the legend, fitted without the runs of artefact groups
    (the ``artefact`` column; drawn as open markers). ``metrics``: one row per case."""
    fig, axes = _grid_figure(1, len(CONVERGENCE_METRICS), panel=3.0)
    base = metrics[~metrics["relaxed"].astype(bool)] if not metrics.empty else metrics
    for j, (metric, title, axis_label) in enumerate(CONVERGENCE_METRICS):
        ax = axes[0, j]
        drawn = positive = False
        for d in distributions:
            sub = base[base["distribution"] == d] if not base.empty else base
            if sub.empty or metric not in sub:
                continue
            g = sub.groupby("n")[metric].agg(["mean", "std"]).reset_index()
            positive |= bool((g["mean"] > 0).any())
            odd = artefact_runs(sub)
            sound = sub[~odd]
            slope = loglog_slope(sound["n"], sound[metric])
            label = f"{ABBREV.get(d, d)} (slope {slope:.2f})" if math.isfinite(slope) \
                else ABBREV.get(d, d)
            ax.errorbar(g["n"], g["mean"], yerr=g["std"].fillna(0.0), marker="o", ms=4,
                        capsize=2, color=COLOURS.get(d, "0.3"), label=label)
            bad = g[g["n"].isin(set(sub.loc[odd, "n"]))]
            if len(bad):
                ax.plot(bad["n"], bad["mean"], ls="none", marker="o", ms=6, zorder=3,
                        markerfacecolor="white", markeredgecolor=COLOURS.get(d, "0.3"))
            drawn = True
        if not drawn:
            _note(ax, "no cases")
            continue
        ax.set_xscale("log")
        ax.set_yscale("log" if positive else "linear")  # an exact (zero-error) case is linear
        ns = sorted({int(n) for n in base["n"]})
        ax.set_xticks(ns, [str(n) for n in ns])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("n (particles per side)")
        ax.set_ylabel(axis_label)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle("Convergence with resolution")
    return fig


def fig_relaxation(profiles: pd.DataFrame, metrics: pd.DataFrame,
                   cases: Mapping[str, str | None],
                   relax_curve: tuple[np.ndarray, np.ndarray] | None = None) -> Figure:
    """Pre-relaxation: profiles and errors of the relaxed case, its unrelaxed twin and the
    regular case at the same n, and the relaxation-phase kinetic energy.

    ``cases``: {"relaxed": id, "unrelaxed": id, "regular": id} (None where absent);
    ``relax_curve``: (time [s], E_k / (rho0 U^2 L^2 / 2)) of the relaxation run, if any.
    """
    # one row: printed at the text width with three schemes stacked, each panel stays readable
    fig, row = _grid_figure(1, 4, panel=2.6)
    axes = row[0]
    style = {"relaxed": COLOURS["relaxed"], "unrelaxed": COLOURS["random"],
             "regular": COLOURS["regular"]}
    present = {k: v for k, v in cases.items() if v}
    for ax, line in zip(axes[:2], ("v_horizontal", "u_vertical"), strict=True):
        drawn = ref = False
        for role, cid in present.items():
            sub = profiles[(profiles["case_id"] == cid) & (profiles["line"] == line)] \
                if not profiles.empty else profiles
            if sub.empty:
                continue
            _plot_profile(ax, sub, line, style.get(role, "0.3"), cid)
            drawn = True
            if not ref:
                ref = _plot_reference(ax, sub, line)
        if not drawn:
            _note(ax, "no relaxed case in this study")
            continue
        _line_axes(ax, line)
        ax.set_title({"v_horizontal": "v/U on y = L/2", "u_vertical": "u/U on x = L/2"}[line],
                     fontsize=10)
    ax = axes[2]
    rows = metrics[metrics["case_id"].isin(list(present.values()))] if not metrics.empty \
        else metrics
    if rows.empty:
        _note(ax, "no metrics of relaxed cases")
    else:
        names = ("rms_abs_error_over_U", "profile_rms_error_over_U", "profile_noise_over_U")
        width = 0.8 / max(len(present), 1)
        for k, (role, cid) in enumerate(present.items()):
            r = rows[rows["case_id"] == cid]
            if r.empty:
                continue
            vals = [float(r.iloc[0][m]) for m in names]
            ax.bar(np.arange(len(names)) + k * width, vals, width, label=cid,
                   color=style.get(role, "0.3"))
        ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2,
                      ["field\nerror", "centreline\nerror", "centreline\nnoise"],
                      fontsize=9)
        ax.set_ylabel("value / U")
        ax.set_title("Errors and noise", fontsize=10)
    ax = axes[3]
    if relax_curve is None or len(relax_curve[0]) == 0:
        _note(ax, "no relaxation history given")
    elif not np.any(np.asarray(relax_curve[1]) > 0):
        # a start at rest that is an equilibrium of the scheme: nothing to plot
        _note(ax, "kinetic energy 0 throughout:\nno particle moved")
        ax.set_title("Kinetic energy, lid at rest", fontsize=10)
    else:
        ax.plot(relax_curve[0], relax_curve[1], color=COLOURS["relaxed"])
        ax.set_yscale("log" if np.nanmin(relax_curve[1]) > 0 else "linear")
        ax.set_xlabel("time in the relaxation t [s]")
        ax.set_ylabel(r"$E_k / (\rho_0 U^2 L^2 / 2)$")
        ax.set_title("Kinetic energy, lid at rest", fontsize=10)
        ax.grid(alpha=0.3)
    handles = axes[0].get_legend_handles_labels()
    if handles[1]:
        # one key: the profile lines and the bars share the cases' colours
        fig.legend(*handles, loc="outside lower center", ncol=len(handles[1]), fontsize=10,
                   frameon=False)
    fig.suptitle("Effect of pre-relaxing a random start")
    return fig


def fig_reference(grid: np.ndarray, u: np.ndarray, v: np.ndarray,
                  vortex: tuple[float, float] | None = None) -> Figure:
    """Reference speed map |u|/U with streamlines and the primary vortex centre.

    ``grid`` (G,) uniform cell-centred x/L = y/L; u, v (G, G) [iy, ix] in units of U.
    """
    fig = Figure(figsize=(5.2, 4.4), layout="constrained")
    ax = fig.subplots()
    speed = np.hypot(u, v)
    mesh = ax.pcolormesh(_edges(grid), _edges(grid), speed, cmap="magma", shading="flat",
                         rasterized=True)
    ax.streamplot(grid, grid, u, v, color="w", density=1.2, linewidth=0.6, arrowsize=0.6)
    if vortex is not None and all(math.isfinite(c) for c in vortex):
        ax.plot(*vortex, "c+", ms=12, mew=2,
                label=f"vortex centre ({vortex[0]:.3f}, {vortex[1]:.3f})")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x/L")
    ax.set_ylabel("y/L")
    fig.colorbar(mesh, ax=ax).set_label("|u|/U")
    ax.set_title("Reference flow (Stokes)")
    return fig


START_NAMES = {"layout": "", "relaxed": " relaxed", "packed": " packed"}


def fig_layout_quality(table: pd.DataFrame, nearest: Mapping[tuple[str, str], np.ndarray],
                       n: int | None = None) -> Figure:
    """Histograms of nearest-neighbour distance / spacing of the initial layouts at one
    resolution (default: 60 if present, else the finest), one panel per scheme: regular,
    pseudo-random, random and the relaxed and packed starts."""
    ns = sorted({int(v) for v in table["n"]})
    n = n if n is not None else (60 if 60 in ns else ns[-1])
    schemes = list(dict.fromkeys(table["scheme"]))
    fig, axes = _grid_figure(1, len(schemes), panel=3.4)
    bins = np.linspace(0.0, 1.6, 41)
    for j, scheme in enumerate(schemes):
        ax = axes[0, j]
        sub = table[(table["scheme"] == scheme) & (table["n"] == n)]
        for row in sub.itertuples():
            colour = COLOURS.get("relaxed" if row.start == "relaxed" else row.distribution,
                                 "0.3")
            style = "--" if row.start == "packed" else "-"
            ax.hist(nearest[(scheme, row.case_id)], bins=bins, histtype="step", color=colour,
                    ls=style, lw=1.2, density=True,
                    label=f"{NAMES.get(row.distribution, row.distribution)}"
                          f"{START_NAMES.get(row.start, '')}")
        ax.set_xlabel("nearest-neighbour distance / spacing L/n")
        ax.set_title(f"{SCHEME_TITLES.get(scheme, scheme)}, {n}²", fontsize=9)
        ax.grid(alpha=0.3)
        if j == 0:
            ax.set_ylabel("probability density")
            ax.legend(fontsize=7)
    fig.suptitle("Initial layouts: nearest-neighbour distances")
    return fig


def fig_sensitivity(table: pd.DataFrame) -> Figure:
    """The ratio error(80²)/error(60²) (left) and noise(80²)/noise(60²) (right) per variant
    and layout, both schemes: above 1 means "80² is worse"."""
    fig, axes = _grid_figure(1, 2, panel=3.6)
    labels = list(dict.fromkeys(table["scheme"] + ": " + table["variant"]))
    for j, (metric, title) in enumerate((("rms_abs_error_over_U", "field error"),
                                         ("profile_noise_over_U", "centreline noise"))):
        ax = axes[0, j]
        for k, d in enumerate(dict.fromkeys(table["distribution"])):
            sub = table[table["distribution"] == d]
            pos = [labels.index(f"{r.scheme}: {r.variant}") + 0.2 * k for r in sub.itertuples()]
            ax.barh(pos, sub[f"{metric}_ratio_80_60"], height=0.2,
                    color=COLOURS.get(d, "0.3"), label=NAMES.get(d, d))
        ax.axvline(1.0, color="k", lw=0.8)
        ax.set_yticks(range(len(labels)), labels, fontsize=7)
        ax.set_xlabel(f"{title} 80² / 60²")
        ax.grid(alpha=0.3, axis="x")
        if j == 0:
            ax.legend(fontsize=7)
    fig.suptitle("Is 80² worse than 60²? Ratios per variant (> 1: worse)")
    return fig
