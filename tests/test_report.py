"""The summary report, rendered from a small synthetic results set (HTML and PDF)."""

from __future__ import annotations

import base64
import json
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sphcore.io import RunData, write_run
from sphcore.present.formatting import PNG_SIGNATURE, column_label, fmt
from sphcore.present.render import SECTION_TITLES, gather, render_html, render_report

FIGURES = [
    "fig1_initial", "fig2_abs_error", "fig3_rel_error", "fig4_v_horizontal_centreline",
    "fig5_u_vertical_centreline", "fig_history", "fig_convergence", "fig_relaxation",
    "fig_reference",
]
MISSING = {"fig3_rel_error", "fig_convergence"}  # left out on purpose

CONFIG = {
    "study": {"distributions": ["regular", "pseudorandom", "random"],
              "resolutions": [20, 40, 60, 80], "seeds": [1], "jitter": 0.3},
    "physics": {"length": 1e-3, "lid_speed": 1e-3, "rho0": 1000.0, "eta": 1e-3,
                "sound_speed": 0.01},
    "numerics": {"scheme": "paper", "kernel": "cubic_spline", "dt": 2e-5, "steps": 7500,
                 "snapshot_every": 500, "xsph_eps": 0.3, "wall_r0_factor": 0.5,
                 "wall_strength": 1e-2, "wall_p1": 12, "wall_p2": 4, "h_factor": 1.0,
                 "threads": 1},
    "relaxation": {"cases": ["random_60"], "ke_fraction": 0.01, "max_steps": 20000},
    "reference": {"n_cells": 64},
    "postprocessing": {"grid": 41},
    "report": {"significant_digits": 4},
}

CLAIMS = pd.DataFrame({
    "claim_id": ["C1", "C2", "C3", "C4"],
    "claim": ["regular gives the smallest error at 40² and above",
              "random is the noisiest", "20² is too coarse",
              "pre-relaxation does not improve random_60"],
    "metric": ["rms_abs_error_over_U", "noise_u_vertical_over_U", "rms_abs_error_over_U",
               "rms_abs_error_over_U"],
    "values": ["regular=0.0412; random=0.0877", "random=0.0213", "0.1932", "0.0611 vs 0.0633"],
    "threshold": ["< 1", "> 2x", "> 0.1", "within 10 %"],
    "verdict": ["reproduced", "reproduced", "not reproduced", "inconclusive"],
})


def _metrics() -> pd.DataFrame:
    rng = np.random.default_rng(7)
    rows = []
    for dist, scale in (("regular", 1.0), ("pseudorandom", 1.4), ("random", 2.0)):
        for n in (20, 40, 60, 80):
            rows.append({"case_id": f"{dist}_{n}", "distribution": dist, "n": n, "seed": 1,
                         "relaxed": False, "status": "complete",
                         "base": scale * 2.0 / n})
    rows.append({"case_id": "random_60_relaxed", "distribution": "random", "n": 60, "seed": 1,
                 "relaxed": True, "status": "complete", "base": 2.0 * 2.1 / 60})
    df = pd.DataFrame(rows)
    b = df.pop("base").to_numpy()
    k = len(df)
    df["rms_abs_error_over_U"] = b
    df["max_abs_error_over_U"] = 3 * b
    df["rms_rel_error"] = 5 * b
    df["rms_error_v_horizontal_over_U"] = 0.8 * b
    df["rms_error_u_vertical_over_U"] = 0.9 * b
    df["noise_v_horizontal_over_U"] = 0.1 * b + rng.uniform(0, 1e-4, k)
    df["noise_u_vertical_over_U"] = 0.1 * b + rng.uniform(0, 1e-4, k)
    df["kinetic_energy_final"] = 1e-13 * (1 - b)
    df["kinetic_energy_drift"] = rng.uniform(-0.05, 0.05, k)
    df["max_speed_over_U"] = 1 + 10 * b
    df["min_distance_over_spacing"] = 0.9 - 5 * b
    df["wall_seconds"] = df["n"].to_numpy() ** 2 * 0.05
    df["particle_steps_per_second"] = 7500 * (df["n"] ** 2 + 8 * df["n"]) / df["wall_seconds"]
    # one diverged run: its (tiny) error must not be marked best
    df.loc[df["case_id"] == "random_80", ["status", "rms_abs_error_over_U"]] = ["diverged", 1e-9]
    return df


def _png(path: Path, shape: tuple[float, float]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=shape, dpi=60)
    x = np.linspace(0, 1, 50)
    ax.plot(x, np.sin(6 * x))
    ax.set_xlabel("x / L")
    ax.set_ylabel("v / U")
    ax.set_title(path.stem)
    fig.savefig(path)
    plt.close(fig)


