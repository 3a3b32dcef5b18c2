"""The sphcore command line."""

from __future__ import annotations

import subprocess
import sys

from sphcore.cli import main


def test_run_and_info(tmp_path, capsys) -> None:
    out = tmp_path / "out.h5"
    cfg = tmp_path / "scheme.yaml"
    cfg.write_text("steps: 30\nxsph_eps: 0.2\n")
    code = main(["run", "--distribution", "random", "--n", "10", "--seed", "3", "--config",
                 str(cfg), "--dt", "1e-5", "--quiet", "-o", str(out)])
    assert code == 0
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "random_10" in text and "complete" in text
    assert '"xsph_eps": 0.2' in text and '"dt": 1e-05' in text and '"steps": 30' in text


def test_bad_parameter_is_named(tmp_path) -> None:
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("xsph: 0.2\n")
    res = subprocess.run([sys.executable, "-m", "sphcore.cli", "run", "--config", str(cfg), "-o",
                          str(tmp_path / "x.h5")], capture_output=True, text=True)
    assert res.returncode != 0
    assert "xsph" in res.stderr and "unknown" in res.stderr
    res = subprocess.run([sys.executable, "-m", "sphcore.cli", "run", "--dt", "-1", "-o",
                          str(tmp_path / "x.h5")], capture_output=True, text=True)
    assert res.returncode != 0 and "'dt'" in res.stderr


def test_help_explains_units() -> None:
    res = subprocess.run([sys.executable, "-m", "sphcore.cli", "run", "--help"],
                         capture_output=True, text=True)
    assert res.returncode == 0
    assert "[m/s]" in res.stdout and "time step [s]" in res.stdout
