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


def _cli(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sphcore.cli", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_tvf_run_from_the_command_line(tmp_path, capsys) -> None:
    out = tmp_path / "tvf.h5"
    assert main(["run", "--scheme", "tvf", "--distribution", "random", "--n", "10",
                 "--t-end", "0.003", "--sound-speed", "auto", "--quiet", "-o", str(out)]) == 0
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert '"scheme": "tvf"' in text and "random_10" in text
    # walls: the 16n + 64 dummy particles of four lattice layers
    assert "walls 224" in text


def test_delta_run_from_the_command_line(tmp_path, capsys) -> None:
    # the options of tvf that mean the same for delta: --t-end, --sound-speed auto|C, --dt
    out = tmp_path / "delta.h5"
    assert main(["run", "--scheme", "delta", "--distribution", "random", "--n", "10",
                 "--t-end", "0.003", "--sound-speed", "auto", "--delta", "0.1", "--quiet", "-o",
                 str(out)]) == 0
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert '"scheme": "delta"' in text and '"kernel": "wendland_c2"' in text
    assert "walls 224" in text  # the 16n + 64 dummy particles of tvf's four lattice layers
    res = _cli("run", "--scheme", "delta", "--background-pressure", "1", "-o",
               str(tmp_path / "x.h5"))
    assert res.returncode != 0 and "--background-pressure belongs to --scheme tvf" in res.stderr
    res = _cli("run", "--scheme", "paper", "--delta", "0.1", "-o", str(tmp_path / "x.h5"))
    assert res.returncode != 0 and "--delta belongs to --scheme delta" in res.stderr
    help_text = _cli("run", "--help").stdout
    assert "delta" in help_text and "density-diffusion" in help_text


def test_an_option_of_the_other_scheme_is_an_error(tmp_path) -> None:
    res = _cli("run", "--scheme", "tvf", "--xsph-eps", "0.2", "-o", str(tmp_path / "x.h5"))
    assert res.returncode != 0
    assert "--xsph-eps belongs to --scheme paper" in res.stderr
    res = _cli("run", "--t-end", "0.1", "--steps", "10", "-o", str(tmp_path / "x.h5"))
    assert res.returncode != 0 and "not both" in res.stderr


def test_out_of_range_run_options_name_the_option_and_value(tmp_path) -> None:
    for option, value, words in (("--threads", "0", ">= 1, got 0"),
                                 ("--history-every", "0", ">= 1, got 0"),
                                 ("--snapshot-every", "-1", ">= 0, got -1"),
                                 ("--seed", "-1", ">= 0, got -1")):
        res = _cli("run", option, value, "-o", str(tmp_path / "x.h5"))
        assert res.returncode == 2
        assert f"argument {option}: must be an integer {words}" in res.stderr, res.stderr


def test_files_that_are_not_run_files_are_named(tmp_path) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text("not a run\n")
    for target in (notes, tmp_path):
        res = _cli("info", str(target))
        assert res.returncode == 2 and str(target) in res.stderr
        assert "Traceback" not in res.stderr and "HDF5-DIAG" not in res.stderr
        res = _cli("run", "--n", "10", "--steps", "5", "--initial", str(target), "-o",
                   str(tmp_path / "r.h5"))
        assert res.returncode == 2 and str(target) in res.stderr
        assert "Traceback" not in res.stderr
    assert not (tmp_path / "r.h5").exists()


def test_an_unwritable_output_fails_before_the_first_step(tmp_path) -> None:
    res = _cli("run", "--n", "10", "--steps", "100000", "-o", str(tmp_path))
    assert res.returncode == 2 and "is a directory" in res.stderr
    blocked = tmp_path / "file"
    blocked.write_text("")
    res = _cli("run", "--n", "10", "--steps", "100000", "-o", str(blocked / "sub" / "r.h5"))
    assert res.returncode == 2 and "cannot be written" in res.stderr


def test_version_and_exit_codes_are_stated(capsys) -> None:
    import pytest

    from sphcore import __version__
    from sphcore.cli import EXIT_CODES

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"sphcore {__version__}"
    with pytest.raises(SystemExit):
        main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for code, meaning in EXIT_CODES.items():
        assert f"{code} {' '.join(meaning.split())}" in text


def test_bad_input_exits_2_and_a_divergence_3(tmp_path) -> None:
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "sphcore.cli", "run", "--n", "10",
                               "--quiet", *args], capture_output=True, text=True)

    res = run("--t-end", "0.1", "--steps", "5", "-o", str(tmp_path / "a.h5"))
    assert res.returncode == 2 and "not both" in res.stderr
    res = run("--dt", "0.05", "--steps", "50", "-o", str(tmp_path / "b.h5"))
    assert res.returncode == 3 and "diverged" in res.stderr
    assert (tmp_path / "b.diverged.h5").exists() and not (tmp_path / "b.h5").exists()