def _relax_file(path: Path) -> None:
    steps = 40
    t = np.arange(1, steps + 1) * 2e-5
    ke = 1e-12 * t / t[5] * np.exp(-t / t[5])
    data = RunData(
        attrs={"case_id": "random_60_relaxed", "steps_done": steps, "status": "complete",
               "message": "", "relax_stop_reason": "ke_fraction", "ke_peak": float(ke.max()),
               "ke_final": float(ke[-1]), "params": json.dumps({"dt": 2e-5})},
        initial_x=np.zeros((4, 2)), initial_v=np.zeros((4, 2)),
        walls_x=np.zeros((2, 2)), walls_v=np.zeros((2, 2)),
        final={"x": np.zeros((4, 2)), "v": np.zeros((4, 2))},
        history={"time": t, "kinetic_energy": ke, "max_speed": np.sqrt(ke) * 1e3},
    )
    write_run(path, data)


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("study")
    tables = root / "results" / "tables"
    figs = root / "results" / "figures"
    tables.mkdir(parents=True)
    figs.mkdir(parents=True)
    metrics = _metrics()
    metrics.to_csv(tables / "metrics.csv", index=False)
    CLAIMS.to_csv(tables / "claims.csv", index=False)
    for name in FIGURES:
        if name not in MISSING:
            # the grid figure is tall, like the paper's 4 x 3 panels
            _png(figs / f"{name}.png", (6, 8) if name == "fig1_initial" else (6, 3.5))
    ref = root / "results" / "reference" / "summary.json"
    ref.parent.mkdir(parents=True)
    ref.write_text(json.dumps({
        "psi_min": -0.100076, "vortex_x_over_L": 0.5, "vortex_y_over_L": 0.76472,
        "u_min": -0.2067, "u_min_y_over_L": 0.5318, "v_max": 0.1836, "v_max_x_over_L": 0.2113,
        "v_min": -0.1836, "v_min_x_over_L": 0.7887, "mesh": "64x64 graded, P2/P1",
        "solve_seconds": 3.21, "corner_eddy_psi": 2.2e-6, "residual": 1e-14}))
    relax = root / "results" / "runs" / "random_60_relaxed" / "relax.h5"
    _relax_file(relax)
    bench = root / "benchmarks" / "simulate"
    bench.mkdir(parents=True)
    for k, secs in enumerate((12.5, 30.25)):
        pd.DataFrame({"s": [secs], "h:m:s": ["0:00:12"], "max_rss": [100.0]}).to_csv(
            bench / f"case{k}.tsv", sep="\t", index=False)
    out = root / "results" / "report"
    context = render_report(
        tables / "metrics.csv", tables / "claims.csv",
        {name: figs / f"{name}.png" for name in FIGURES}, ref,
        out / "summary.html", out / "summary.pdf", config=CONFIG,
        relax_files=[relax], benchmarks_dir=root / "benchmarks", repo_dir=root,
    )
    return {"root": root, "out": out, "metrics": metrics, "context": context}


