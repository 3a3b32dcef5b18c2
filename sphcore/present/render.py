"""The whole report: ``gather`` reads every output into one context dict, ``render_html`` fills
the Jinja2 template, ``render_report`` writes the self-contained HTML and its A4 PDF."""

from __future__ import annotations

import datetime as _dt
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..io import write_atomically
from ..params import SchemeParams
from .formatting import BEST_RULES, PathLike, _block, _read_csv, fmt, table
from .names import CAPTIONS
from .provenance import provenance_section
from .sections import (
    LITERATURE,
    claims_section,
    figures_section,
    metrics_section,
    performance_section,
    reference_section,
    relaxation_section,
    seed_summary,
)
from .sections_setup import matrix_section, param_table, scheme_params, timestep_section

log = logging.getLogger(__name__)

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_TEMPLATE = ROOT / "workflow" / "report" / "summary.html.j2"


SECTION_TITLES = {
    "answer": "1 Question and answer",
    "setup": "2 Setup",
    "reference": "3 Reference validation",
    "figures": "4 Figures",
    "metrics": "5 Metrics",
    "relaxation": "6 Pre-relaxation",
    "performance": "7 Performance",
    "provenance": "8 Provenance",
    "formulation": "A Formulation",
}


def report_options(config: Mapping[str, Any]) -> dict[str, Any]:
    """The ``report:`` block with defaults filled in."""
    block = _block(config, "report")
    return {
        "title": block.get("title", "Regular or random: SPH initial particle distribution "
                                    "in the lid-driven cavity"),
        "significant_digits": int(block.get("significant_digits", 4)),
        "best_rules": dict(block.get("best_rules", BEST_RULES)),
        "captions": {**CAPTIONS, **dict(block.get("captions", {}))},
        "benchmarks_dir": block.get("benchmarks_dir", "benchmarks"),
    }


def gather(
    metrics: PathLike,
    claims: PathLike | None,
    figures: Mapping[str, PathLike | None],
    reference_summary: PathLike | None,
    *,
    config: Mapping[str, Any] | None = None,
    metrics_summary: PathLike | None = None,
    relax_files: Mapping[str, PathLike] | Sequence[PathLike] = (),
    config_files: Sequence[PathLike] = (),
    benchmarks_dir: PathLike | None = None,
    repo_dir: PathLike | None = ROOT,
) -> dict[str, Any]:
    """Read every input and return the template context (plain data, already formatted).

    ``figures`` maps figure names (without extension) to PNG paths; ``relax_files`` maps a
    relaxed case id to its relaxation run file (a plain list takes the id from the parent
    directory name). ``benchmarks_dir`` defaults to the ``report.benchmarks_dir`` key,
    relative to ``repo_dir``.

    Every input except the metrics table may be missing: a missing piece becomes a note in
    the report, never an exception, so that a small test configuration still gets a report.
    Numbers are shown with ``significant_digits`` significant digits (default 4)."""
    config = dict(config or {})
    opts = report_options(config)
    digits = opts["significant_digits"]
    rules = opts["best_rules"]
    notes: list[str] = []

    metrics_df = _read_csv(metrics, "metrics table", notes)
    if metrics_df is None:
        raise FileNotFoundError(f"metrics table {metrics} is missing or unreadable; run the "
                                "tables step first")
    claims_df = _read_csv(claims, "claims table", notes) if claims is not None else None
    if claims is None:
        notes.append("No claims table was given.")
    summary_df = None
    if metrics_summary is not None and Path(metrics_summary).exists():
        summary_df = _read_csv(metrics_summary, "metrics summary", notes)

    if not isinstance(relax_files, Mapping):
        relax_files = {Path(p).parent.name: p for p in relax_files}
    if benchmarks_dir is None and repo_dir is not None:
        benchmarks_dir = Path(repo_dir) / opts["benchmarks_dir"]

    matrix = matrix_section(config, metrics_df)
    study = _block(config, "study")
    resolutions = matrix["resolutions"] or [int(n) for n in sorted(metrics_df["n"].unique())]
    physics = _block(config, "physics")
    try:
        p = scheme_params(config)
        derived = table(["quantity", "value", "meaning"], [
            ["ν = η/ρ0", p.nu, "kinematic viscosity [m²/s]"],
            ["Re = U L / ν", p.reynolds, "Reynolds number"],
            ["Ma = U / c", p.lid_speed / p.sound_speed, "Mach number of the lid"],
            ["t_end = steps × dt", p.steps * p.dt, "simulated time [s]"],
            ["ν t_end / L²", p.nu * p.steps * p.dt / p.length**2, "viscous diffusion times"],
        ], digits)
        scheme = p.to_dict()
    except (TypeError, ValueError) as exc:
        derived = None
        scheme = SchemeParams().to_dict()
        notes.append(f"Scheme parameters could not be built from the configuration ({exc}); "
                     "the scheme summary shows the defaults.")

    context = {
        "title": opts["title"],
        "date": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "sections": SECTION_TITLES,
        "claims": claims_section(claims_df, digits),
        "matrix": matrix,
        "study": param_table(study, digits),
        "physics": param_table(physics, digits),
        "numerics": param_table(_block(config, "numerics"), digits),
        "resources": param_table(_block(config, "resources"), digits),
        "derived": derived,
        "scheme": {k: fmt(v, digits) for k, v in scheme.items()},
        "timestep": timestep_section(config, resolutions, digits),
        "reference": reference_section(reference_summary, digits, notes),
        "literature": LITERATURE,
        "figures": figures_section(figures, opts["captions"], notes),
        "metrics": metrics_section(metrics_df, rules, digits),
        "best_rules": rules,
        "seeds": seed_summary(metrics_df, summary_df, digits),
        "relaxation": relaxation_section(relax_files, metrics_df, config, rules, digits, notes),
        "performance": performance_section(metrics_df, benchmarks_dir, digits),
        "provenance": provenance_section(config, config_files, repo_dir),
        "n_cases": len(metrics_df),
        "notes": notes,
    }
    return context


