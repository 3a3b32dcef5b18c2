"""The whole report: ``gather`` reads every output into one context dict, ``render_html`` fills
the Jinja2 template, ``render_report`` writes the self-contained HTML and its A4 PDF."""

from __future__ import annotations

import datetime as _dt
import logging
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pandas as pd

from sphcore.files.runs import write_atomically
from sphcore.present.names import CAPTIONS
from sphcore.present.report.answer import answer_section, post_config, without_n
from sphcore.present.report.bias import bias_context, lattice_biases
from sphcore.present.report.coherent import coherent_context
from sphcore.present.report.formatting import (
    PathLike,
    _block,
    _read_csv,
    fmt,
    prepare_compact_pngs,
    screen_pngs,
    use_compact_pngs,
)
from sphcore.present.report.page_layout import layout_problems, page_facts
from sphcore.present.report.provenance import provenance_section
from sphcore.present.report.relaxation import relaxation_section
from sphcore.present.report.sections import (
    LITERATURE,
    figures_section,
    performance_section,
    reference_section,
)
from sphcore.present.report.sensitivity import sensitivity_section
from sphcore.present.report.setup import (
    annotated_yaml,
    scheme_descriptions,
    study_summary,
    timestep_section,
)
from sphcore.present.report.tables import MERGED_SPACING, case_groups, metrics_table

log = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parents[3]
DEFAULT_TEMPLATE = ROOT / "workflow" / "report" / "summary.html.j2"
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


SECTION_NAMES = {
    "answer": "Regular or random? The answer per scheme",
    "claims": "The claims in detail",
    "headline": "The answer in figures",
    "doubts": "Doubtful runs: the 80² artefacts and run health",
    "metrics": "Errors and noise",
    "schemes": "The schemes and the study",
    "reference": "Reference solution",
    "figures": "The paper's figures, per scheme",
    "relaxation": "Pre-relaxation and packed starts",
    "sensitivity": "Sensitivity: time step and sound speed",
    "performance": "Performance",
    "appendix": "Provenance and configuration",
}


def section_titles(absent: Sequence[str] = ()) -> dict[str, str]:
    """The report's section titles, numbered in order without the ``absent`` ones (a study
    without sensitivity runs has no sensitivity section); the appendix is 'A'."""
    keys = [k for k in SECTION_NAMES if k not in absent]
    return {k: f"{'A' if k == 'appendix' else i} {SECTION_NAMES[k]}"
            for i, k in enumerate(keys, start=1)}


SECTION_TITLES = section_titles()


def report_options(config: Mapping[str, Any]) -> dict[str, Any]:
    """The ``report:`` block with defaults filled in."""
    block = _block(config, "report")
    return {
        "title": block.get("title") or _schema_default("report", "title"),
        "significant_digits": int(block.get("significant_digits", 4)),
        "captions": {**CAPTIONS, **dict(block.get("captions", {}))},
        "benchmarks_dir": block.get("benchmarks_dir", "benchmarks"),
    }


def _schema_default(block: str, key: str) -> str:
    """The schema's default of ``block.key`` (one source for defaults), '' without a schema."""
    schema = _schema() or {}
    return str(schema.get("properties", {}).get(block, {}).get("properties", {})
               .get(key, {}).get("default", ""))


def _schema() -> dict[str, Any] | None:
    from sphcore.study.config import load_schema

    try:
        return load_schema(SCHEMA)
    except (OSError, ValueError):
        return None


def _keyed(paths: Mapping[str, PathLike] | Sequence[PathLike]) -> dict[str, PathLike]:
    """Run files keyed "{scheme}/{case}" (a list takes both from the path .../{scheme}/{case}/x)."""
    if isinstance(paths, Mapping):
        return dict(paths)
    return {f"{Path(p).parent.parent.name}/{Path(p).parent.name}": p for p in paths}


def _animations(paths: Mapping[str, Mapping[str, PathLike]] | Sequence[PathLike] | None
                ) -> dict[str, dict[str, PathLike]]:
    """{scheme: {case: gif}} from results/animations/{scheme}/{case}.gif paths."""
    if paths is None:
        return {}
    if isinstance(paths, Mapping):
        return {s: dict(v) for s, v in paths.items()}
    out: dict[str, dict[str, PathLike]] = {}
    for p in paths:
        out.setdefault(Path(p).parent.name, {})[Path(p).stem] = p
    return out


