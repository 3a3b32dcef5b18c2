"""Rule ``report``: render the summary report (HTML and PDF) with sphcore.present.report.render."""

import logging
import sys
from pathlib import Path
from typing import Any

import _repo_path  # noqa: F401 (sphcore from this checkout, e.g. under --use-conda)

from sphcore.present.report.render import render_report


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
        context = render_report(
            smk.input.metrics,
            smk.input.claims,
            {f"{Path(p).parent.name}/{Path(p).stem}": p for p in per_scheme}
            | {Path(p).stem: p for p in _paths(smk.input.headline)
               + _paths(getattr(smk.input, "layout_quality", None))
               + [p for p in sensitivity if p.endswith(".png")]},
            smk.input.reference,
            smk.output.html,
            smk.output.pdf,
            config={k: v for k, v in smk.config.items() if not k.startswith("_")},
            metrics_summary=_first(smk, "summary"),
            claim_parts=_first(smk, "claim_parts"),
            metrics_over_time=_first(smk, "series"),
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
    log.info("wrote %s and %s (%d notes about missing inputs)", smk.output.html, smk.output.pdf,
             len(context["notes"]))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 (injected by Snakemake's script directive)
