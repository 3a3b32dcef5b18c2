"""Report sections on the results: reference validation, figures (headline, animations, the
paper's figures per scheme, layout quality, sensitivity) and performance, each as plain template
data (the pre-relaxation section is report_relaxation.py)."""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from sphcore.present.names import (
    EXTRA_FIGURES,
    FIGURE_SUBJECTS,
    HEADLINE_NAMES,
    LAYOUT_QUALITY_NAME,
    MAIN_FIGURES,
    REFERENCE_FIGURE,
    SCHEME_TITLES,
    SENSITIVITY_NAME,
    STRIP_NAME,
)
from sphcore.present.report.formatting import (
    PathLike,
    _num,
    cell,
    column_formatter,
    embed_png,
    fmt,
    png_size,
    print_width,
    table,
)
from sphcore.present.report.tables import LAYOUT_NAMES

# Literature values for Stokes flow in the unit cavity (psi in U L, lengths in L).
LITERATURE = {
    "psi_min": -0.10008,
    "vortex_x_over_L": 0.5,
    "vortex_y_over_L": 0.765,
}
# The velocity change a Navier-Stokes solve at Re = 1 makes against Stokes flow
# (docs/reference.md: "At Re = 1 inertia changes the velocity by about 2e-3 U").
NAVIER_STOKES_DIFFERENCE = 2e-3
PAPER_FIGURE_NUMBERS = {name: k for k, name in enumerate(MAIN_FIGURES, start=1)}
# tallest printed panel of a stacked pair of per-scheme figures [mm]: two and a caption fit
PAIR_HEIGHT_MM = 112.0
STRIP_HEIGHT_MM = 122.0  # a particle strip (Figure 3 of the report) of four runs
# an A4 page's text height (summary.css margins 14 and 15 mm) and what a figure's caption and
# each panel's label take of it [mm]: k stacked panels share what is left
TEXT_HEIGHT_MM, CAPTION_MM, PANEL_LABEL_MM = 268.0, 24.0, 8.0


def stacked_height_mm(panels: int) -> float:
    """Tallest printed panel [mm] when ``panels`` per-scheme panels stack on one page."""
    share = (TEXT_HEIGHT_MM - CAPTION_MM) / max(panels, 1) - PANEL_LABEL_MM
    return min(PAIR_HEIGHT_MM, share)


