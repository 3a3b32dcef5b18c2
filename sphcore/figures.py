"""Figure builders: the paper's Figures 1-5 and a few more, from data (never from paths).

Every builder returns a ``matplotlib.figure.Figure`` built with the object API: no pyplot, no
global state, no GUI; PNGs are rendered by the Agg canvas whatever the session's backend.
Axes are non-dimensional (x/L, y/L, u/U, v/U, t U/L). The case grid is flexible: a panel whose
case is missing is left blank with a note. Panel keys are ``(distribution, n)`` tuples; the
paper's figures use the unrelaxed case of the lowest seed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import NullFormatter

from .analysis import DISTRIBUTIONS, CaseFields, case_history_curve, loglog_slope
from .io import atomic_output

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


def _label_grid(axes: np.ndarray, distributions: Sequence[str], resolutions: Sequence[int],
                xlabel: str = "x/L", ylabel: str = "y/L") -> None:
    for i, n in enumerate(resolutions):
        for j, d in enumerate(distributions):
            ax = axes[i, j]
            if i == 0:
                ax.set_title(NAMES.get(d, d), fontsize=10)
            if i == len(resolutions) - 1:
                ax.set_xlabel(xlabel)
            if j == 0:
                ax.set_ylabel(f"{n}×{n}\n{ylabel}")
            ax.tick_params(labelleft=j == 0, labelbottom=i == len(resolutions) - 1,
                           labelsize=7)


def _square(ax: Axes) -> None:
    ax.set_xlim(-0.03, 1.03)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xticks([0, 0.5, 1])
    ax.set_yticks([0, 0.5, 1])
    ax.set_aspect("equal")


def fig_initial(layouts: Mapping[Key, tuple[np.ndarray, np.ndarray]],
                distributions: Sequence[str] = DISTRIBUTIONS,
                resolutions: Sequence[int] = RESOLUTIONS) -> Figure:
    """Figure 1: initial layouts, rows = resolutions, columns = distributions.

    ``layouts[(distribution, n)] = (fluid (N, 2), walls (W, 2))`` in x/L, y/L.
    """
    fig, axes = _grid_figure(len(resolutions), len(distributions))
    for i, n in enumerate(resolutions):
        size = max(0.3, 60.0 / n)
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
        fig.legend(handles, ["fluid particles", "wall particles (at rest)",
                             "lid particles (moving at U)"], loc="outside lower center",
                   ncols=3, fontsize=8)
    fig.suptitle("Initial particle distributions")
    return fig


def fig_error_field(fields: Mapping[Key, tuple[np.ndarray, np.ndarray]], kind: str = "abs",
                    distributions: Sequence[str] = DISTRIBUTIONS,
                    resolutions: Sequence[int] = RESOLUTIONS,
                    vmax: float | None = None) -> Figure:
    """Figures 2 (kind "abs") and 3 (kind "rel"): error maps on one shared colour scale.

    ``fields[(distribution, n)] = (grid (G,), values (G, G) [iy, ix])``, NaN where masked.
    The scale runs from 0 to ``vmax`` (default: the largest value for "abs", the 99th
    percentile over all panels for "rel", whose values blow up near |u_ref| = floor).
    """
    label = {"abs": r"$|\,|u_{SPH}| - |u_{ref}|\,| / U$",
             "rel": r"$|\,|u_{SPH}| - |u_{ref}|\,| / |u_{ref}|$"}[kind]
    values = [v[np.isfinite(v)] for _, v in fields.values()]
    allv = np.concatenate(values) if values else np.array([])
    if vmax is None:
        if allv.size == 0:
            vmax = 1.0
        else:
            vmax = float(allv.max() if kind == "abs" else np.percentile(allv, 99))
    norm = Normalize(vmin=0.0, vmax=vmax if vmax > 0 else 1.0)
    fig, axes = _grid_figure(len(resolutions), len(distributions), extra_right=0.8)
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
    cbar = fig.colorbar(mappable, ax=axes.ravel().tolist(), shrink=0.6, extend=extend)
    cbar.set_label(label)
    title = {"abs": "Absolute", "rel": "Relative"}[kind]
    fig.suptitle(f"{title} velocity-magnitude difference, SPH vs reference")
    return fig


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges of cell-centred coordinates."""
    c = np.asarray(centres, dtype=float)
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


def first_cases(table: pd.DataFrame, relaxed: bool = False) -> pd.DataFrame:
    """Rows of the lowest seed per (distribution, n) among cases with the given relaxed flag."""
    if table.empty:
        return table
    sub = table[table["relaxed"].astype(bool) == relaxed]
    first = sub.groupby(["distribution", "n"])["seed"].transform("min")
    return sub[sub["seed"] == first]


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


