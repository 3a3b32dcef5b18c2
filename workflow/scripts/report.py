"""Rule ``report``: render the summary report (HTML and PDF) with sphcore.present.report.render.
In a study of several regimes, one report per regime: its tables are read for it alone."""

import logging
import sys
import tempfile
from pathlib import Path
from typing import Any

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.present.report.render import render_report

TABLE_INPUTS = ("metrics", "claims", "claim_parts", "series", "summary")


def _one_regime_tables(smk: Any, folder: Path) -> dict[str, str | None]:
    """The report's tables for this job's regime alone, written to ``folder``; the tables
    themselves when the study has one regime."""
    import pandas as pd

    from sphcore.post.tables import one_regime

    regime = smk.params.regime
    out = {name: _first(smk, name) for name in TABLE_INPUTS}
    if regime is None:
        return out
    for name, path in out.items():
        if path is not None:
            out[name] = str(folder / Path(path).name)
            one_regime(pd.read_csv(path), regime["name"]).to_csv(out[name], index=False)
    return out


def _pdf(smk: Any, log: logging.Logger) -> str | None:
    """The PDF to write, or None (and why, in the log) where the workflow asks for none."""
    pdf = getattr(smk.output, "pdf", None)
    if pdf is None:
        from sphcore.present.report.pdf_support import pdf_unavailable

        log.warning("no PDF report: %s; wrote the HTML report alone", pdf_unavailable())
    return pdf


def _config(smk: Any) -> dict[str, Any]:
    """The configuration the report shows; with several regimes its title names this one."""
    config = {k: v for k, v in smk.config.items() if not k.startswith("_")}
    regime = smk.params.regime
    if regime is not None:
        end = "each scheme's end" if regime["t_end"] is None else f"t ≤ {regime['t_end']:g} s"
        config["report"] = dict(config.get("report", {}))
        config["report"]["title"] = (f"{config['report'].get('title', '')}: Re = "
                                     f"{regime['reynolds']:g}, {end}")
    return config


def _paths(value: Any) -> list[str]:
    """A named Snakemake input as a list (an empty or single entry is allowed)."""
    if value is None:
        return []
    return [value] if isinstance(value, str) else [str(v) for v in value]


def _first(smk: Any, name: str) -> str | None:
    paths = _paths(getattr(smk.input, name, None))
    return paths[0] if paths else None


def main(smk: Any) -> None:
    """Read the rule's inputs, params and config; write both outputs; log what was missing."""
    logging.basicConfig(filename=smk.log[0], level=logging.INFO, filemode="w",
                        format="%(asctime)s %(levelname)s %(message)s")
    log = logging.getLogger("report")
    per_scheme = _paths(smk.input.figures) + _paths(getattr(smk.input, "strips", None))
    sensitivity = _paths(getattr(smk.input, "sensitivity", None))
    try:
        folder = tempfile.TemporaryDirectory()
        tables = _one_regime_tables(smk, Path(folder.name))
        context = render_report(
            tables["metrics"],
            tables["claims"],
            {f"{Path(p).parent.name}/{Path(p).stem}": p for p in per_scheme}
            | {Path(p).stem: p for p in _paths(smk.input.headline)
               + _paths(getattr(smk.input, "layout_quality", None))
               + [p for p in sensitivity if p.endswith(".png")]},
            smk.input.reference,
            smk.output.html,
            _pdf(smk, log),
            config=_config(smk),
            metrics_summary=tables["summary"],
            claim_parts=tables["claim_parts"],
            metrics_over_time=tables["series"],
            animations=_paths(getattr(smk.input, "animations", None)),
            relax_files=_paths(smk.input.relax),
            config_files=smk.config.get("_config_files", []),
            repo_dir=Path.cwd(),
            sensitivity=next((p for p in sensitivity if p.endswith(".csv")), None),
            workers=smk.threads,
        )
    except (OSError, ValueError) as exc:
        log.error("report failed: %s", exc)
        sys.exit(f"report: {exc}")
    log.info("wrote %s (%d notes about missing inputs)",
             " and ".join(str(p) for p in smk.output), len(context["notes"]))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