def reference_section(summary_path: PathLike | None, digits: int, notes: list[str],
                      errors: Sequence[float] = (),
                      biases: Mapping[str, Sequence[float]] | None = None) -> dict[str, Any]:
    """Our reference next to the literature values, the Stokes / Navier-Stokes difference
    against the range of the SPH field ``errors`` and of the regular lattice's centreline
    ``biases`` (scheme -> values), and the other numbers it reports."""
    ns_text = (f"At Re = 1 a steady Navier–Stokes solve differs from Stokes flow by about "
               f"{NAVIER_STOKES_DIFFERENCE:.0e}".replace("e-0", "e-") + " U (docs/reference.md, "
               "same mesh; reference.navier_stokes: true switches)")
    errs = [float(e) for e in errors if e is not None and math.isfinite(float(e))]
    if errs:
        ns_text += (f"; the SPH field errors, {fmt(min(errs), 2)}–{fmt(max(errs), 2)} U, are "
                    f"{fmt(min(errs) / NAVIER_STOKES_DIFFERENCE, 2)}–"
                    f"{fmt(max(errs) / NAVIER_STOKES_DIFFERENCE, 2)} times larger, so the "
                    "choice of reference does not change a field-error comparison")
    # a bias within twice the Stokes/Navier-Stokes difference: say what the rerun showed
    close = {k: [float(b) for b in v if math.isfinite(float(b))]
             for k, v in (biases or {}).items()}
    close = {k: v for k, v in close.items() if v and min(v) < 2 * NAVIER_STOKES_DIFFERENCE}
    if close:
        listed = " and ".join(f"under {k} {fmt(min(v), 2)}–{fmt(max(v), 2)} U"
                              for k, v in close.items())
        ns_text += (". The centreline bias of the regular lattice is of the size of that "
                    f"difference ({listed}), but it is not the reference's: at the default "
                    "configuration a rerun against the Navier–Stokes reference moves every "
                    "bias by less than 1e-4 U and changes no verdict (docs/reference.md)")
    if summary_path is None or not Path(summary_path).exists():
        notes.append(f"Reference summary {summary_path} is missing.")
        return {"available": False, "table": None, "other": None, "mesh": "–", "seconds": "–",
                "kind": "Stokes", "ns_text": ns_text + "."}
    data = json.loads(Path(summary_path).read_text())
    rows = []
    labels = {
        "psi_min": "ψ_min / (U L)",
        "vortex_x_over_L": "vortex centre x / L",
        "vortex_y_over_L": "vortex centre y / L",
    }
    for key, label in labels.items():
        ours = _num(data.get(key))
        lit = LITERATURE[key]
        diff = ours - lit if ours is not None else None
        rows.append([label, cell(ours, digits=5), cell(lit, digits=5), cell(diff, digits=2)])
    re = _num(data.get("re"))
    kind = "Stokes" if re is None or not math.isfinite(re) else f"Navier–Stokes at Re = {fmt(re)}"
    wanted = {"u_min": "min u/U on x = L/2", "u_min_y_over_L": "its height y/L",
              "v_max": "max v/U on y = L/2", "v_max_x_over_L": "its position x/L",
              "v_min": "min v/U on y = L/2", "v_min_x_over_L": "its position x/L",
              "corner_eddy_psi": "corner-eddy ψ_max / (U L)", "residual": "solver residual"}
    other = [[label, cell(_num(data[k]), digits=digits)] for k, label in wanted.items()
             if k in data]
    return {
        "available": True,
        "table": table(["quantity", "this reference", "literature (Stokes)", "difference"],
                       rows),
        "other": table(["quantity", "value"], other, digits) if other else None,
        "mesh": fmt(data.get("mesh")),
        "seconds": fmt(_num(data.get("solve_seconds")), 3),
        "kind": kind,
        "ns_text": ns_text + ".",
    }


def _png_entry(path: PathLike | None, name: str, notes: list[str], what: str,
               screen: bool = True) -> dict[str, Any]:
    """A figure's template entry: ``src`` the PNG file as it is (the PDF prints it in full
    colour); ``screen_png`` its path where the web page shows it, so that the page can carry
    the palette re-encoding instead (formatting.use_compact_pngs)."""
    entry: dict[str, Any] = {"src": None, "missing": "", "print_width": 100.0}
    if path is None or not Path(path).exists():
        entry["missing"] = f"{name}.png was not produced"
    else:
        try:
            entry["src"] = embed_png(path)
            if screen:
                entry["screen_png"] = str(path)
            entry["print_width"] = print_width(png_size(path))
        except (OSError, ValueError) as exc:
            entry["missing"] = str(exc)
    if entry["missing"]:
        notes.append(f"Figure {what}: {entry['missing']}.")
    return entry


SEED_NOTES = {
    "fig_schemes": "Error bars: the range (min–max) over the {k} seeds.",
    "fig_convergence": "Error bars: ± one standard deviation over the {k} seeds.",
    "fig_over_time": "Each line is the mean over the {k} seeds.",
}


def seeds_note(name: str, n_seeds: int) -> str:
    """What the error bars of a figure are with several seeds, or that there are none; the
    per-case figures say which seed they show."""
    if n_seeds <= 1:
        return " One seed: every point is a single realisation, without error bars." \
            if name in SEED_NOTES else ""
    if name in SEED_NOTES:
        return " " + SEED_NOTES[name].format(k=n_seeds)
    if name in (*MAIN_FIGURES, "fig_relaxation", STRIP_NAME):
        return f" With {n_seeds} seeds the lowest seed of each case is shown."
    return ""