class _Collector(HTMLParser):
    """Images and table cells (text per row, class per cell) of an HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.imgs: list[str] = []
        self.tables: list[dict] = []
        self._cell: list[str] | None = None
        self._cls = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src") or "")
        elif tag == "table":
            self.tables.append({"cls": a.get("class") or "", "rows": []})
        elif tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th"):
            self._cell, self._cls = [], a.get("class") or ""

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1]["rows"][-1].append(("".join(self._cell).strip(), self._cls))
            self._cell = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def _parse(results: dict) -> tuple[str, _Collector]:
    text = (results["out"] / "summary.html").read_text(encoding="utf-8")
    parser = _Collector()
    parser.feed(text)
    parser.close()
    return text, parser


def test_html_is_self_contained(results: dict) -> None:
    text, parser = _parse(results)
    assert text.lstrip().startswith("<!DOCTYPE html>")
    assert parser.imgs, "no figures embedded"
    assert len(parser.imgs) == len(FIGURES) - len(MISSING)
    for src in parser.imgs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]).startswith(PNG_SIGNATURE)
    # nothing is fetched from elsewhere: no external stylesheets, scripts or images
    assert "<link" not in text and "<script" not in text and "http://" not in text
    assert "@media print" in text and "A4" in text


def test_missing_figures_are_noted(results: dict) -> None:
    text, _ = _parse(results)
    for name in MISSING:
        assert f"{name}.png was not produced" in text
    assert any("fig3_rel_error" in n for n in results["context"]["notes"])


def test_claims_table(results: dict) -> None:
    _, parser = _parse(results)
    claims = next(t for t in parser.tables if t["cls"] == "claims")
    body = claims["rows"][1:]
    assert len(body) == len(CLAIMS)
    for row, (_, expected) in zip(body, CLAIMS.iterrows(), strict=True):
        texts = [c[0] for c in row]
        assert texts[0] == expected["claim_id"]
        assert texts[3] == expected["values"]
        assert texts[-1] == expected["verdict"]
    assert "2 reproduced, 1 not reproduced, 1 inconclusive" in results["context"]["claims"][
        "sentence"]


def test_metrics_table(results: dict) -> None:
    _, parser = _parse(results)
    metrics = results["metrics"]
    table = next(t for t in parser.tables if t["cls"] == "metrics")
    header = [c[0] for c in table["rows"][0]]
    body = table["rows"][1:]
    assert len(body) == len(metrics)
    col = header.index(column_label("rms_abs_error_over_U"))
    speed = header.index(column_label("max_speed_over_U"))
    for row, (_, expected) in zip(body, metrics.iterrows(), strict=True):
        assert row[0][0] == expected["case_id"]
        assert row[col][0] == fmt(expected["rms_abs_error_over_U"])
    # the best error among completed runs is regular_80, not the diverged random_80
    best = [row[0][0] for row in body if "best" in row[col][1]]
    assert best == ["regular_80"]
    assert not any("best" in row[speed][1] for row in body)  # unranked column


def test_timestep_and_reference_numbers(results: dict) -> None:
    ctx = results["context"]
    rows = ctx["timestep"]["table"]["rows"]
    assert [r[0]["text"] for r in rows] == ["20", "40", "60", "80"]
    # viscous limit at n = 80: 0.125 h^2 / nu = 0.125 (1.25e-5)^2 / 1e-6 = 1.953e-5 s
    assert rows[-1][3]["text"] == "1.953e-5"
    assert "bad" in rows[-1][4]["cls"]  # dt = 2e-5 exceeds it
    ref = ctx["reference"]["table"]["rows"]
    assert ref[0][1]["text"] == "-0.10008" and ref[0][2]["text"] == "-0.10008"
    assert ctx["performance"]["bench"]["total"] == pytest.approx(42.75)


def test_relaxation_section(results: dict) -> None:
    relax = results["context"]["relaxation"]
    (run,) = relax["runs"]
    assert run["case"] == "random_60_relaxed" and not run["error"]
    keys = [r[0]["text"] for r in run["table"]["rows"]]
    assert "relax_stop_reason" in keys and "final / peak" in keys
    effect_cases = {r[1]["text"] for r in relax["effect"]["rows"]}
    assert effect_cases == {"random_60"}


def test_pdf(results: dict) -> None:
    from pypdf import PdfReader

    pdf = PdfReader(results["out"] / "summary.pdf")
    assert 8 <= len(pdf.pages) <= 30
    text = " ".join(page.extract_text() for page in pdf.pages)
    text = " ".join(text.split())
    for title in SECTION_TITLES.values():
        assert title in text
    for verdict in ("reproduced", "not reproduced", "inconclusive"):
        assert verdict in text
    landscape = [p for p in pdf.pages if float(p.mediabox.width) > float(p.mediabox.height)]
    assert landscape, "the metrics section should be on a landscape page"


def test_several_seeds_show_mean_and_std(tmp_path: Path) -> None:
    from sphcore.post.metrics import metrics_summary

    metrics = _metrics()
    metrics = metrics[metrics["n"] == 40]
    two = pd.concat([metrics, metrics.assign(seed=2, case_id=metrics["case_id"] + "_s2",
                                             rms_abs_error_over_U=metrics[
                                                 "rms_abs_error_over_U"] * 1.5)])
    two.to_csv(tmp_path / "metrics.csv", index=False)
    # the summary table of the tables step (mean and sample std over seeds) is what is shown
    metrics_summary(two).to_csv(tmp_path / "metrics_summary.csv", index=False)
    ctx = gather(tmp_path / "metrics.csv", None, {}, None, config={}, repo_dir=None,
                 metrics_summary=tmp_path / "metrics_summary.csv")
    seeds = ctx["seeds"]["table"]
    col = seeds["header"].index(column_label("rms_abs_error_over_U"))
    reg = next(r for r in seeds["rows"] if r[0]["text"] == "regular")
    mean = 0.05 * 1.25
    assert reg[col]["text"].startswith(fmt(mean) + " ± ")
    # one seed, or no summary table: no seed section
    assert gather(tmp_path / "metrics.csv", None, {}, None, config={}, repo_dir=None)[
        "seeds"] is None
    html = render_html(ctx)  # renders with no figures, claims, reference or config
    assert "Mean ± standard deviation over seeds" in html
    assert "is missing" in html or "No claims table" in html


def test_fmt() -> None:
    assert fmt(0.123456) == "0.1235"
    assert fmt(1.953125e-5) == "1.953e-5"
    assert fmt(7500.0) == "7500"
    assert fmt(float("nan")) == "–"
    assert fmt(12) == "12"
    assert fmt(2.5e7) == "2.5e7"
