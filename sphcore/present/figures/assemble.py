"""Every figure of the study from the post outputs (``study_figures``, keyed by FIGURE_NAMES)
and ``save_figure``; the builders themselves live in paper_figures and extra."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from sphcore.files.runs import atomic_output
from sphcore.params import DISTRIBUTIONS
from sphcore.post.case_fields import CaseFields
from sphcore.post.metrics import case_history_curve
from sphcore.present.figures.extra import (
    CONVERGENCE_METRICS,
    fig_convergence,
    fig_history,
    fig_reference,
    fig_relaxation,
)
from sphcore.present.figures.paper_figures import (
    fig_centreline,
    fig_error_field,
    fig_initial,
    first_cases,
)
from sphcore.present.figures.plotting import RESOLUTIONS, Key, _note
from sphcore.present.names import FIGURE_NAMES

__all__ = [
    "CONVERGENCE_METRICS",
    "FIGURE_NAMES",
    "RESOLUTIONS",
    "fig_centreline",
    "fig_convergence",
    "fig_error_field",
    "fig_history",
    "fig_initial",
    "fig_reference",
    "fig_relaxation",
    "first_cases",
    "relaxation_cases",
    "save_figure",
    "study_figures",
]


def save_figure(fig: Figure, paths: Iterable[str | Path], dpi: int = 200) -> None:
    """Save a figure to each path (format from the suffix), each atomically. The layout of
    the first save is kept for the others: every format then shows the same layout, and
    the constrained layout (a third of a figure's time) is solved once."""
    for path in map(Path, paths):
        with atomic_output(path) as tmp:
            fig.savefig(tmp, format=path.suffix.lstrip("."), dpi=dpi)
        fig.set_layout_engine("none")  # keep the positions just drawn (a no-op after the first)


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
    ``relax_curves``: {relaxed case id: (time [s], E_k / E_lid)} of the relaxation runs.
    The paper's figures use the unrelaxed case of the lowest seed per (distribution, n); a
    panel whose case is missing is left blank with a note.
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