def gather(
    metrics: PathLike,
    claims: PathLike | None,
    figures: Mapping[str, PathLike | None],
    reference_summary: PathLike | None,
    *,
    config: Mapping[str, Any] | None = None,
    metrics_summary: PathLike | None = None,
    claim_parts: PathLike | None = None,
    metrics_over_time: PathLike | None = None,
    animations: Mapping[str, Mapping[str, PathLike]] | Sequence[PathLike] | None = None,
    relax_files: Mapping[str, PathLike] | Sequence[PathLike] = (),
    config_files: Sequence[PathLike] = (),
    benchmarks_dir: PathLike | None = None,
    repo_dir: PathLike | None = ROOT,
    sensitivity: PathLike | None = None,
) -> dict[str, Any]:
    """Read every input and return the template context (plain data, already formatted).

    ``figures`` maps "{scheme}/{name}" (per-scheme figures and frame strips) and "{name}"
    (the headline figures) to PNG paths; ``animations`` are the GIFs
    results/animations/{scheme}/{case}.gif; ``relax_files`` maps "{scheme}/{case}" to a
    relaxation run file (a plain list takes both from the path). ``metrics_over_time``
    lets the report re-judge the claims without the 80² runs. ``benchmarks_dir`` defaults
    to the ``report.benchmarks_dir`` key, relative to ``repo_dir``. ``sensitivity`` is
    results/sensitivity/sensitivity.csv where the sensitivity studies were run (its figure
    comes as ``figures["fig_sensitivity"]``); without it the section says how to run them.

    Every input except the metrics table may be missing: a missing piece becomes a note in
    the report, never an exception, so that a small test configuration still gets a report."""
    config = dict(config or {})
    opts = report_options(config)
    digits = max(2, opts["significant_digits"] - 1)
    notes: list[str] = []

    metrics_df = _read_csv(metrics, "metrics table", notes)
    if metrics_df is None:
        raise FileNotFoundError(f"metrics table {metrics} is missing or unreadable; run the "
                                "tables step first")
    claims_df = _read_csv(claims, "claims table", notes) if claims is not None else None
    if claims is None:
        notes.append("No claims table was given.")
    parts_df = _read_csv(claim_parts, "claim parts table", notes) \
        if claim_parts is not None else None
    summary_df = None
    if metrics_summary is not None and Path(metrics_summary).exists():
        summary_df = _read_csv(metrics_summary, "metrics summary", notes)
    series_df = _read_csv(metrics_over_time, "metrics over time", notes) \
        if metrics_over_time is not None else None

    study = _block(config, "study")
    schemes = [s for s in (study.get("schemes") or []) if s in set(metrics_df["scheme"])] \
        or list(dict.fromkeys(metrics_df["scheme"].astype(str)))
    resolutions = [int(n) for n in (study.get("resolutions")
                                    or sorted(metrics_df["n"].unique()))]
    relax_files = _keyed(relax_files)
    if benchmarks_dir is None and repo_dir is not None:
        benchmarks_dir = Path(repo_dir) / opts["benchmarks_dir"]
    try:
        cfg = post_config(config)
    except ValueError as exc:
        notes.append(f"The postprocessing block could not be read ({exc}); defaults used.")
        config = {**config, "postprocessing": {}}
        cfg = post_config(config)

    if series_df is not None:
        # one value per quantity: the claims' average over the last instants, everywhere
        from sphcore.post.study_tables import quoted_metrics

        metrics_df = quoted_metrics(metrics_df, series_df, cfg)
    groups = case_groups(metrics_df, summary_df, schemes)
    n_seeds = int(metrics_df["seed"].nunique()) if "seed" in metrics_df else 1
    timestep = timestep_section(config, schemes, resolutions)
    no80 = without_n(series_df, config, notes=notes)
    if series_df is None:
        notes.append("Without the metrics over time the claims cannot be re-judged without "
                     "the 80² runs.")
    coherent = coherent_context(series_df, schemes, cfg, resolutions, relax_files)
    # the coherent error is shown in the metrics section, which no absent section renumbers
    answer = answer_section(groups, claims_df, no80, parts_df, schemes, config, timestep,
                            coherent["own_flow"],
                            "section " + SECTION_TITLES["metrics"].split()[0])
    # an artefact run is never the "best" of a column
    artefacts = {s["scheme"]: s["doubt"].groups for s in answer["schemes"]}
    tables = {name: metrics_table(groups, name, schemes, claim_min_n=cfg.claim_min_n,
                                  steady_tolerance=cfg.steady_tolerance, digits=digits,
                                  artefacts=artefacts)
              for name in ("errors", "noise", "health")}
    relaxation = relaxation_section(relax_files, groups, config, digits, notes)
    strip_n = 60 if 60 in resolutions else max(resolutions)
    schema = _schema()
    figures_ctx = figures_section(figures, opts["captions"], schemes, notes, n_seeds,
                                  _animations(animations), strip_n)
    numbers = {f["name"]: f["number"] for f in figures_ctx["per_scheme"]}
    sensitivity_ctx = sensitivity_section(sensitivity, notes)
    context = {
        "title": opts["title"],
        "date": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "sections": section_titles(() if sensitivity_ctx else ("sensitivity",)),
        "schemes": schemes,
        "answer": answer,
        "post": cfg.to_dict(),
        "study": study_summary(config, metrics_df, schemes),
        "descriptions": scheme_descriptions(config, schemes),
        "timestep": timestep,
        "reference": reference_section(
            reference_summary, digits + 1, notes,
            groups.loc[groups["complete"] > 0, "common_rms_error_over_U"].tolist()
            if "common_rms_error_over_U" in groups else (), lattice_biases(groups, schemes, cfg)),
        "literature": LITERATURE,
        "figures": figures_ctx,
        "tables": tables,
        "doubts": doubts_context(groups, answer, timestep, numbers, post_config(config)),
        "bias": bias_context(groups, schemes, cfg, artefacts=artefacts),
        "coherent": coherent,
        "n_seeds": n_seeds,
        "relaxation": relaxation,
        "sensitivity": sensitivity_ctx,
        "performance": performance_section(metrics_df, schemes, benchmarks_dir),
        "provenance": provenance_section(config, config_files, repo_dir,
                                         annotated_yaml(config, schema) if config else None,
                                         relaxation["attrs"]),
        "n_cases": len(metrics_df),
        "common_mask_share": ", ".join(
            f"{s} {fmt(float(v), 2)}" for s, v in
            metrics_df.groupby("scheme", sort=False)["common_mask_share"].first().items())
        if "common_mask_share" in metrics_df and len(metrics_df) else "–",
        "notes": notes,
    }
    return context