def figures_section(figures: Mapping[str, PathLike | None], captions: Mapping[str, str],
                    schemes: Sequence[str], notes: list[str], n_seeds: int = 1,
                    animations: Mapping[str, Mapping[str, PathLike]] | None = None,
                    strip_n: int = 60) -> dict[str, Any]:
    """Embedded figures: the headline figures (both schemes), the particle animations
    (HTML) and frame strips (PDF), the paper's Figures 1-5 and the extra figures per scheme
    (``figures`` keyed "{scheme}/{name}"), and the reference figure once. Missing figures
    are listed, not fatal."""
    number = 0
    headline = []
    for name in HEADLINE_NAMES:
        number += 1
        entry = {"name": name, "number": f"Figure {number}",
                 "caption": captions.get(name, "") + seeds_note(name, n_seeds),
                 **_png_entry(figures.get(name), name, notes, name)}
        headline.append(entry)
    number += 1
    particles = {"number": f"Figure {number}",
                 "caption": captions.get(STRIP_NAME, "") + seeds_note(STRIP_NAME, n_seeds),
                 "name": STRIP_NAME, "schemes": []}
    for s in schemes:
        strip = figures.get(f"{s}/{STRIP_NAME}")
        gifs = []
        for d in ("regular", "pseudorandom", "random"):
            cases = (animations or {}).get(s, {})
            path = cases.get(f"{d}_{strip_n}") or next(
                (p for k, p in sorted(cases.items()) if k.startswith(f"{d}_{strip_n}_s")
                 and not k.endswith(("_relaxed", "_packed"))), None)
            if path is not None and Path(path).exists():
                gifs.append({"label": f"{LAYOUT_NAMES[d]} {strip_n}²",
                             "src": "data:image/gif;base64,"
                                    + base64.b64encode(Path(path).read_bytes()).decode()})
        entry = {"scheme": s, "title": SCHEME_TITLES.get(s, s), "gifs": gifs,
                 # the strips stand in for the animations in the PDF only
                 "strip": _png_entry(strip, f"{s}/{STRIP_NAME}", notes, f"{s}/{STRIP_NAME}",
                                     screen=False)
                 if strip is not None or animations is not None else None}
        if entry["strip"] and entry["strip"]["src"]:
            # tall enough that the strip's 12 pt labels print at 7 pt (animate._STRIP)
            entry["strip"]["print_width"] = print_width(png_size(strip),
                                                        max_height_mm=STRIP_HEIGHT_MM)
        particles["schemes"].append(entry)
    particles["any"] = any(e["gifs"] or (e["strip"] and e["strip"]["src"])
                           for e in particles["schemes"])

    ref_key = next((f"{s}/{REFERENCE_FIGURE}" for s in schemes
                    if figures.get(f"{s}/{REFERENCE_FIGURE}") is not None), REFERENCE_FIGURE)
    number += 1
    reference = {"name": REFERENCE_FIGURE, "number": f"Figure {number}",
                 "caption": captions.get(REFERENCE_FIGURE, ""),
                 **_png_entry(figures.get(ref_key) or figures.get(REFERENCE_FIGURE),
                              REFERENCE_FIGURE, notes, REFERENCE_FIGURE)}
    if reference["src"]:
        reference["print_width"] = print_width(
            png_size(figures.get(ref_key) or figures[REFERENCE_FIGURE]), max_height_mm=92.0)
    per_scheme = []
    for name in (*MAIN_FIGURES, *EXTRA_FIGURES):
        number += 1
        paper_no = PAPER_FIGURE_NUMBERS.get(name)
        caption = captions.get(name, "") + seeds_note(name, n_seeds)
        panels = []
        sizes = []
        shown: dict[str, dict[str, Any]] = {}  # PNG bytes -> the panel already showing them
        for k, s in enumerate(schemes):
            key = f"{s}/{name}"
            entry = {"scheme": s, "title": SCHEME_TITLES.get(s, s), "letter": "abcdefgh"[k],
                     **_png_entry(figures.get(key), key, notes, key)}
            entry["label"] = f"Figure {number}{entry['letter']}"
            if entry["src"] and entry["src"] in shown:
                # the same picture under two schemes (the initial layouts under tvf and
                # delta, with the same walls): shown once, labelled with both
                first = shown[entry["src"]]
                first["label"] += f", {number}{entry['letter']}"
                first["title"] += f" and {entry['title']}"
                continue
            if entry["src"]:
                shown[entry["src"]] = entry
                size = png_size(figures[key])
                sizes.append(size)
                # stacked panels: each short enough that all of a figure's fit one page
                entry["print_width"] = print_width(size,
                                                   max_height_mm=stacked_height_mm(len(schemes)))
            panels.append(entry)
        # portrait figures (the 4 x 3 grids) print side by side, the others stacked
        side = len(schemes) > 1 and bool(sizes) and all(h >= 1.05 * w for w, h in sizes)
        per_scheme.append({"name": name, "number": f"Figure {number}",
                           "paper_figure": f"the paper's Figure {paper_no}" if paper_no else "",
                           "caption": caption, "panels": panels,
                           "layout": "side" if side else "stack"})
    # the figures that exist only where their workflow step ran, numbered on from the others
    single: dict[str, dict[str, Any] | None] = {}
    for name in (LAYOUT_QUALITY_NAME, SENSITIVITY_NAME):
        single[name] = None
        if figures.get(name) is not None:
            number += 1
            single[name] = {"name": name, "number": f"Figure {number}",
                            "caption": captions.get(name, ""),
                            **_png_entry(figures[name], name, notes, name)}
    quality, sensitivity = single[LAYOUT_QUALITY_NAME], single[SENSITIVITY_NAME]
    return {"headline": headline, "particles": particles, "per_scheme": per_scheme,
            "reference": reference, "quality": quality, "sensitivity": sensitivity,
            "subjects": FIGURE_SUBJECTS}


