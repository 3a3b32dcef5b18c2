"""The summary report, rendered (HTML and PDF) from a study shaped like the pipeline's: the
metrics over time of two schemes x three layouts x four resolutions (+ the relaxed twin) are
synthetic, everything after them (claims, claim parts, final metrics with steadiness, seed
summary) is computed by the tables step's own functions, and the figures, strips, animations
and relaxation files have the real names and shapes."""

from __future__ import annotations

import base64
import io
import json
import math
import re
import zlib
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from sphcore.files.runs import RunData, write_run
from sphcore.post.config import PostConfig
from sphcore.post.study_tables import final_metrics, quoted_metrics, seed_summary
from sphcore.post.verdicts import evaluate_per_scheme
from sphcore.present.names import (
    CAPTIONS,
    FIGURE_NAMES,
    FIGURE_SUBJECTS,
    HEADLINE_NAMES,
    SCHEME_TITLES,
)
from sphcore.present.report import provenance
from sphcore.present.report.formatting import PRINT_WIDTH_MM, column_formatter, fmt
from sphcore.present.report.page_layout import layout_problems, page_facts
from sphcore.present.report.render import (
    SECTION_TITLES,
    gather,
    pdf_document,
    render_report,
    section_titles,
)
from sphcore.study.config import SCHEMA_PATH, validate_config

ROOT = Path(__file__).resolve().parents[1]
SCHEMES = ("paper", "tvf")
DISTS = ("regular", "pseudorandom", "random")
NS = (20, 40, 60, 80)
INSTANTS = 10
T_END = 0.15


def study_config(seeds: list[int]) -> dict:
    """The repository's config.yaml with every default filled in, as the workflow sees it."""
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["study"]["seeds"] = seeds
    validate_config(config, SCHEMA_PATH)
    return config


# final-state levels per scheme (n >= 40): field error, centreline noise, bias (/U)
LEVELS = {
    "paper": {"err": {"regular": 0.040, "pseudorandom": 0.038, "random": 0.044},
              "noise": {"regular": 6e-4, "pseudorandom": 7e-3, "random": 1.5e-2},
              "bias": 0.021},
    "tvf": {"err": {"regular": 0.012, "pseudorandom": 0.010, "random": 0.070},
            "noise": {"regular": 9e-5, "pseudorandom": 5.5e-3, "random": 1.5e-2},
            "bias": 0.004},
}


def _case_values(scheme: str, dist: str, n: int, relaxed: bool, seed: int) -> dict:
    lv = LEVELS[scheme]
    rng = np.random.default_rng(zlib.crc32(f"{scheme}/{dist}/{n}/{relaxed}/{seed}".encode()))
    jitter = 1.0 + (0.06 * rng.standard_normal() if dist != "regular" else 0.0)
    err = lv["err"][dist] * (2.5 if n == 20 else 1.0) * jitter
    if scheme == "paper" and n == 80:
        err *= 2.4 if dist == "random" else (1.4 if dist == "regular" else 0.93)
    if scheme == "tvf":
        err *= (40 / n) ** 0.5 if dist != "random" else 1.0
    noise = lv["noise"][dist] * (0.6 if relaxed else 1.0) * jitter
    return {"err": err * (1.05 if relaxed else 1.0), "noise": noise, "bias": lv["bias"] * jitter,
            "speed": (300.0 if dist == "random" else 6.0) if (scheme, n) == ("paper", 80)
            else 1.02, "unsteady": (scheme, dist, n) == ("paper", "random", 80)}


def make_series(seeds: list[int]) -> pd.DataFrame:
    """metrics_over_time.csv: every column the fields step writes, ten instants per run."""
    rows = []
    several = len(seeds) > 1
    for scheme in SCHEMES:
        for dist in DISTS:
            for n in NS:
                for seed in (seeds[:1] if dist == "regular" else seeds):
                    base = f"{dist}_{n}" + (f"_s{seed}" if several and dist != "regular" else "")
                    twins = [(base, False)] + ([(f"{base}_relaxed", True)]
                                               if (dist, n) == ("random", 60) else [])
                    for case, relaxed in twins:
                        v = _case_values(scheme, dist, n, relaxed, seed)
                        for k in range(1, INSTANTS + 1):
                            t = T_END * k / INSTANTS
                            spin = 1.0 + 0.6 * math.exp(-t / 0.02)
                            drift = 1.0 + (0.5 * t / T_END if v["unsteady"] else 0.0)
                            e = v["err"] * spin * drift
                            rows.append({
                                "scheme": scheme, "case_id": case, "distribution": dist,
                                "n": n, "seed": seed, "relaxed": relaxed,
                                "start": "relaxed" if relaxed else "layout",
                                "rms_abs_error_over_U": 1.02 * e, "l1_abs_error_over_U": 0.7 * e,
                                "max_abs_error_over_U": 1.9 if (scheme, n) == ("paper", 80)
                                else 12 * e,
                                "rms_rel_error": 6 * e, "rms_vector_error_over_U": 1.3 * e,
                                "masked_fraction": 0.0 if dist == "regular" else 0.004,
                                "v_horizontal_rms_error_over_U": 0.5 * e,
                                "v_horizontal_noise_over_U": v["noise"] * spin,
                                "v_horizontal_noise_floor_over_U": 2e-5,
                                "v_horizontal_band_points": n,
                                "v_horizontal_noise_params": 14,
                                "v_horizontal_bias_over_U": v["bias"],
                                "u_vertical_rms_error_over_U": 0.6 * e,
                                "u_vertical_noise_over_U": v["noise"] * spin * 1.1,
                                "u_vertical_noise_floor_over_U": 3e-5,
                                "u_vertical_band_points": n,
                                "u_vertical_noise_params": 14,
                                "u_vertical_bias_over_U": v["bias"],
                                "profile_rms_error_over_U": 0.55 * e,
                                "profile_noise_over_U": v["noise"] * spin * 1.05,
                                "profile_bias_over_U": v["bias"],
                                "final_kinetic_energy_J_per_m": 2.4e-11,
                                "final_kinetic_energy_over_KE_lid": 0.049 * drift,
                                "kinetic_energy_change_last_third": 0.2 if v["unsteady"]
                                else 0.004,
                                "kinetic_energy_drift_last10pct": 0.05 if v["unsteady"]
                                else -0.003,
                                "kinetic_energy_relstd_last10pct": 0.001,
                                "max_speed_over_U": v["speed"],
                                "min_distance_over_spacing": 0.3 if dist == "random" else 0.7,
                                "history_min_distance_over_spacing": 0.05,
                                "final_time_s": t, "averaged_states": 1,
                                "steps_done": 7500 if scheme == "paper" else
                                {20: 549, 40: 1920, 60: 4320, 80: 7680}[n],
                                "wall_seconds": 1e-4 * n**2, "particle_steps_per_second": 3e6,
                                "status": "complete", "instant": k, "time_s": t,
                                "common_rms_error_over_U": e,
                                "common_rms_error_no_lid_corners_over_U": 0.8 * e,
                            })
    return pd.DataFrame(rows)