def _merged_runs(sub: pd.DataFrame) -> list[str]:
    """The runs of one scheme whose fluid particles came closer than MERGED_SPACING spacings
    at some time (history_min_distance_over_spacing)."""
    col = "history_min_distance_over_spacing"
    if col not in sub:
        return []
    low = sub[pd.to_numeric(sub[col], errors="coerce") < MERGED_SPACING]
    return [f"{r['distribution']}_{int(r['n'])}"
            + ("" if r.get("start", "layout") == "layout" else f"_{r['start']}")
            for _, r in low.iterrows()]


def doubts_context(groups: pd.DataFrame, answer: Mapping[str, Any],
                   timestep: Mapping[str, Any], numbers: Mapping[str, str],
                   cfg: Any) -> dict[str, Any]:
    """Per scheme, the facts of the doubtful runs for section 4 (from the metrics table)."""
    out = []
    for entry in answer["schemes"]:
        s, d = entry["scheme"], entry["doubt"]
        sub = groups[groups["scheme"] == s]
        top = sub["n"].max() if len(sub) else None
        fine = sub[sub["n"] == top] if top is not None else sub
        facts = []
        ratio = timestep.get("viscous_ratio", {}).get(s, {}).get(int(top)) if top else None
        if ratio is not None:
            facts.append(f"dt is {ratio:.2f}× the viscous limit 0.125h²/ν at {int(top)}²")
        if "max_speed_over_U" in fine and len(fine):
            v = pd.to_numeric(fine["max_speed_over_U"], errors="coerce")
            facts.append(f"the fastest particle of the final state at {int(top)}² moves at "
                         f"{fmt(float(v.min()), 3)}–{fmt(float(v.max()), 3)} U")
        if "max_abs_error_over_U" in fine and len(fine):
            v = pd.to_numeric(fine["max_abs_error_over_U"], errors="coerce")
            facts.append(f"the max error at {int(top)}² is {fmt(float(v.min()), 2)}–"
                         f"{fmt(float(v.max()), 2)} U over the last instants ("
                         f"{numbers.get('fig2_abs_error', 'the error maps')}, section 8, shows "
                         f"where at the final one)")
        unsteady = d.unsteady
        steady = [f"{r['distribution']}_{int(r['n'])}"
                  + ("" if r["start"] == "layout" else f"_{r['start']}")
                  for _, r in sub.iterrows() if r["steady"] is True or r["steady"] == 1]
        if len(unsteady) > len(sub) / 2:
            facts.append(f"steady at the end: {len(steady)} of {len(sub)} runs"
                         + (f" ({', '.join(steady)})" if steady else ""))
        else:
            facts.append("not steady at the end: " + (", ".join(unsteady) if unsteady
                                                      else "none"))
        if d.hot:
            facts.append(f"particles faster than {cfg.hot_speed:g} U at the end: " + ", ".join(
                f"{name} ({fmt(v, 3)} U)" for name, v in d.hot))
        merged = _merged_runs(sub)
        if merged:
            facts.append(f"fluid particles merge (two closer than {MERGED_SPACING:g} Δ) during "
                         + ", ".join(merged) + ": they count in the verdicts, since merging is "
                         "not an artefact criterion (why: docs/findings.md)")
        out.append({"scheme": s, "facts": facts, "affected": entry["affected"],
                    "unsteady": unsteady, "title": entry["title"]})
    return {"schemes": out}