def render_html(context: Mapping[str, Any], template: PathLike = DEFAULT_TEMPLATE,
                css: PathLike | None = None) -> str:
    """Fill the Jinja2 template with ``context``; the CSS file (default: summary.css next to
    the template) is inlined so the HTML is self-contained."""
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
    return env.get_template(template.name).render(**context, css=css_text)


def write_pdf(html_text: str, out_pdf: PathLike, base_url: PathLike | None = None) -> None:
    """Render ``html_text`` to an A4 PDF with WeasyPrint (atomically)."""
    # WeasyPrint logs its progress (already on import) and every unsupported CSS property;
    # keep the rule's log readable.
    for name in ("weasyprint", "weasyprint.progress", "fontTools"):
        logging.getLogger(name).setLevel(logging.ERROR)
    import weasyprint

    doc = weasyprint.HTML(string=html_text, base_url=str(base_url or ROOT))
    write_atomically(Path(out_pdf), lambda tmp: doc.write_pdf(str(tmp)))


def render_report(
    metrics: PathLike,
    claims: PathLike | None,
    figures: Mapping[str, PathLike | None],
    reference_summary: PathLike | None,
    out_html: PathLike,
    out_pdf: PathLike | None,
    *,
    config: Mapping[str, Any] | None = None,
    metrics_summary: PathLike | None = None,
    relax_files: Mapping[str, PathLike] | Sequence[PathLike] = (),
    config_files: Sequence[PathLike] = (),
    benchmarks_dir: PathLike | None = None,
    repo_dir: PathLike | None = ROOT,
    template: PathLike = DEFAULT_TEMPLATE,
) -> dict[str, Any]:
    """Gather the inputs, write the self-contained HTML and (unless ``out_pdf`` is None) the
    PDF rendered from the same HTML; both are written under a temporary name and renamed.
    Returns the context (its ``notes`` list what was missing)."""
    context = gather(
        metrics, claims, figures, reference_summary, config=config,
        metrics_summary=metrics_summary, relax_files=relax_files, config_files=config_files,
        benchmarks_dir=benchmarks_dir, repo_dir=repo_dir,
    )
    text = render_html(context, template)
    write_atomically(Path(out_html), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    for note in context["notes"]:
        log.info("report note: %s", note)
    if out_pdf is not None:
        write_pdf(text, out_pdf, base_url=Path(out_html).parent)
    return context
