"""The opening report of a study of several regimes: per scheme and regime, in plain
sentences, whether the paper's answer holds and how large the layout effect is at the end;
the regime table, the layout effect over time, and links to each regime's full report."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from sphcore.files.runs import write_atomically
from sphcore.present.names import SCHEME_IN_TEXT, SCHEME_TITLES
from sphcore.present.report.formatting import embed_png
from sphcore.present.report.render import DEFAULT_TEMPLATE, render_html, write_pdf

TEMPLATE = DEFAULT_TEMPLATE.with_name("regimes.html.j2")
# the claims that make up the paper's answer: the lattice least noisy (1), the random layout
# noisiest (2), a regular fine layout best overall (6)
ANSWER_CLAIMS = (1, 2, 6)
SHORT = {"reproduced": "yes", "partly reproduced": "partly", "not reproduced": "no",
         "undecided": "undecided", "not testable": "not testable"}


def _x(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.3g}×"


def _quoted(row: Mapping[str, Any]) -> list[int]:
    """The resolutions a regime-table row quotes, coarse to fine."""
    return sorted(int(k.split("_")[2]) for k in row if k.startswith("noise_ratio_"))


def answer_sentence(row: Mapping[str, Any]) -> str:
    """Whether the paper's answer holds under one scheme in one regime, with the layout
    effect at the last stored instant, in two sentences."""
    verdicts = [row.get(f"claim_{c}", "undecided") for c in ANSWER_CLAIMS]
    held = sum(v == "reproduced" for v in verdicts)
    if all(v in ("undecided", "not testable") for v in verdicts):
        holds = "cannot be decided on these runs"
    elif held == len(ANSWER_CLAIMS):
        holds = "holds"
    elif held or "partly reproduced" in verdicts:
        holds = "holds in part"
    else:
        holds = "does not hold" + (" where the runs decide it" if {"undecided", "not testable"}
                                   & set(verdicts) else "")
    scheme = SCHEME_IN_TEXT.get(row["scheme"], row["scheme"])
    coarse, fine = (_quoted(row) * 2)[:2] if len(_quoted(row)) < 2 else _quoted(row)[-2:]
    steady = f"{row['steady_runs']} of {row['complete_runs']} complete runs are steady at the end"
    if row["diverged_runs"]:
        steady += f", {row['diverged_runs']} diverged"
    return (f"Under {scheme} at Re = {row['reynolds']:g} to t = {row['t_end_s']:.3g} s, the "
            f"answer of the paper {holds} (lattice least noisy: {SHORT[verdicts[0]]}; random "
            f"noisiest: {SHORT[verdicts[1]]}; a regular fine layout best: "
            f"{SHORT[verdicts[2]]}; {row['claims_reproduced']} of {row['claims']} claims "
            f"reproduced). Over the last stored instants the random start is "
            f"{_x(row[f'noise_ratio_{fine}'])} as noisy as the lattice at {fine}² "
            f"({_x(row[f'noise_ratio_{coarse}'])} at {coarse}²) and its field error "
            f"{_x(row[f'error_ratio_{fine}'])} the lattice's "
            f"({_x(row[f'error_ratio_{coarse}'])} at {coarse}²); {steady}.")


def _table(table: pd.DataFrame) -> dict[str, Any]:
    ns = _quoted(table.iloc[0].to_dict()) if len(table) else []
    pair = " / ".join(f"{n}²" for n in ns)
    header = ["scheme", "Re", "t_end [s]", *[f"claim {c}" for c in range(1, 7)],
              f"noise ratio {pair}", f"error ratio {pair}", "steady", "diverged"]
    rows = []
    for r in table.to_dict("records"):
        verdicts = [SHORT.get(r.get(f"claim_{c}", ""), "") for c in range(1, 7)]
        rows.append([{"text": SCHEME_TITLES.get(r["scheme"], r["scheme"]), "cls": ""},
                     {"text": f"{r['reynolds']:g}", "cls": ""},
                     {"text": f"{r['t_end_s']:.3g}", "cls": ""},
                     *[{"text": v, "cls": v} for v in verdicts],
                     {"text": " / ".join(_x(r[f"noise_ratio_{n}"]) for n in ns), "cls": ""},
                     {"text": " / ".join(_x(r[f"error_ratio_{n}"]) for n in ns), "cls": ""},
                     {"text": f"{r['steady_runs']} of {r['complete_runs']}", "cls": ""},
                     {"text": str(r["diverged_runs"]), "cls": ""}])
    return {"header": header, "rows": rows, "cls": "regimes"}


def render_regimes_report(table: pd.DataFrame, figure_png: str | Path, title: str,
                          reports: Mapping[str, str], out_html: str | Path,
                          out_pdf: str | Path | None, average_last: int = 3) -> dict[str, Any]:
    """Write the opening report (HTML, and the PDF unless ``out_pdf`` is None) of a study of
    several regimes; ``reports``: regime name -> its report's path relative to ``out_html``."""
    by_regime = []
    for regime, sub in table.groupby("regime", sort=False):
        by_regime.append({"name": regime, "reynolds": float(sub["reynolds"].iloc[0]),
                          "link": reports.get(regime, ""),
                          "sentences": [answer_sentence(r) for r in sub.to_dict("records")]})
    context = {"title": title, "regimes": by_regime, "table": _table(table),
               "average_last": average_last,
               "figure": embed_png(figure_png)}
    if out_pdf is not None:
        write_pdf(render_html(context, TEMPLATE, medium="print"), out_pdf,
                  base_url=Path(out_html).parent)
    text = render_html(context, TEMPLATE, medium="screen")
    write_atomically(Path(out_html), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    return context