def render_html(context: Mapping[str, Any], template: PathLike = DEFAULT_TEMPLATE,
                css: PathLike | None = None, medium: str = "both") -> str:
    """Fill the Jinja2 template with ``context``; the CSS file (default: summary.css next to
    the template) is inlined so the HTML is self-contained. ``medium``: "screen" leaves out
    what only the PDF shows (the frame strips), "print" what only the web page shows (the
    animations); "both" keeps both (the CSS then picks)."""
    import jinja2

    template = Path(template)
    css_path = Path(css) if css is not None else template.with_name("summary.css")
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template.parent)),
        autoescape=jinja2.select_autoescape(default=True, default_for_string=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    css_text = css_path.read_text() if css_path.exists() else ""
    return env.get_template(template.name).render(**context, css=css_text, medium=medium)


def pdf_document(html_text: str, base_url: PathLike | None = None):
    """The laid-out WeasyPrint document of ``html_text`` (pages with their layout boxes)."""
    # WeasyPrint logs its progress (already on import) and every unsupported CSS property;
    # keep the rule's log readable.
    for name in ("weasyprint", "weasyprint.progress", "fontTools"):
        logging.getLogger(name).setLevel(logging.ERROR)
    import weasyprint

    return weasyprint.HTML(string=html_text, base_url=str(base_url or ROOT)).render()


def write_pdf(html_text: str, out_pdf: PathLike, base_url: PathLike | None = None) -> Any:
    """Render ``html_text`` to an A4 PDF with WeasyPrint (atomically); returns the laid-out
    document."""
    doc = pdf_document(html_text, base_url)
    write_atomically(Path(out_pdf), lambda tmp: doc.write_pdf(str(tmp)))
    return doc


def render_report(
    metrics: PathLike,
    claims: PathLike | None,
    figures: Mapping[str, PathLike | None],
    reference_summary: PathLike | None,
    out_html: PathLike,
    out_pdf: PathLike | None,
    *,
    template: PathLike = DEFAULT_TEMPLATE,
    workers: int = 1,
    **inputs: Any,
) -> dict[str, Any]:
    """Gather the inputs (``inputs``: the keyword arguments of ``gather``), write the
    self-contained HTML and (unless ``out_pdf`` is None) the PDF rendered from the same
    template (the HTML with the animations, the PDF with the frame strips instead); both are
    written under a temporary name and renamed. Returns the context: its ``notes`` list what
    was missing, ``layout`` the PDF's page facts, ``html_bytes`` the HTML's size.
    ``workers``: threads for the report; all but one re-encode the web page's figures
    while the main thread lays out the PDF (at least one does)."""
    context = gather(metrics, claims, figures, reference_summary, **inputs)
    for note in context["notes"]:
        log.info("report note: %s", note)
    # the web page carries the animations and palette re-encodings of the figures, the PDF
    # the frame strips and the figures in full colour: neither the other's bytes
    with ThreadPoolExecutor(1) as side:
        compacting = side.submit(prepare_compact_pngs, screen_pngs(context),
                                 max(1, workers - 1))
        if out_pdf is not None:
            doc = write_pdf(render_html(context, template, medium="print"), out_pdf,
                            base_url=Path(out_html).parent)
            facts = page_facts(doc)
            context["layout"] = facts
            for problem in layout_problems(facts):
                log.warning("report layout: %s", problem)
        compacting.result()
    use_compact_pngs(context)
    text = render_html(context, template, medium="screen")
    write_atomically(Path(out_html), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    context["html_bytes"] = len(text.encode("utf-8"))
    return context