def benchmark_totals(bench_dir: PathLike | None) -> dict[str, Any]:
    """Sum of the ``s`` column of every Snakemake benchmark file, in total and per stage
    (the first directory level under ``bench_dir``)."""
    if bench_dir is None or not Path(bench_dir).is_dir():
        return {"total": None, "files": 0, "table": None}
    per_stage: dict[str, list[float]] = {}
    for path in sorted(Path(bench_dir).rglob("*.tsv")):
        try:
            df = pd.read_csv(path, sep="\t")
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
            continue
        if "s" not in df:
            continue
        rel = path.relative_to(bench_dir)
        stage = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        secs = pd.to_numeric(df["s"], errors="coerce").dropna()
        # several rows = repeated benchmark runs; count their mean once
        per_stage.setdefault(stage, []).append(float(secs.mean()) if len(secs) else 0.0)
    if not per_stage:
        return {"total": None, "files": 0, "table": None}
    rows = [[stage, len(v), sum(v)] for stage, v in sorted(per_stage.items())]
    total = sum(r[2] for r in rows)
    f = column_formatter([r[2] for r in rows], 3)
    return {"total": total, "files": sum(r[1] for r in rows), "total_text": fmt(total, 4),
            "hours_text": fmt(total / 3600, 3),
            "table": {"header": ["stage", "jobs", "job time [s]"],
                      "rows": [[cell(a), cell(b), {"text": f(c), "cls": "num", "title": ""}]
                               for a, b, c in rows], "cls": ""}}


def performance_section(metrics: pd.DataFrame, schemes: Sequence[str],
                        bench_dir: PathLike | None) -> dict[str, Any]:
    """Wall time and throughput per scheme and resolution (mean over the layouts and seeds),
    and the workflow total from the benchmark files."""
    if "wall_seconds" not in metrics:
        return {"table": None, "run_total_text": "–", "bench": benchmark_totals(bench_dir)}
    df = metrics.copy()
    cols = [("wall_seconds", "wall time per run [s]"), ("steps_done", "steps"),
            ("particle_steps_per_second", "particle-steps per second")]
    cols = [(c, lab) for c, lab in cols if c in df]
    g = df.groupby(["scheme", "n"], sort=False)[[c for c, _ in cols]].mean().reset_index()
    fmts = {c: column_formatter(g[c], 3) for c, _ in cols}
    rows: list[Any] = []
    for s in schemes:
        sub = g[g["scheme"] == s].sort_values("n")
        if sub.empty:
            continue
        rows.append({"group": f"{s} scheme"})
        for _, r in sub.iterrows():
            rows.append([{"text": f"{int(r['n'])}²", "cls": "num", "title": ""}] + [
                {"text": fmts[c](r[c]), "cls": "num", "title": ""} for c, _ in cols])
    total = float(pd.to_numeric(df["wall_seconds"], errors="coerce").sum())
    return {"table": {"header": ["n"] + [lab for _, lab in cols], "rows": rows, "cls": ""},
            "run_total_text": fmt(total, 4), "bench": benchmark_totals(bench_dir)}