def make_tables(seeds: list[int], config: dict) -> dict[str, pd.DataFrame]:
    """What the tables step writes, from the series, with the tables step's functions."""
    cfg = PostConfig.from_dict(config["postprocessing"])
    series = make_series(seeds)
    last = series.sort_values("instant").groupby(["scheme", "case_id"]).tail(1)
    metrics = last.drop(columns=["instant", "time_s", "common_rms_error_over_U",
                                 "common_rms_error_no_lid_corners_over_U"])
    metrics = final_metrics(metrics, series, cfg).assign(common_mask_share=0.93)
    claims, parts, over_time = evaluate_per_scheme(series, cfg)
    return {"metrics": metrics, "metrics_over_time": series, "claims": claims,
            "claim_parts": parts, "claims_over_time": over_time,
            "metrics_summary": seed_summary(quoted_metrics(metrics, series, cfg))}


FIGURE_SHAPES = {"fig1_initial": (4.6, 5.9), "fig2_abs_error": (5.1, 5.9),
                 "fig3_rel_error": (5.1, 5.9), "fig_history": (5.9, 2.2),
                 "fig_convergence": (5.9, 2.2), "fig_reference": (3.1, 2.6)}


def _png(path: Path, shape: tuple[float, float], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=shape, dpi=50)
    x = np.linspace(0, 1, 30)
    ax.plot(x, np.sin(6 * x))
    ax.set_xlabel("x / L")
    ax.set_ylabel("v / U")
    ax.set_title(title)
    fig.savefig(path)
    plt.close(fig)


def _gif(path: Path) -> None:
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    frames = [Image.new("P", (40, 40), c) for c in (1, 2)]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=250, loop=0)