def fig_centreline(profiles: pd.DataFrame, line: str,
                   resolutions: Sequence[int] = RESOLUTIONS,
                   distributions: Sequence[str] = DISTRIBUTIONS) -> Figure:
    """Figures 4 (line "v_horizontal") and 5 ("u_vertical"): one panel per resolution, the
    distributions as interpolated lines plus faint particle-band dots, and the reference.

    ``profiles``: the tidy table of ``analysis.profile_frame`` (several cases concatenated).
    """
    cols = 2 if len(resolutions) > 2 else max(len(resolutions), 1)
    rows = max(math.ceil(len(resolutions) / cols), 1)
    fig, axes = _grid_figure(rows, cols, panel=3.0)
    base = first_cases(profiles[profiles["line"] == line]) if not profiles.empty else profiles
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
        ax.set_title(f"{n}×{n}", fontsize=10)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(LINE_LABELS[line][2])
    return fig


def fig_history(curves: Sequence[Mapping[str, Any]],
                distributions: Sequence[str] = DISTRIBUTIONS) -> Figure:
    """Kinetic energy against time of every case, one panel per distribution, on a log scale:
    at 80^2 single particles near the top-right corner flare up to hundreds of U for a few
    steps, which a linear axis would show as the only feature.

    ``curves``: mappings with keys case_id, distribution, n, relaxed, t (t U/L),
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
        ax.set_title(NAMES.get(d, d), fontsize=10)
        ax.set_xlabel("t U/L")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    axes[0, 0].set_ylabel(r"$E_k / (\rho_0 U^2 L^2 / 2)$")
    fig.suptitle("Kinetic energy of the fluid")
    return fig


CONVERGENCE_METRICS = (
    ("rms_abs_error_over_U", "field RMS of e_abs"),
    ("v_horizontal_rms_error_over_U", "RMS error of v/U on y = L/2"),
    ("u_vertical_rms_error_over_U", "RMS error of u/U on x = L/2"),
)


def fig_convergence(metrics: pd.DataFrame,
                    distributions: Sequence[str] = DISTRIBUTIONS) -> Figure:
    """Errors against n (log-log) per distribution, mean ± std over seeds, the fitted slope
    of log(error) against log(n) in the legend. ``metrics``: one row per case."""
    fig, axes = _grid_figure(1, len(CONVERGENCE_METRICS), panel=3.0)
    base = metrics[~metrics["relaxed"].astype(bool)] if not metrics.empty else metrics
    for j, (metric, title) in enumerate(CONVERGENCE_METRICS):
        ax = axes[0, j]
        drawn = positive = False
        for d in distributions:
            sub = base[base["distribution"] == d] if not base.empty else base
            if sub.empty or metric not in sub:
                continue
            g = sub.groupby("n")[metric].agg(["mean", "std"]).reset_index()
            positive |= bool((g["mean"] > 0).any())
            slope = loglog_slope(sub["n"], sub[metric])
            label = f"{ABBREV.get(d, d)} (slope {slope:.2f})" if math.isfinite(slope) \
                else ABBREV.get(d, d)
            ax.errorbar(g["n"], g["mean"], yerr=g["std"].fillna(0.0), marker="o", ms=4,
                        capsize=2, color=COLOURS.get(d, "0.3"), label=label)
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
        ax.set_ylabel(f"{metric}")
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
    ``relax_curve``: (t U/L, E_k / (rho0 U^2 L^2 / 2)) of the relaxation run, if any.
    """
    fig, axes = _grid_figure(2, 2, panel=3.0)
    style = {"relaxed": COLOURS["relaxed"], "unrelaxed": COLOURS["random"],
             "regular": COLOURS["regular"]}
    present = {k: v for k, v in cases.items() if v}
    for ax, line in zip(axes[0], ("v_horizontal", "u_vertical"), strict=True):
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
        ax.set_title(LINE_LABELS[line][2], fontsize=9)
        ax.legend(fontsize=7)
    ax = axes[1, 0]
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
                      ["field RMS\ne_abs", "centreline\nRMS error", "centreline\nnoise"],
                      fontsize=7)
        ax.set_ylabel("value / U")
        ax.legend(fontsize=7)
        ax.set_title("Errors and noise", fontsize=9)
    ax = axes[1, 1]
    if relax_curve is None or len(relax_curve[0]) == 0:
        _note(ax, "no relaxation history given")
    else:
        ax.plot(relax_curve[0], relax_curve[1], color=COLOURS["relaxed"])
        ax.set_yscale("log" if np.nanmin(relax_curve[1]) > 0 else "linear")
        ax.set_xlabel("t U/L (relaxation phase)")
        ax.set_ylabel(r"$E_k / (\rho_0 U^2 L^2 / 2)$")
        ax.set_title("Kinetic energy during relaxation", fontsize=9)
        ax.grid(alpha=0.3)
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


