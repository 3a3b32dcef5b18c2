"""Why the error stops falling: the regular lattice's field error, centreline error, bias and
noise per scheme and n, and what dominates it (the bias section of the report)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from sphcore.present.report.formatting import column_formatter, fmt
from sphcore.schemes import REGISTRY


def lattice_biases(groups: pd.DataFrame, schemes: Sequence[str], cfg: Any
                   ) -> dict[str, list[float]]:
    """scheme -> the regular lattice's centreline bias /U at n >= claim_min_n."""
    if "profile_bias_over_U" not in groups or groups.empty:
        return {}
    base = groups[(groups["distribution"] == "regular") & (groups["start"] == "layout")
                  & (groups["n"] >= cfg.claim_min_n)]
    return {s: base.loc[base["scheme"] == s, "profile_bias_over_U"].astype(float).tolist()
            for s in schemes}


def bias_context(groups: pd.DataFrame, schemes: Sequence[str], cfg: Any,
                 digits: int = 2, artefacts: Mapping[str, set] | None = None
                 ) -> dict[str, Any]:
    """Per scheme, the regular lattice's field error, centreline error, bias and noise at
    n >= claim_min_n (why the error stops falling) as a table, and a sentence per scheme
    saying whether the error still falls and what dominates it; where it rises at an n
    whose lattice runs are artefacts (``artefacts``: scheme -> (distribution, n, relaxed)
    keys) while the bias stays flat, the sentence puts the rise on the artefacts, not on the
    bias, and gives the error without the lid corners."""
    rows: list[Any] = []
    sentences = []
    cols = [("common_rms_error_over_U", "field error /U"),
            ("profile_rms_error_over_U", "centreline RMS error /U"),
            ("profile_bias_over_U", "bias /U"), ("profile_noise_over_U", "noise /U")]
    base = groups[(groups["distribution"] == "regular") & (groups["start"] == "layout")
                  & (groups["n"] >= cfg.claim_min_n)] if len(groups) else groups
    if base.empty or "profile_bias_over_U" not in base:
        return {"table": None, "sentences": []}
    fmts = {c: column_formatter(base[c], digits) for c, _ in cols if c in base}
    for s in schemes:
        sub = base[base["scheme"] == s].sort_values("n")
        if sub.empty:
            continue
        rows.append({"group": f"{s} scheme, regular lattice"})
        for _, r in sub.iterrows():
            bias, noise = float(r["profile_bias_over_U"]), float(r["profile_noise_over_U"])
            share = bias**2 / (bias**2 + noise**2) if bias**2 + noise**2 > 0 else math.nan
            rows.append([{"text": f"{int(r['n'])}²", "cls": "num", "title": ""}]
                        + [{"text": fmts[c](r[c]), "cls": "num", "title": ""}
                           for c, _ in cols if c in fmts]
                        + [{"text": fmt(100 * share, 3) + "\u00a0%", "cls": "num",
                            "title": ""}])
        e = sub["common_rms_error_over_U"].astype(float).to_numpy()
        b = sub["profile_bias_over_U"].astype(float).to_numpy()
        nz = sub["profile_noise_over_U"].astype(float).to_numpy()
        falls = bool(len(e) > 1 and e[-1] < 0.9 * e[0])
        f = fmts["common_rms_error_over_U"]
        trend = (f"keeps falling ({f(e[0])} → {f(e[-1])} U from {int(sub['n'].iloc[0])}² to "
                 f"{int(sub['n'].iloc[-1])}²)" if falls else
                 f"stops falling ({f(e[0])} → {f(e[-1])} U from {int(sub['n'].iloc[0])}² to "
                 f"{int(sub['n'].iloc[-1])}²)")
        which = "bias" if (b > nz).all() else ("noise" if (nz > b).all() else "bias and noise")
        text = (f"Under {s} the regular lattice's error {trend}; its centreline error "
                f"is mostly {which} ({fmts['profile_bias_over_U'](b.min())}–"
                f"{fmts['profile_bias_over_U'](b.max())} U bias against "
                f"{fmts['profile_noise_over_U'](nz.min())}–"
                f"{fmts['profile_noise_over_U'](nz.max())} U noise).")
        ns_ = [int(n) for n in sub["n"]]
        bad = sorted(n for d, n, _ in (artefacts or {}).get(s, set()) if d == "regular")
        if not falls and len(e) > 1 and e[-1] > e[-2] and ns_[-1] in bad:
            fb = fmts["profile_bias_over_U"]
            text += (f" The rise to {ns_[-1]}² is not the bias, which stays at "
                     f"{fb(b[-2])} → {fb(b[-1])} U, but the artefact runs at {ns_[-1]}² "
                     "(section 4)")
            corners = "common_rms_error_no_lid_corners_over_U"
            if corners in sub:
                c = sub[corners].astype(float).to_numpy()
                text += (f"; without the lid corners the error is {f(c[-2])} → {f(c[-1])} U "
                         f"from {ns_[-2]}² to {ns_[-1]}²")
            text += "."
        sentences.append(text)
    sentences.extend(REGISTRY[s].bias_note for s in schemes
                     if s in REGISTRY and REGISTRY[s].bias_note)
    header = ["n"] + [label for c, label in cols if c in fmts] + ["bias² share of bias² + "
                                                                  "noise²"]
    return {"table": {"header": header, "rows": rows, "cls": "bias"}, "sentences": sentences}
