"""The sensitivity studies: what each variant changes, the 80²/60² table, the sentences the
report draws from it and the report section."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from sphcore.present.report.sensitivity import sensitivity_section
from sphcore.schemes.paper.params import PaperParams
from sphcore.schemes.tvf.params import TVFParams
from sphcore.study.sensitivity import (
    sensitivity_conclusions,
    sensitivity_findings,
    sensitivity_table,
    variant_params,
)


def test_halving_dt_keeps_the_physical_time_and_xsph_variant_halves_eps() -> None:
    base = PaperParams()  # the paper's dt = 2e-5 s, 7500 steps: t = 0.15 s
    half = variant_params(base, "dt_half", 60)
    assert half.dt == base.dt / 2 and half.run_steps * half.dt == pytest.approx(0.15)
    assert half.xsph_eps == base.xsph_eps
    both = variant_params(base, "dt_half_xsph_half", 60)
    assert both.xsph_eps == base.xsph_eps / 2 and both.run_steps == 2 * base.run_steps


def test_sound_speed_variants_scale_the_auto_value_at_each_resolution() -> None:
    base = TVFParams()
    for n in (60, 80):
        assert variant_params(base, "c0_half", n).c0(n) == pytest.approx(0.5 * base.c0(n))
        assert variant_params(base, "c0_double", n).c0(n) == pytest.approx(2.0 * base.c0(n))


def test_a_variant_of_the_other_scheme_is_refused() -> None:
    with pytest.raises(ValueError, match="tvf"):
        variant_params(PaperParams(), "c0_half", 60)


def _metrics(scheme: str, values: dict[tuple[str, int], float]) -> pd.DataFrame:
    return pd.DataFrame([{"scheme": scheme, "distribution": d, "n": n, "start": "layout",
                          "status": "complete", "rms_abs_error_over_U": e,
                          "profile_noise_over_U": e / 10} for (d, n), e in values.items()])


def _table() -> pd.DataFrame:
    # the paper's 80^2 worse at its dt (1.5x, 2.5x), no longer with dt/2 (1.0x, 0.75x)
    main = pd.concat([
        _metrics("paper", {("regular", 60): 0.04, ("regular", 80): 0.06,
                           ("random", 60): 0.04, ("random", 80): 0.10}),
        _metrics("tvf", {("regular", 60): 0.012, ("regular", 80): 0.010,
                         ("random", 60): 0.07, ("random", 80): 0.05})])
    variant = _metrics("paper", {("regular", 60): 0.04, ("regular", 80): 0.04,
                                 ("random", 60): 0.04, ("random", 80): 0.03})
    return sensitivity_table(main, variant.assign(variant="dt_half_xsph_half"))


def test_the_table_gives_the_ratio_of_80_to_60() -> None:
    t = _table().set_index(["scheme", "variant", "distribution"])
    assert t.loc[("paper", "baseline", "random"), "rms_abs_error_over_U_ratio_80_60"] == \
        pytest.approx(2.5)
    assert t.loc[("paper", "dt_half_xsph_half", "regular"),
                 "rms_abs_error_over_U_ratio_80_60"] == pytest.approx(1.0)
    assert math.isclose(t.loc[("tvf", "baseline", "regular"),
                              "profile_noise_over_U_ratio_80_60"], 10 / 12)


def test_findings_say_when_80_is_no_longer_worse_and_when_it_never_was() -> None:
    findings = sensitivity_findings(_table())
    paper = next(f for f in findings if f.startswith("Under paper, the field error"))
    assert "regular 1.50, random 2.50 in the main study" in paper
    assert "(80² is no longer worse)" in paper
    tvf = next(f for f in findings if f.startswith("Under tvf, the field error"))
    assert "80² is not worse" in tvf


def test_findings_name_the_layouts_where_80_stays_worse() -> None:
    table = _table()
    row = (table["variant"] == "dt_half_xsph_half") & (table["distribution"] == "random")
    table.loc[row, "rms_abs_error_over_U_ratio_80_60"] = 1.8  # random stays worse
    paper = sensitivity_findings(table)[0]
    assert "80² is no longer worse for regular only" in paper


def test_report_section_flags_ratios_above_the_margin(tmp_path) -> None:
    path = tmp_path / "sensitivity.csv"
    _table().to_csv(path, index=False)
    notes: list[str] = []
    section = sensitivity_section(path, notes)
    assert not notes and section is not None and section["findings"]
    cells = [c for row in section["table"]["rows"] if isinstance(row, list) for c in row]
    flagged = sorted(c["text"] for c in cells if "warn" in c["cls"])
    # paper baseline error 1.50 and 2.50 and noise 1.50 and 2.50: nothing else above 1.1
    assert flagged == ["1.50", "1.50", "2.50", "2.50"]
    assert sensitivity_section(tmp_path / "absent.csv", notes) is None


def test_conclusions_tell_a_time_step_effect_from_a_resolution_effect() -> None:
    table = _table()
    paper, tvf = sensitivity_conclusions(table)
    assert "not with dt/2 and ε_X/2 (dt_half_xsph_half)" in paper and "not of resolution" in paper
    assert tvf.startswith("Under tvf, 80² is not worse")
    row = (table["variant"] == "dt_half_xsph_half") & (table["distribution"] == "random")
    table.loc[row, "rms_abs_error_over_U_ratio_80_60"] = 1.8  # random stays worse
    assert "an effect of resolution" in sensitivity_conclusions(table)[0]