def save_figure(fig: Figure, paths: Iterable[str | Path], dpi: int = 200) -> None:
    """Save a figure to each path (format from the suffix), each atomically."""
    for path in paths:
        path = Path(path)
        with atomic_output(path) as tmp:
            fig.savefig(tmp, format=path.suffix.lstrip("."), dpi=dpi)


FIGURE_NAMES = (
    "fig1_initial",
    "fig2_abs_error",
    "fig3_rel_error",
    "fig4_v_horizontal_centreline",
    "fig5_u_vertical_centreline",
    "fig_history",
    "fig_convergence",
    "fig_relaxation",
    "fig_reference",
)


def _paper_cases(cases: Sequence[CaseFields]) -> dict[Key, CaseFields]:
    """Unrelaxed case of the lowest seed per (distribution, n)."""
    out: dict[Key, CaseFields] = {}
    for c in sorted(cases, key=lambda c: c.meta["seed"]):
        key = (c.meta["distribution"], int(c.meta["n"]))
        if not c.meta["relaxed"] and key not in out:
            out[key] = c
    return out


def relaxation_cases(metrics: pd.DataFrame) -> dict[str, str | None]:
    """The first relaxed case of a metrics table, its unrelaxed twin (same distribution, n,
    seed) and the regular case at the same n (lowest seed); None where absent."""
    out: dict[str, str | None] = {"relaxed": None, "unrelaxed": None, "regular": None}
    if metrics.empty:
        return out
    rel = metrics[metrics["relaxed"].astype(bool)]
    if rel.empty:
        return out
    r = rel.sort_values(["n", "seed"]).iloc[0]
    out["relaxed"] = str(r["case_id"])
    base = metrics[~metrics["relaxed"].astype(bool)]
    twin = base[(base["distribution"] == r["distribution"]) & (base["n"] == r["n"])
                & (base["seed"] == r["seed"])]
    reg = base[(base["distribution"] == "regular") & (base["n"] == r["n"])].sort_values("seed")
    out["unrelaxed"] = str(twin.iloc[0]["case_id"]) if not twin.empty else None
    out["regular"] = str(reg.iloc[0]["case_id"]) if not reg.empty else None
    return out


def study_figures(cases: Sequence[CaseFields], metrics: pd.DataFrame, profiles: pd.DataFrame,
                  distributions: Sequence[str] = DISTRIBUTIONS,
                  resolutions: Sequence[int] = RESOLUTIONS,
                  reference: tuple[np.ndarray, np.ndarray, np.ndarray,
                                   tuple[float, float] | None] | None = None,
                  relax_curves: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None
                  ) -> dict[str, Figure]:
    """Every figure of the study, keyed by ``FIGURE_NAMES``.

    ``cases``: the fields of every case; ``metrics`` / ``profiles``: the aggregate tables;
    ``reference``: (grid, u/U, v/U, vortex centre) for fig_reference (a note when None);
    ``relax_curves``: {relaxed case id: (t U/L, E_k / E_lid)} of the relaxation runs.
    """
    paper = _paper_cases(cases)
    figs = {
        "fig1_initial": fig_initial({k: (c.initial_x, c.walls_x) for k, c in paper.items()},
                                    distributions, resolutions),
        "fig2_abs_error": fig_error_field({k: (c.grid, c.e_abs) for k, c in paper.items()},
                                          "abs", distributions, resolutions),
        "fig3_rel_error": fig_error_field({k: (c.grid, c.e_rel) for k, c in paper.items()},
                                          "rel", distributions, resolutions),
        "fig4_v_horizontal_centreline": fig_centreline(profiles, "v_horizontal", resolutions,
                                                       distributions),
        "fig5_u_vertical_centreline": fig_centreline(profiles, "u_vertical", resolutions,
                                                     distributions),
    }
    curves = []
    for c in cases:
        t, ke = case_history_curve(c)
        curves.append({**{k: c.meta[k] for k in ("case_id", "distribution", "n", "relaxed")},
                       "t": t, "ke": ke})
    figs["fig_history"] = fig_history(curves, distributions)
    figs["fig_convergence"] = fig_convergence(metrics, distributions)
    which = relaxation_cases(metrics)
    curve = (relax_curves or {}).get(which["relaxed"] or "")
    figs["fig_relaxation"] = fig_relaxation(profiles, metrics, which, curve)
    if reference is None:
        fig = Figure(figsize=(5.2, 4.4))
        _note(fig.subplots(), "no reference given")
        figs["fig_reference"] = fig
    else:
        figs["fig_reference"] = fig_reference(*reference)
    return figs