def _relax_file(path: Path, scheme: str) -> None:
    steps = 40
    t = np.arange(1, steps + 1) * 2e-5
    ke = 1e-12 * t / t[5] * np.exp(-t / t[5])
    data = RunData(
        attrs={"case_id": "random_60_relaxed", "scheme": scheme, "steps_done": steps,
               "relax_steps": steps, "status": "complete", "message": "",
               "relax_stop_reason": "ke_fraction", "ke_fraction": 1e-6, "spacing": 1e-3 / 60,
               "sphcore_version": "0.1.0", "source_hash": "0123456789abcdef",
               "solver_hash": "fedcba9876543210", "created": "2026-12-15T09:05:07+00:00",
               "wall_seconds": 3.2, "params": json.dumps({"dt": 2e-5, "lid_speed": 1e-3})},
        initial_x=np.zeros((4, 2)), initial_v=np.zeros((4, 2)),
        walls_x=np.zeros((2, 2)), walls_v=np.zeros((2, 2)),
        final={"x": np.zeros((4, 2)), "v": np.zeros((4, 2))},
        history={"time": t, "kinetic_energy": ke, "max_speed": np.sqrt(ke) * 1e3,
                 "min_distance": np.full(steps, 0.5e-3 / 60)},
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    write_run(path, data)


def build_study(root: Path, seeds: list[int], *, pdf: bool = True,
                missing: tuple[str, ...] = ()) -> dict:
    """Write a study's results under ``root`` and render its report."""
    config = study_config(seeds)
    tables = make_tables(seeds, config)
    out = root / "results" / "tables"
    out.mkdir(parents=True)
    for name, df in tables.items():
        df.to_csv(out / f"{name}.csv", index=False)
    figs: dict[str, Path] = {}
    for scheme in SCHEMES:
        for name in (*FIGURE_NAMES, "particles_strip"):
            path = root / "results" / "figures" / scheme / f"{name}.png"
            if f"{scheme}/{name}" not in missing:
                _png(path, FIGURE_SHAPES.get(name, (4.8, 4.7)), f"{scheme} {name}")
            figs[f"{scheme}/{name}"] = path
    for name in (*HEADLINE_NAMES, "fig_layout_quality"):
        path = root / "results" / "figures" / f"{name}.png"
        _png(path, (4.8, 4.7), name)
        figs[name] = path
    gifs = []
    for scheme in SCHEMES:
        for dist in DISTS:
            case = f"{dist}_60" + (f"_s{seeds[0]}" if len(seeds) > 1 and dist != "regular"
                                   else "")
            gifs.append(root / "results" / "animations" / scheme / f"{case}.gif")
            _gif(gifs[-1])
    relax = []
    for scheme in SCHEMES:
        case = "random_60" + (f"_s{seeds[0]}" if len(seeds) > 1 else "") + "_relaxed"
        relax.append(root / "results" / "runs" / scheme / case / "relax.h5")
        _relax_file(relax[-1], scheme)
    ref = root / "results" / "reference" / "summary.json"
    ref.parent.mkdir(parents=True)
    ref.write_text(json.dumps({
        "psi_min": -0.100076, "vortex_x_over_L": 0.5, "vortex_y_over_L": 0.76503,
        "u_min": -0.2078, "u_min_y_over_L": 0.5357, "v_max": 0.1844, "v_max_x_over_L": 0.2094,
        "v_min": -0.1844, "v_min_x_over_L": 0.7906, "corner_eddy_psi": 2.2e-6,
        "mesh": "graded 128x128 rectangles -> 65536 P2/P1 triangles", "re": None,
        "solve_seconds": 9.7, "residual": 8.5e-16}))
    bench = root / "benchmarks" / "simulate" / "paper"
    bench.mkdir(parents=True)
    for k, secs in enumerate((12.5, 30.25)):
        pd.DataFrame({"s": [secs], "max_rss": [100.0]}).to_csv(bench / f"case{k}.tsv",
                                                                sep="\t", index=False)
    report = root / "results" / "report"
    context = render_report(
        out / "metrics.csv", out / "claims.csv", figs, ref, report / "summary.html",
        report / "summary.pdf" if pdf else None, config=config,
        metrics_summary=out / "metrics_summary.csv" if len(seeds) > 1 else None,
        claim_parts=out / "claim_parts.csv", metrics_over_time=out / "metrics_over_time.csv",
        animations=gifs, relax_files=relax, config_files=[ROOT / "config.yaml"],
        benchmarks_dir=root / "benchmarks", repo_dir=root)
    return {"root": root, "out": report, "context": context, "tables": tables,
            "config": config, "html": (report / "summary.html").read_text(encoding="utf-8")}


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> dict:
    return build_study(tmp_path_factory.mktemp("one_seed"), [1],
                       missing=("tvf/fig3_rel_error",))


@pytest.fixture(scope="module")
def seeds3(tmp_path_factory: pytest.TempPathFactory) -> dict:
    return build_study(tmp_path_factory.mktemp("three_seeds"), [1, 2, 3])


class _Collector(HTMLParser):
    """Images, table cells (text and class per cell, row by row) and captions of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.imgs: list[str] = []
        self.tables: list[dict] = []
        self.captions: list[str] = []
        self._cell: list[str] | None = None
        self._cap: list[str] | None = None
        self._cls = ""
        self._depth = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        cls = a.get("class") or ""
        if tag == "img":
            self.imgs.append(a.get("src") or "")
        elif tag == "table":
            self.tables.append({"cls": cls.split(), "rows": []})
        elif tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th"):
            self._cell, self._cls = [], cls
        elif (tag == "figcaption" and "panel-label" not in cls) or (
                tag == "p" and "figure-caption" in cls):
            self._cap = []

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1]["rows"][-1].append(("".join(self._cell).strip(), self._cls))
            self._cell = None
        elif tag in ("figcaption", "p") and self._cap is not None:
            self.captions.append(" ".join("".join(self._cap).split()))
            self._cap = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)
        if self._cap is not None:
            self._cap.append(data)


def _parse(study: dict) -> _Collector:
    parser = _Collector()
    parser.feed(study["html"])
    parser.close()
    return parser


def _tables(parser: _Collector, cls: str) -> list[dict]:
    return [t for t in parser.tables if cls in t["cls"]]


def _pdf_pages(study: dict) -> list[str]:
    from pypdf import PdfReader

    reader = PdfReader(study["out"] / "summary.pdf")
    return [" ".join((p.extract_text() or "").split()) for p in reader.pages]


# ------------------------------------------------------------------------------ HTML
def test_html_is_self_contained(study: dict) -> None:
    text = study["html"]
    parser = _parse(study)
    assert text.lstrip().startswith("<!DOCTYPE html>")
    pngs = [s for s in parser.imgs if s.startswith("data:image/png;base64,")]
    gifs = [s for s in parser.imgs if s.startswith("data:image/gif;base64,")]
    assert len(pngs) + len(gifs) == len(parser.imgs)
    assert len(gifs) == 6  # three layouts at 60^2 per scheme
    assert 'id="strip-paper"' not in text  # the frame strips are the PDF's
    for src in pngs:
        assert base64.b64decode(src.split(",", 1)[1]).startswith(b"\x89PNG")
    assert "<link" not in text and "<script" not in text and "http://" not in text
    # no scroll boxes: every table fits the text width instead
    assert "overflow-x" not in text and 'class="scroll"' not in text
    assert study["context"]["html_bytes"] == len(text.encode())


def test_pdf_prints_the_figures_as_made_and_the_page_carries_palette_copies(study: dict
                                                                           ) -> None:
    from PIL import Image
    from pypdf import PdfReader

    made = np.asarray(Image.open(study["root"] / "results" / "figures" / "paper"
                                 / "fig2_abs_error.png").convert("RGB"))
    printed = [np.asarray(im.image.convert("RGB"))
               for page in PdfReader(study["out"] / "summary.pdf").pages for im in page.images]
    assert any(p.shape == made.shape and np.array_equal(p, made) for p in printed)
    shown = [Image.open(io.BytesIO(base64.b64decode(s.split(",", 1)[1])))
             for s in _parse(study).imgs if s.startswith("data:image/png;base64,")]
    assert shown and all(im.mode == "P" for im in shown)


def test_a_picture_two_schemes_share_is_shown_once_with_both_labels(tmp_path: Path) -> None:
    """The initial layouts under tvf and delta are the same picture (same fluid layout, same
    walls): the figure shows it once, labelled b and c with both titles; paper's differs."""
    import shutil

    from sphcore.present.report.sections import figures_section

    three = ("paper", "tvf", "delta")
    figs = {f"{s}/fig1_initial": tmp_path / s / "fig1_initial.png" for s in three}
    _png(figs["paper/fig1_initial"], FIGURE_SHAPES["fig1_initial"], "lines")
    _png(figs["tvf/fig1_initial"], FIGURE_SHAPES["fig1_initial"], "lattice")
    figs["delta/fig1_initial"].parent.mkdir(parents=True)
    shutil.copy(figs["tvf/fig1_initial"], figs["delta/fig1_initial"])
    ctx = figures_section(figs, {}, list(three), [], 1, None, 60)
    (fig,) = [f for f in ctx["per_scheme"] if f["name"] == "fig1_initial"]
    number = fig["number"].removeprefix("Figure ")
    assert [p["label"] for p in fig["panels"]] == [f"Figure {number}a",
                                                   f"Figure {number}b, {number}c"]
    assert fig["panels"][1]["title"].endswith(f" and {SCHEME_TITLES['delta']}")


def test_missing_figure_is_noted(study: dict) -> None:
    assert "tvf/fig3_rel_error.png was not produced" in study["html"]
    assert any("tvf/fig3_rel_error" in n for n in study["context"]["notes"])


def test_verdict_matrix_is_claims_by_schemes(study: dict) -> None:
    claims = study["tables"]["claims"]
    (matrix,) = _tables(_parse(study), "verdicts")
    header, body = matrix["rows"][0], matrix["rows"][1:]
    assert len(header) == 1 + len(SCHEMES)
    for s, h in zip(SCHEMES, header[1:], strict=True):
        assert h[0].startswith(s)
    assert len(body) == claims["claim_id"].nunique() == 6
    for row, cid in zip(body, sorted(claims["claim_id"].unique()), strict=True):
        assert row[0][0].startswith(str(cid))
        for s, cell in zip(SCHEMES, row[1:], strict=True):
            r = claims[(claims["scheme"] == s) & (claims["claim_id"] == cid)].iloc[0]
            assert cell[0].startswith(r["verdict"])
            assert r["holds_at"].removeprefix("holds at ") in cell[0]


def test_verdicts_without_80(study: dict) -> None:
    series = study["tables"]["metrics_over_time"]
    cfg = PostConfig.from_dict(study["config"]["postprocessing"])
    expected, _, _ = evaluate_per_scheme(series[series["n"] != 80].reset_index(drop=True), cfg)
    matrix = study["context"]["answer"]["matrix"]
    for row in matrix:
        for s, cell in zip(SCHEMES, row["cells"], strict=True):
            v = expected[(expected["scheme"] == s) & (expected["claim_id"] == row["id"])]
            text = v["verdict"].iloc[0]
            if row["id"] == 4:  # needs 80^2: never judged without it, said in section 2
                assert "without 80²" not in " ".join(cell["lines"])
                continue
            # said where it changes the verdict, and only there
            said = f"without 80²: {text}"
            if text != cell["verdict"]:
                assert cell["lines"][-1].endswith(said)
            else:
                assert "without 80²" not in " ".join(cell["lines"])


def test_answer_sentences_per_scheme(study: dict) -> None:
    answer = study["context"]["answer"]
    assert [s["scheme"] for s in answer["schemes"]] == list(SCHEMES)
    for s in answer["schemes"]:
        assert 3 <= len(s["sentences"]) <= 4
        text = " ".join(s["sentences"])
        assert "noise" in text and "field error" in text
    paper = " ".join(answer["schemes"][0]["sentences"])
    # the artefacts of the paper's 80^2 runs are said on page 1, with the claims they touch
    assert "1.02× the viscous limit" in paper
    assert "random_80 is not steady" in paper
    assert "claims 4" in paper.lower() or "claim 4" in paper.lower()
    assert answer["schemes"][0]["affected"]  # claims resting on the doubtful runs
    tvf = " ".join(answer["schemes"][1]["sentences"])
    assert "No artefacts" in tvf and "not steady" not in tvf


def test_claims_page(study: dict) -> None:
    (detail,) = _tables(_parse(study), "claims-detail")
    body = detail["rows"][1:]
    assert len(body) == 6 * len(SCHEMES)
    text = " ".join(c[0] for row in body for c in row)
    assert "✓" in text and "RE" in text


def test_metrics_tables_split_and_marked(study: dict) -> None:
    parser = _parse(study)
    metrics = [t for t in parser.tables if "metrics" in t["cls"]]
    headers = [" ".join(c[0] for c in t["rows"][0]) for t in metrics]
    assert any("RMS, common mask" in h for h in headers)
    assert any("centreline noise" in h for h in headers)
    assert any("max speed" in h for h in headers)
    cfg = study["context"]["post"]
    for name in ("errors", "noise", "health"):
        for t in study["context"]["tables"][name]["tables"]:
            header = t["header"]
            # one seed, all complete, fit parameters: columns that never vary are not shown
            assert "seed" not in header and "status" not in header and "runs" not in header
            assert not any("params" in h or "band points" in h for h in header)
            rows = [r for r in t["rows"] if isinstance(r, list)]
            for j in range(2, len(header)):
                cells = [r[j] for r in rows if r[j]["text"] not in ("–", "yes", "no")]
                sci = {("e" in c["text"]) for c in cells}
                assert len(sci) <= 1, f"{header[j]}: two notations"
                marked = [(r[0]["text"], r[1]["text"]) for r in rows if "best" in r[j]["cls"]]
                if name == "health":
                    assert not marked
                for layout, n in marked:
                    assert int(n.rstrip("²")) >= cfg["claim_min_n"]
                    assert "relaxed" not in layout
    errors = study["context"]["tables"]["errors"]["tables"][0]
    col = errors["header"].index("RMS, common mask /U")
    marked, scheme = [], None
    for r in errors["rows"]:
        if isinstance(r, dict):
            scheme = r["group"].split()[0]
        elif "best" in r[col]["cls"]:
            marked.append((scheme, r[1]["text"]))
    # a best value per scheme (ties all marked), never on paper's 80^2 artefact runs
    assert {s for s, _ in marked} == set(SCHEMES)
    assert ("paper", "80²") not in marked


def test_noise_definition_box_and_masks(study: dict) -> None:
    html = study["html"]
    first = html.index('id="noise-definition"')
    assert first < html.index('class="metrics')  # the box comes before any metrics table
    box = html[first:html.index("</div>", first)]
    assert "residual" in box and "Legendre" in box and "√" in box
    for term in ("Shepard-sum mask", "common mask", "relative-error mask", "rel_floor",
                 "kernel_sum_min"):
        assert term in html


def test_config_printed_once(study: dict) -> None:
    html = study["html"]
    assert html.count("kernel_sum_min: 0.5") == 1
    assert html.count("claim_average_last: 3") == 1


def test_relaxation_table_has_ids_once(study: dict) -> None:
    relax = study["context"]["relaxation"]["runs"]
    assert relax["header"][1:] == ["paper/random_60_relaxed", "tvf/random_60_relaxed"]
    for row in relax["rows"]:
        assert "random_60" not in row[0]["text"]
    effect = study["context"]["relaxation"]["effect"]
    assert effect["subject"] == "random_60"
    assert all(isinstance(r, dict) or "random_60" not in r[0]["text"]
               for r in effect["table"]["rows"])


def test_timestep_table_flags_paper_80(study: dict) -> None:
    rows = study["context"]["timestep"]["table"]["rows"]
    paper_80 = next(r for r in rows[1:5] if r[0]["text"] == "80²")
    assert paper_80[6]["text"].startswith("1.02") and "bad" in paper_80[6]["cls"]
    ratios = study["context"]["timestep"]["viscous_ratio"]
    assert ratios["paper"][80] == pytest.approx(2e-5 / (0.125 * (1e-3 / 80) ** 2 / 1e-6))


def test_doubtful_runs_flagged(study: dict) -> None:
    doubts = {d["scheme"]: d for d in study["context"]["doubts"]["schemes"]}
    assert doubts["paper"]["unsteady"] == ["random_80"]
    assert doubts["tvf"]["unsteady"] == []
    cells = {row["id"]: row["cells"][0] for row in study["context"]["answer"]["matrix"]}
    assert cells[4]["doubtful"] and not cells[3]["doubtful"] and not cells[5]["doubtful"]


def test_reference_states_stokes_against_navier_stokes(study: dict) -> None:
    ref = study["context"]["reference"]
    assert ref["kind"] == "Stokes"
    assert "2e-3 U" in ref["ns_text"]


def test_why_the_error_stops_falling(study: dict) -> None:
    rows = study["context"]["bias"]["table"]["rows"]
    assert [r["group"] for r in rows if isinstance(r, dict)] == [
        "paper scheme, regular lattice", "tvf scheme, regular lattice"]
    assert [r[0]["text"] for r in rows[1:4]] == ["40²", "60²", "80²"]
    assert "mostly bias" in " ".join(study["context"]["bias"]["sentences"])


def test_captions_name_what_is_on_the_figures(study: dict) -> None:
    for name, words in FIGURE_SUBJECTS.items():
        caption = CAPTIONS[name].lower()
        for word in words:
            assert word.lower() in caption, f"{name}: caption does not say {word!r}"
    assert set(FIGURE_SUBJECTS) >= set(FIGURE_NAMES) | set(HEADLINE_NAMES)
    # in the report: each figure's caption is printed with it
    captions = _parse(study).captions
    for name in (*FIGURE_NAMES, *HEADLINE_NAMES, "particles_strip", "fig_layout_quality"):
        words = FIGURE_SUBJECTS[name]
        assert any(all(w.lower() in c.lower() for w in words) for c in captions), name


def test_one_seed_captions_say_single_realisation(study: dict, seeds3: dict) -> None:
    one = next(f for f in study["context"]["figures"]["headline"] if f["name"] == "fig_schemes")
    assert "single realisation" in one["caption"]
    three = next(f for f in seeds3["context"]["figures"]["headline"]
                 if f["name"] == "fig_schemes")
    assert "Error bars" in three["caption"] and "3 seeds" in three["caption"]
    assert "single realisation" not in three["caption"]


def test_provenance_never_says_unknown(study: dict, tmp_path: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    prov = study["context"]["provenance"]
    texts = [c["text"] for row in prov["table"]["rows"] for c in row]
    assert not any("unknown" in t.lower() for t in texts)
    assert "unknown" not in study["html"].lower()
    # outside git: the sphcore version and source hash identify the code
    monkeypatch.setattr(provenance, "PACKAGE_ROOT", tmp_path)
    outside = provenance.provenance_section({}, [], tmp_path)
    texts = [c["text"] for row in outside["table"]["rows"] for c in row]
    assert not any("unknown" in t.lower() for t in texts)
    assert not outside["in_git"]
    assert outside["source_hash"] in outside["identity"]
    assert provenance.__version__ in outside["identity"]


def test_several_seeds_show_intervals(seeds3: dict) -> None:
    ctx = seeds3["context"]
    assert not ctx["answer"]["one_seed"]
    t = ctx["tables"]["errors"]["tables"][0]
    assert "runs" in t["header"]
    rows = [r for r in t["rows"] if isinstance(r, list)]
    col = t["header"].index("RMS, common mask /U")
    random_40 = next(r for r in rows if r[0]["text"] == "random" and r[1]["text"] == "40²")
    assert " ± " in random_40[col]["text"]
    regular = next(r for r in rows if r[0]["text"] == "regular")
    assert " ± " not in regular[col]["text"]  # one run: no interval
    assert "3 seeds</b>\nper case" in seeds3["html"]
    assert "One seed</b>" not in seeds3["html"]


# ------------------------------------------------------------------------------ PDF
def test_pdf_sections_and_page_one(study: dict) -> None:
    pages = _pdf_pages(study)
    text = " ".join(pages)
    # no sensitivity runs: no placeholder section, the sections after it numbered on
    for title in section_titles(("sensitivity",)).values():
        assert title in text
    assert "Sensitivity: time step" not in text and "were not run for this report" in text
    assert "One seed: single realisations, no intervals." in pages[0]
    assert "seed spread" not in text
    assert "Under paper" in pages[0] and "transport-velocity" in pages[0]
    # the whole claims table is on page 2
    assert SECTION_TITLES["claims"] in pages[1]
    assert SECTION_TITLES["headline"] not in pages[1]


def test_pdf_of_three_seeds_says_seeds_on_page_one(seeds3: dict) -> None:
    pages = _pdf_pages(seeds3)
    assert "3 seeds" in pages[0] and "one seed" not in pages[0].lower()
    # mean ± interval makes the cells wide: the tables are split, none sticks out
    assert layout_problems(seeds3["context"]["layout"]) == []


@pytest.fixture(scope="module")
def layout(study: dict) -> list:
    return study["context"]["layout"]


def test_no_page_but_the_last_nearly_empty(study: dict, layout: list) -> None:
    from pypdf import PdfReader

    reader = PdfReader(study["out"] / "summary.pdf")
    assert len(reader.pages) == len(layout)
    for page, facts in zip(reader.pages[:-1], layout[:-1], strict=True):
        chars = len((page.extract_text() or "").strip())
        assert chars > 300 or len(page.images) > 0, f"page {facts.number}: {chars} characters"
        assert facts.fill > 0.3, f"page {facts.number} is {facts.fill:.0%} filled"
    assert not [p for p in layout_problems(layout) if "nearly empty" in p]


def test_no_table_wider_than_the_text_block(layout: list) -> None:
    tables = [t for f in layout for t in f.tables]
    assert len(tables) > 8
    assert not [o for f in layout for o in f.overflow]
    assert PRINT_WIDTH_MM == pytest.approx(210 - 2 * 14)  # summary.css: 14 mm side margins


def test_the_width_check_catches_a_wide_table() -> None:
    cells = "".join(f"<td>{'x' * 30}</td>" for _ in range(12))
    doc = pdf_document(f"<html><head><style>@page {{ size: A4; margin: 14mm }}</style></head>"
                       f"<body><table><tr>{cells}</tr></table><p>{'text ' * 400}</p></body>"
                       "</html>")
    facts = page_facts(doc)
    assert facts[0].overflow
    assert any("wider than the text block" in p for p in layout_problems(facts))


def test_no_text_below_7pt(layout: list) -> None:
    assert min(f.min_font_pt for f in layout) >= 7.0 - 1e-6
    css = (ROOT / "workflow" / "report" / "summary.css").read_text()
    for size in re.findall(r"font-size:\s*([\d.]+)pt", css):
        assert float(size) >= 7.0
    for size in re.findall(r"font-size:\s*([\d.]+)px", css):
        assert float(size) >= 7.0 * 96 / 72


def test_claims_table_starts_under_its_heading(layout: list) -> None:
    """The claims table flows on from page 2, where its section starts (three schemes' 18
    rows do not fit one page; a table held together would leave page 2 empty)."""
    pages = [f.number for f in layout if "table.claims-detail" in f.tables]
    assert pages and pages[0] == 2


def test_pdf_shows_strips_not_animations(study: dict) -> None:
    from pypdf import PdfReader

    reader = PdfReader(study["out"] / "summary.pdf")
    headline = next(k for k, p in enumerate(reader.pages)
                    if SECTION_TITLES["headline"] in (p.extract_text() or ""))
    images = sum(len(reader.pages[k].images) for k in range(headline, headline + 3))
    assert images >= 4  # two headline figures and the two schemes' strips


# ------------------------------------------------------------------------------ parts
def test_gather_tolerates_missing_inputs(tmp_path: Path) -> None:
    config = study_config([1])
    tables = make_tables([1], config)
    tables["metrics"].to_csv(tmp_path / "metrics.csv", index=False)
    ctx = gather(tmp_path / "metrics.csv", None, {}, None, config=config, repo_dir=None)
    assert any("claims" in n for n in ctx["notes"])
    assert ctx["answer"]["matrix"] == []
    assert any("80²" in n for n in ctx["notes"])  # no series: no verdicts without 80^2


def test_column_formatter_one_notation() -> None:
    f = column_formatter([0.0081, 0.13, 0.041], 3)
    assert [f(x) for x in (0.0081, 0.13)] == ["0.00810", "0.13000"]
    g = column_formatter([1.2e-5, 0.3], 3)
    assert g(1.2e-5) == "1.20e-5" and g(0.3) == "3.00e-1"
    assert column_formatter([20, 40])(40) == "40"
    assert f(float("nan")) == "–"


def test_fmt() -> None:
    assert fmt(0.123456) == "0.1235"
    assert fmt(1.953125e-5) == "1.953e-5"
    assert fmt(7500.0) == "7500"
    assert fmt(float("nan")) == "–"
    assert fmt(12) == "12"
    assert fmt(2.5e7) == "2.5e7"


def test_report_rule_inputs() -> None:
    """The rule hands the report the claim parts, the series, strips and animations."""
    text = (ROOT / "workflow" / "rules" / "report.smk").read_text()
    for name in ("claim_parts=", "series=", "strips=", "animations=", "headline="):
        assert name in text
    script = (ROOT / "workflow" / "scripts" / "report.py").read_text()
    assert "metrics_over_time=" in script and "animations=" in script


def test_the_answer_names_the_case_groups_whose_runs_diverged() -> None:
    """Ten seeds, five random 80^2 runs diverged: the scheme's health sentence on the first
    page says so, with the count; a scheme without divergence says nothing of it."""
    from sphcore.post.run_health import Doubt
    from sphcore.present.report.health import health_sentence

    groups = pd.DataFrame([
        {"scheme": "paper", "distribution": "random", "n": 80, "relaxed": False, "runs": 10,
         "complete": 5, "max_speed_over_U": 1.2},
        {"scheme": "paper", "distribution": "regular", "n": 80, "relaxed": False, "runs": 1,
         "complete": 1, "max_speed_over_U": 1.1},
        {"scheme": "tvf", "distribution": "random", "n": 80, "relaxed": False, "runs": 10,
         "complete": 10, "max_speed_over_U": 1.0}])
    quiet = Doubt(unsteady=[], runs=11, hot=[], over_limit={}, groups=set())
    paper = health_sentence(quiet, [], groups, "paper", 2.0)
    assert "Runs diverged (a particle left the domain): 5 of 10 random 80²" in paper
    assert "regular" not in paper
    assert "diverged" not in health_sentence(quiet, [], groups, "tvf", 2.0)


def test_every_caption_has_one_source() -> None:
    """The report's captions and the workflow's report() captions are the same files:
    sphcore/present/captions/<figure>.rst, one per figure, and no second copy elsewhere."""
    from sphcore.present.names import CAPTION_DIR, CAPTIONS

    root = Path(__file__).resolve().parents[1]
    files = {p.stem for p in CAPTION_DIR.glob("*.rst")}
    assert files == set(CAPTIONS)
    assert not list((root / "workflow" / "report").glob("fig*.rst"))
    rules = (root / "workflow" / "rules" / "postprocess.smk").read_text()
    assert rules.count("{CAPTIONS_DIR}/") >= 3 and "../report/fig" not in rules


def test_page_one_says_what_the_schemes_say_together() -> None:
    """At the fine resolution (claim_fine_n) each scheme's random/regular error and noise
    ratios, and under which scheme the layout weighs most and least on the error."""
    from sphcore.post.config import PostConfig
    from sphcore.present.report.across_schemes import together_sentences
    from sphcore.present.report.health import _num2

    rows = []
    for scheme, (err, noise) in {"a": (2.0, 10.0), "b": (4.0, 50.0), "c": (1.1, 3.0)}.items():
        for dist, e, z in (("regular", 0.01, 1e-4), ("random", 0.01 * err, 1e-4 * noise)):
            for n in (40, 60):
                rows.append({"scheme": scheme, "distribution": dist, "n": n, "start": "layout",
                             "complete": 1, "common_rms_error_over_U": e,
                             "profile_noise_over_U": z})
    groups = pd.DataFrame(rows)
    (text,) = together_sentences(groups, ["a", "b", "c"], PostConfig(claim_fine_n=60))
    assert text.startswith("At 60² the field error of the random start over the lattice's is "
                           "2 under a, 4 under b and 1.1 under c (noise: 10, 50 and 3)")
    assert text.endswith("weighs most on the error under b, least under c.")
    assert together_sentences(groups, ["a"], PostConfig()) == []  # one scheme: nothing to add
    # b's lattice noise at its floor (1e-4 within 2x of 6e-5): its noise ratio is a bound; b's
    # error is its random start's own flow: said where b weighs most
    floored = groups.assign(profile_noise_floor_over_U=[
        6e-5 if r["scheme"] == "b" else 1e-6 for _, r in groups.iterrows()])
    (text,) = together_sentences(floored, ["a", "b", "c"], PostConfig(claim_fine_n=60),
                                 own_flow=["b"], where="section 5")
    assert "(noise: 10, ≥ 50 and 3)" in text
    assert text.endswith("weighs most on the error under b (its random start's own flow, "
                         "section 5), least under c.")
    # the centreline error, free of the schemes' different masks: random/regular 3, 5, 1.5
    # keeps the order of 2, 4, 1.1; 5, 3, 1.5 does not
    for line, order in (({"a": 3.0, "b": 5.0, "c": 1.5}, ""),
                        ({"a": 5.0, "b": 3.0, "c": 1.5}, ", in another order")):
        g = groups.assign(profile_rms_error_over_U=[
            0.02 * (line[r["scheme"]] if r["distribution"] == "random" else 1.0)
            for _, r in groups.iterrows()])
        (text,) = together_sentences(g, ["a", "b", "c"], PostConfig(claim_fine_n=60))
        assert f"(noise: 10, 50 and 3; centreline error, free of the masks: " \
            f"{_num2(line['a'])}, {_num2(line['b'])} and 1.5{order}): the layout" in text


def test_an_artefact_run_is_never_marked_best() -> None:
    """The flaring pseudo-random 80^2 group has the lowest error of its scheme: the mark goes
    to the lowest of the runs that can test a claim."""
    from sphcore.present.report.tables import best_marks

    groups = pd.DataFrame([
        {"scheme": "paper", "distribution": d, "n": n, "relaxed": False, "start": "layout",
         "complete": 1, "err": e}
        for d, n, e in (("regular", 60, 0.040), ("pseudorandom", 60, 0.038),
                        ("pseudorandom", 80, 0.020), ("random", 80, 0.090))])
    assert best_marks(groups, "err", 40) == {2}
    artefacts = {"paper": {("pseudorandom", 80, False), ("random", 80, False)}}
    assert best_marks(groups, "err", 40, artefacts) == {1}


def _bias_series(bias: list[float], noise: float, scheme: str = "tvf") -> pd.DataFrame:
    return pd.DataFrame([{"scheme": scheme, "distribution": "random", "n": 60, "start": "layout",
                          "status": "complete", "instant": k + 1, "time_s": 0.015 * (k + 1),
                          "profile_bias_over_U": b, "profile_noise_over_U": noise}
                         for k, b in enumerate(bias)])


def test_a_bias_far_above_the_noise_is_named_a_coherent_error() -> None:
    """Bias 0.78 U decaying to 0.1 U against 0.016 U noise (tvf's random 60^2 start): the
    sentence names a coherent error, quotes the last-three-instants means (0.12 and 0.016)
    and says it decays; a bias below three times its noise is not named; a flat one stays."""
    from sphcore.present.report.coherent import coherent_sentences

    decaying = _bias_series([0.78, 0.6, 0.4, 0.3, 0.2, 0.15, 0.12, 0.1], 0.016)
    (text,) = coherent_sentences(decaying, ["tvf"], 60, 3)
    assert "coherent" in text and "decays" in text
    assert "0.12 U against 0.016 U noise" in text  # (0.15 + 0.12 + 0.1) / 3 = 0.1233
    assert "0.78 U at t = 0.015 s" in text and "0.1 U at t = 0.12 s" in text
    assert coherent_sentences(_bias_series([0.04] * 8, 0.016), ["tvf"], 60, 3) == []
    (flat,) = coherent_sentences(_bias_series([0.136, 0.14, 0.138, 0.137, 0.136], 0.009,
                                              "delta"), ["delta"], 60, 3)
    assert "stays at one level" in flat


def test_the_lid_at_rest_run_tells_the_start_s_own_flow_from_the_lid_driven_one() -> None:
    """tvf's random 60^2 start at rest moves at 2.0, 0.35, 0.11 U RMS at the first, middle and
    last instant against a field error of 1.8, 0.24, 0.072 U (every ratio within the factor 2):
    the error is the start's own flow. A rest flow a tenth of the error is not; a start that
    does not move at rest leaves the lid-driven flow; a rest run that ended before the last
    instant is compared where it ran."""
    import numpy as np

    from sphcore.present.report.coherent import coherent_sentences

    series = _bias_series([0.78, 0.6, 0.35, 0.2, 0.099], 0.016)
    series["rms_abs_error_over_U"] = [1.8, 0.9, 0.24, 0.12, 0.072]
    t = 0.015 * np.arange(1, 6)  # the instants of the series, in seconds
    own = {"time": t, "speed": np.array([2.0, 1.0, 0.35, 0.2, 0.11]), "rho": (0.34, 2.7)}
    (text,) = coherent_sentences(series, ["tvf"], 60, 3, rest={"tvf": own})
    assert "ranging from 0.34 ρ0 to 2.7 ρ0: at t = 0.015, 0.045, 0.075 s its RMS speed is " \
        "2, 0.35, 0.11 U, against the sheared run's field error of 1.8, 0.24, 0.072 U." in text
    assert "the start's own flow" in text
    small = {**own, "speed": own["speed"] / 10}
    (weak,) = coherent_sentences(series, ["tvf"], 60, 3, rest={"tvf": small})
    assert "does not account for the error alone" in weak and "own flow, set" not in weak
    still = {"time": t, "speed": np.zeros(5), "rho": (1.0, 1.0)}
    (eq,) = coherent_sentences(series, ["tvf"], 60, 3, rest={"tvf": still})
    assert "does not move, its density 1 ρ0 everywhere" in eq and "lid-driven flow" in eq
    short = {"time": t[:3], "speed": own["speed"][:3], "rho": (0.34, 2.7)}
    (cut,) = coherent_sentences(series, ["tvf"], 60, 3, rest={"tvf": short})
    assert "at t = 0.015, 0.045 s its RMS speed is 2, 0.35 U" in cut
    (plain,) = coherent_sentences(series, ["tvf"], 60, 3)
    assert "lid at rest" not in plain


def test_with_seeds_the_lid_at_rest_run_meets_its_own_seed() -> None:
    """Ten seeds, one relaxation per seed: the lowest seed's relaxation stands for the start
    (not seed 10, which sorts first by name, nor another start), and it is set beside that
    seed's sheared run, not the mean over seeds."""
    import numpy as np

    from sphcore.present.report.coherent import coherent_sentences, start_relaxation

    files = {f"tvf/random_60_s{k}_relaxed": f"s{k}.h5" for k in (10, 2, 1)}
    files.update({"tvf/random_600_relaxed": "x.h5", "tvf/pseudorandom_60_relaxed": "y.h5",
                  "paper/random_60_s1_relaxed": "p.h5"})
    assert start_relaxation(files, "tvf", "random", 60) == "s1.h5"
    assert start_relaxation({"tvf/random_60_relaxed": "a.h5"}, "tvf", "random", 60) == "a.h5"
    assert start_relaxation(files, "delta", "random", 60) is None
    one = _bias_series([0.78, 0.35, 0.099], 0.016).assign(seed=1,
                                                           rms_abs_error_over_U=[1.8, 0.24, 0.072])
    two = one.assign(seed=2, rms_abs_error_over_U=[9.0, 9.0, 9.0])
    series = pd.concat([one, two], ignore_index=True)
    own = {"time": 0.015 * np.arange(1, 4), "speed": np.array([2.0, 0.35, 0.11]),
           "rho": (0.34, 2.7), "seed": 1}
    (text,) = coherent_sentences(series, ["tvf"], 60, 3, rest={"tvf": own})
    assert "(the pre-relaxation run of seed 1, beside that seed's sheared run)" in text
    assert "field error of 1.8, 0.24, 0.072 U" in text and "own flow" in text


def test_a_rise_at_an_artefact_resolution_is_not_put_on_the_bias() -> None:
    """The lattice's field error rises 0.036 -> 0.049 U from 60^2 to 80^2 while its bias stays
    at 0.019 -> 0.0195 U and the 80^2 runs are artefacts: the sentence says so and gives the
    error without the lid corners."""
    from sphcore.present.report.bias import bias_context

    rows = [(40, 0.042, 0.040, 0.025, 5e-4), (60, 0.036, 0.035, 0.019, 8e-4),
            (80, 0.049, 0.036, 0.0195, 1.7e-3)]
    groups = pd.DataFrame([{"scheme": "paper", "distribution": "regular", "n": n,
                            "start": "layout", "common_rms_error_over_U": e,
                            "common_rms_error_no_lid_corners_over_U": c,
                            "profile_rms_error_over_U": b, "profile_bias_over_U": b,
                            "profile_noise_over_U": z} for n, e, c, b, z in rows])
    cfg = PostConfig()
    plain = " ".join(bias_context(groups, ["paper"], cfg)["sentences"])
    assert "stops falling" in plain and "not the bias" not in plain
    flagged = " ".join(bias_context(groups, ["paper"], cfg,
                                    artefacts={"paper": {("regular", 80, False)}})["sentences"])
    assert "The rise to 80² is not the bias, which stays at 0.019 → 0.019 U, but the artefact " \
        "runs at 80² (section 4); without the lid corners the error is 0.035 → 0.036 U from " \
        "60² to 80²." in flagged


def test_reference_section_sets_small_biases_against_the_stokes_navier_stokes_gap() -> None:
    """A lattice bias within twice the 2e-3 U Stokes/Navier-Stokes difference (tvf's 0.0028 U)
    is named with what the Navier-Stokes rerun showed; one of 0.019 U (paper's) is not."""
    from sphcore.present.report.sections import reference_section

    ref = reference_section(None, 3, [], [0.0095, 0.049],
                            {"paper": [0.019, 0.025], "tvf": [0.0028, 0.0039]})
    text = ref["ns_text"]
    assert "under tvf 0.0028–0.0039 U" in text and "under paper" not in text
    assert "changes no verdict" in text
    assert "changes no verdict" not in reference_section(None, 3, [], [0.0095],
                                                          {"paper": [0.019]})["ns_text"]


def _numbers(text: str) -> list[float]:
    return [float(x.replace("e−", "e-")) for x in re.findall(r"\d+(?:\.\d+)?(?:e[-−]\d+)?", text)]


def test_page_one_numbers_equal_their_table_entries(study: dict) -> None:
    """One value per quantity: the noise ratios and levels of page 1 and the bottom line's
    field errors are the seed summary's means (the claims' last-instants average), within
    the two significant digits they are printed with."""
    summary = study["tables"]["metrics_summary"]
    layout = summary[(summary["start"] == "layout") & (summary["n"] >= 40)]

    def mean(scheme: str, dist: str, n: int, col: str, relaxed: bool = False) -> float:
        rows = summary[(summary["scheme"] == scheme) & (summary["distribution"] == dist)
                       & (summary["n"] == n) & (summary["relaxed"].astype(bool) == relaxed)]
        (value,) = rows[f"{col}_mean"]
        return float(value)

    tvf = next(s for s in study["context"]["answer"]["schemes"] if s["scheme"] == "tvf")
    noise = tvf["sentences"][0]
    got = re.search(r"random (?:is )?(?:≥\s)?([\d.]+)–([\d.]+)× as noisy as regular", noise)
    ns = sorted({int(n) for n in layout.loc[layout["scheme"] == "tvf", "n"]})
    ratios = [mean("tvf", "random", n, "profile_noise_over_U")
              / mean("tvf", "regular", n, "profile_noise_over_U") for n in ns]
    assert got, noise
    assert float(got.group(1)) == pytest.approx(min(ratios), rel=0.05)
    assert float(got.group(2)) == pytest.approx(max(ratios), rel=0.05)
    levels = [mean("tvf", "regular", n, "profile_noise_over_U") for n in ns]
    printed = _numbers(re.search(r"as noisy as regular \(([^ ]+) U", noise).group(1)
                       .replace("–", " "))
    assert printed == pytest.approx([min(levels), max(levels)][:len(printed)], rel=0.05)
    # the bottom line: the relaxed random 60^2 start against the lattice, as printed
    bottom = " ".join(study["context"]["answer"]["bottom"])
    found = []
    for names, values in re.findall(r"lattice's field error under ([\w ,]+?) \(([^)]*)\)",
                                    bottom):
        schemes = re.split(r", | and ", names)
        pairs = re.findall(r"([\d.]+) against ([\d.]+) U", values)
        assert len(schemes) == len(pairs)
        for scheme, (a, b) in zip(schemes, pairs, strict=True):
            found.append(scheme)
            assert float(a) == pytest.approx(
                mean(scheme, "random", 60, "common_rms_error_over_U", relaxed=True), rel=0.05)
            assert float(b) == pytest.approx(
                mean(scheme, "regular", 60, "common_rms_error_over_U"), rel=0.05)
    assert sorted(found) == ["paper", "tvf"]


def test_runs_whose_particles_merge_are_named() -> None:
    """Two fluid particles at one position (the paper solver's lattice at 40², no short-range
    repulsion) are named in section 4; 4.4e-8 Δ counts as merged, 0.0011 Δ does not."""
    from sphcore.present.report.render import _merged_runs

    sub = pd.DataFrame([{"distribution": d, "n": n, "start": "layout",
                         "history_min_distance_over_spacing": v}
                        for d, n, v in (("regular", 20, 4.4e-8), ("regular", 40, 0.0),
                                        ("random", 40, 0.0011), ("random", 60, 0.46))])
    assert _merged_runs(sub) == ["regular_20", "regular_40"]


def test_no_absolute_path_of_the_machine_in_the_report(study: dict) -> None:
    """The report names its configuration files, figures and runs by the project's relative
    paths, never by where this machine keeps them (here a temporary folder and the checkout)."""
    from pypdf import PdfReader

    pdf = " ".join(p.extract_text() or "" for p in PdfReader(study["out"] / "summary.pdf").pages)
    for text in (study["html"], pdf):
        for where in (str(ROOT), str(study["root"]), str(Path.home())):
            assert where not in text
