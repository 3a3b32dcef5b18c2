"""A killed run resumes where it stopped: killed with SIGKILL at a random step, resumed, it ends
in a run file identical to an uninterrupted run's (every dataset, every attribute but timings
and creation time), for every scheme, for a relaxation and a packing, at one and two threads;
and each bad checkpoint (damaged, truncated, of another run, of a newer format, a failed
write) leads to a fresh start or a kept previous checkpoint, said in one sentence."""

from __future__ import annotations

import errno
import logging
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from sphcore.cavity.case import run_case
from sphcore.cavity.packing import pack_case
from sphcore.cavity.relax import relax_case
from sphcore.files import checkpoints
from sphcore.files.checkpoints import checkpoint_path
from sphcore.params import CaseSpec
from sphcore.schemes import SCHEME_NAMES, params_from_dict

# attributes that differ between any two runs of the same case (timing, time of creation)
VOLATILE = {"wall_seconds", "particle_steps_per_second", "created"}
STEPS = 3000  # long enough to be killed mid-run from a polling loop at 20^2 ...
# ... but under `delta` a random 20^2 start loses a particle through the walls after ~2100
# steps (t = 0.87 s): its runs here stop short of that
SCHEME_STEPS = {name: STEPS for name in SCHEME_NAMES} | {"delta": 1400}
EVERY = 150
PACK_ITERS = 30000  # packing iterations of the killed packing: long enough to kill mid-run
SNAPSHOT_EVERY = 500
N = 20


def _datasets(f: h5py.File) -> dict[str, np.ndarray]:
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                 if isinstance(obj, h5py.Dataset) else None)
    return out


def assert_same_run_file(a: Path, b: Path) -> None:
    """Every dataset equal bit for bit, every group and root attribute equal but VOLATILE."""
    with h5py.File(a) as fa, h5py.File(b) as fb:
        da, db = _datasets(fa), _datasets(fb)
        assert sorted(da) == sorted(db)
        for name in da:
            assert np.array_equal(da[name], db[name], equal_nan=True), name
        attrs_a = {k: v for k, v in fa.attrs.items() if k not in VOLATILE}
        attrs_b = {k: v for k, v in fb.attrs.items() if k not in VOLATILE}
        assert attrs_a.keys() == attrs_b.keys()
        for key in attrs_a:
            assert str(attrs_a[key]) == str(attrs_b[key]), key
        for name in fa["snapshots"]:
            assert dict(fa["snapshots"][name].attrs) == dict(fb["snapshots"][name].attrs)


def saved_step(path: Path) -> int:
    """The step a checkpoint holds (0 when it is absent or being replaced)."""
    try:
        with h5py.File(path, "r") as f:
            return int(f.attrs["done"])
    except (OSError, KeyError):
        return 0


def kill_at_random_step(code: str, checkpoint: Path, total: int) -> tuple[int, float]:
    """Run ``code`` in a fresh Python, SIGKILL it once its checkpoint holds a random step of
    the first half and a random further fraction of a second has passed; returns (the step
    waited for, the extra delay [s])."""
    rng = random.Random()
    target = rng.randrange(EVERY, total // 2)
    delay = rng.uniform(0.0, 0.25)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        while saved_step(checkpoint) < target:
            assert proc.poll() is None, (
                f"the run ended before step {target} was saved:\n{proc.stdout.read().decode()}")
            time.sleep(0.01)
        time.sleep(delay)
        assert proc.poll() is None, f"the run ended within {delay:.2f} s of step {target}"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    return target, delay


PRELUDE = """
from sphcore.runtime import configure
configure()
from sphcore.params import CaseSpec
from sphcore.schemes import params_from_dict
"""


def _params(scheme: str, **extra):
    return params_from_dict({"scheme": scheme, "steps": SCHEME_STEPS[scheme], **extra})


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("scheme", SCHEME_NAMES)
def test_a_run_killed_at_a_random_step_resumes_bit_for_bit(tmp_path: Path, scheme: str,
                                                           threads: int, caplog) -> None:
    case = CaseSpec("random", N, seed=3)
    whole = tmp_path / "whole.h5"
    run_case(case, _params(scheme), whole, snapshot_every=SNAPSHOT_EVERY, threads=threads,
             checkpoint_every=10**9, progress=False)
    out = tmp_path / "killed" / "run.h5"
    code = PRELUDE + f"""
from sphcore.cavity.case import run_case
run_case(CaseSpec("random", {N}, seed=3), params_from_dict({{"scheme": "{scheme}",
         "steps": {SCHEME_STEPS[scheme]}}}), "{out}", snapshot_every={SNAPSHOT_EVERY},
         threads={threads}, checkpoint_every={EVERY}, progress=False)
"""
    target, delay = kill_at_random_step(code, checkpoint_path(out), SCHEME_STEPS[scheme])
    assert not out.exists(), "a killed run left a run file"
    assert checkpoint_path(out).exists()
    at = saved_step(checkpoint_path(out))
    with caplog.at_level(logging.INFO, logger="sphcore"):
        run_case(case, _params(scheme), out, snapshot_every=SNAPSHOT_EVERY, threads=threads,
                 checkpoint_every=EVERY, resume=True, progress=False)
    assert f"resumed from step {at} of {SCHEME_STEPS[scheme]}" in caplog.text, (target, delay)
    assert not checkpoint_path(out).exists(), "the checkpoint outlived its run file"
    assert_same_run_file(whole, out)


def test_a_run_resumed_at_another_thread_count_has_the_same_bits(tmp_path: Path) -> None:
    case = CaseSpec("pseudorandom", N, seed=2)
    whole, out = tmp_path / "whole.h5", tmp_path / "run.h5"
    run_case(case, _params("tvf"), whole, snapshot_every=SNAPSHOT_EVERY, threads=2,
             checkpoint_every=10**9, progress=False)
    interrupt_after_saves(2, lambda: run_case(case, _params("tvf"), out, threads=1,
                                              snapshot_every=SNAPSHOT_EVERY,
                                              checkpoint_every=EVERY, progress=False))
    run_case(case, _params("tvf"), out, snapshot_every=SNAPSHOT_EVERY, threads=2,
             checkpoint_every=EVERY, resume=True, progress=False)
    assert_same_run_file(whole, out)


def test_a_killed_relaxation_resumes_bit_for_bit(tmp_path: Path) -> None:
    # a ke_fraction no layout reaches: the relaxation runs to max_steps, long enough to kill
    opts = "ke_fraction=1e-30, max_steps=3000, min_steps=10"
    case = CaseSpec("random", N, seed=4, start="relaxed")
    whole = tmp_path / "whole.h5"
    relax_case(case, _params("tvf"), whole, ke_fraction=1e-30, max_steps=3000, min_steps=10,
               checkpoint_every=10**9, progress=False)
    out = tmp_path / "killed" / "relax.h5"
    code = PRELUDE + f"""
from sphcore.cavity.relax import relax_case
relax_case(CaseSpec("random", {N}, seed=4, start="relaxed"), params_from_dict({{"scheme":
           "tvf", "steps": {STEPS}}}), "{out}", {opts}, checkpoint_every={EVERY},
           progress=False)
"""
    kill_at_random_step(code, checkpoint_path(out), 3000)
    assert not out.exists()
    relax_case(case, _params("tvf"), out, ke_fraction=1e-30, max_steps=3000, min_steps=10,
               checkpoint_every=EVERY, resume=True, progress=False)
    assert_same_run_file(whole, out)


def test_a_relaxation_that_settles_after_a_resume_stops_where_an_unbroken_one_does(
        tmp_path: Path) -> None:
    case = CaseSpec("random", N, seed=4, start="relaxed")
    opts = {"ke_fraction": 1e-3, "max_steps": 20000, "min_steps": 10}
    whole, out = tmp_path / "whole.h5", tmp_path / "relax.h5"
    data = relax_case(case, _params("paper"), whole, checkpoint_every=10**9, progress=False,
                      **opts)
    assert data.attrs["relax_stop_reason"] == "ke_fraction"
    interrupt_after_saves(1, lambda: relax_case(case, _params("paper"), out,
                                                checkpoint_every=data.attrs["relax_steps"] // 3,
                                                progress=False, **opts))
    relax_case(case, _params("paper"), out, checkpoint_every=data.attrs["relax_steps"] // 3,
               resume=True, progress=False, **opts)
    assert_same_run_file(whole, out)


def test_a_killed_packing_resumes_bit_for_bit(tmp_path: Path) -> None:
    from sphcore.cavity.case import write_initial

    case = CaseSpec("random", N, seed=5)
    params = _params("delta")
    initial = tmp_path / "initial.h5"
    write_initial(case, params, initial)
    packed_case = CaseSpec("random", N, seed=5, start="packed")
    whole = tmp_path / "whole.h5"
    # a tolerance no descent reaches: it runs all its iterations, long enough to kill (a
    # packing iteration is cheap: 3000 of them at 20^2 ended within the kill's 0.25 s delay
    # on a fast machine)
    pack_case(packed_case, params, initial, whole, tolerance=1e-30, max_iterations=PACK_ITERS,
              checkpoint_every=10**9)
    out = tmp_path / "killed" / "packed.h5"
    code = PRELUDE + f"""
from sphcore.cavity.packing import pack_case
pack_case(CaseSpec("random", {N}, seed=5, start="packed"), params_from_dict({{"scheme":
          "delta", "steps": {STEPS}}}), "{initial}", "{out}", tolerance=1e-30,
          max_iterations={PACK_ITERS}, checkpoint_every={EVERY})
"""
    kill_at_random_step(code, checkpoint_path(out), PACK_ITERS)
    assert not out.exists()
    pack_case(packed_case, params, initial, out, tolerance=1e-30, max_iterations=PACK_ITERS,
              checkpoint_every=EVERY, resume=True)
    assert_same_run_file(whole, out)


class _Interrupted(Exception):
    pass


def interrupt_after_saves(saves: int, run) -> None:
    """Call ``run`` and stop it (as Ctrl-C would) right after its ``saves``-th checkpoint."""
    real = checkpoints.CheckpointFile.save
    count = {"n": 0}

    def save_then_stop(self, saved):
        real(self, saved)
        count["n"] += 1
        if count["n"] == saves:
            raise _Interrupted

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(checkpoints.CheckpointFile, "save", save_then_stop)
        with pytest.raises(_Interrupted):
            run()


# -- bad checkpoints -------------------------------------------------------------------------

SHORT = 900  # steps of the bad-case runs


def _short(scheme: str = "paper", **extra):
    return params_from_dict({"scheme": scheme, "steps": SHORT, **extra})


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("whole") / "run.h5"
    run_case(CaseSpec("random", 12, seed=1), _short(), out, snapshot_every=300,
             checkpoint_every=10**9, progress=False)
    return out


def _interrupted(out: Path, params=None) -> Path:
    """A run stopped after its first checkpoint; returns the checkpoint's path."""
    interrupt_after_saves(1, lambda: run_case(CaseSpec("random", 12, seed=1), params or _short(),
                                              out, snapshot_every=300, checkpoint_every=200,
                                              progress=False))
    assert checkpoint_path(out).exists() and not out.exists()
    return checkpoint_path(out)


def _resume(out: Path, caplog) -> str:
    with caplog.at_level(logging.INFO, logger="sphcore"):
        run_case(CaseSpec("random", 12, seed=1), _short(), out, snapshot_every=300,
                 checkpoint_every=200, resume=True, progress=False)
    return caplog.text


def _garble(path: Path) -> None:
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 4096] = os.urandom(4096)
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", [
    pytest.param(lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]),
                 id="truncated"),
    pytest.param(_garble, id="garbled"),
    pytest.param(lambda p: p.write_bytes(b""), id="empty"),
])
def test_a_damaged_checkpoint_is_ignored_and_the_run_starts_afresh(
        tmp_path: Path, uninterrupted: Path, caplog, damage) -> None:
    out = tmp_path / "run.h5"
    damage(_interrupted(out))
    text = _resume(out, caplog)
    assert "starting afresh: the checkpoint" in text and "damaged or truncated" in text
    assert "resumed from step" not in text
    assert_same_run_file(uninterrupted, out)


def _other_params(out: Path) -> None:
    _interrupted(out, _short(xsph_eps=0.5))


def _other_sources(out: Path) -> None:
    with pytest.MonkeyPatch.context() as mp:  # as if the solver's code had changed since
        mp.setattr(checkpoints, "source_hash", lambda modules=None: "0123456789abcdef")
        _interrupted(out)


def _newer_format(out: Path) -> None:
    with h5py.File(_interrupted(out), "r+") as f:
        f.attrs["format"] = "sphcore-checkpoint/2"


@pytest.mark.parametrize(("spoil", "sentence"), [
    pytest.param(_other_params, "belongs to another run: its params differs", id="params"),
    pytest.param(_other_sources, "belongs to another run: its solver_hash differs",
                 id="sources"),
    pytest.param(_newer_format, "was written by a newer sphcore (format "
                                "'sphcore-checkpoint/2'", id="newer-format"),
])
def test_a_checkpoint_of_another_run_or_format_is_not_used(
        tmp_path: Path, uninterrupted: Path, caplog, spoil, sentence) -> None:
    out = tmp_path / "run.h5"
    spoil(out)
    text = _resume(out, caplog)
    assert sentence in text and "resumed from step" not in text
    assert_same_run_file(uninterrupted, out)


def test_without_resume_a_checkpoint_is_replaced_not_used(tmp_path: Path, uninterrupted: Path,
                                                          caplog) -> None:
    out = tmp_path / "run.h5"
    _interrupted(out)
    with caplog.at_level(logging.INFO, logger="sphcore"):
        run_case(CaseSpec("random", 12, seed=1), _short(), out, snapshot_every=300,
                 checkpoint_every=200, progress=False)
    assert "starting afresh without resume" in caplog.text
    assert "resumed from step" not in caplog.text
    assert_same_run_file(uninterrupted, out)


def test_no_space_for_a_checkpoint_keeps_the_previous_one_and_the_run_goes_on(
        tmp_path: Path, uninterrupted: Path, caplog) -> None:
    out = tmp_path / "run.h5"
    real_put = checkpoints.put
    calls = {"saves": 0, "first": 0}
    real_save = checkpoints.CheckpointFile.save

    def count_saves(self, saved):
        calls["saves"] += 1
        real_save(self, saved)
        if calls["saves"] == 1:
            calls["first"] = saved.done  # the end of the first chunk past 200 steps
        if calls["saves"] == 2:  # the second save failed half way: the first must be whole
            assert saved_step(checkpoint_path(out)) == calls["first"]
            raise _Interrupted

    def full_disk(group, name, arr):
        if calls["saves"] >= 2 and name == "history":  # half of the file written, then full
            raise OSError(errno.ENOSPC, "No space left on device")
        real_put(group, name, arr)

    with pytest.MonkeyPatch.context() as mp, caplog.at_level(logging.WARNING, "sphcore"):
        mp.setattr(checkpoints, "put", full_disk)
        mp.setattr(checkpoints.CheckpointFile, "save", count_saves)
        with pytest.raises(_Interrupted):
            run_case(CaseSpec("random", 12, seed=1), _short(), out, snapshot_every=300,
                     checkpoint_every=200, progress=False)
    assert "could not write the checkpoint" in caplog.text
    assert "No space left on device" in caplog.text
    assert "the previous one stays valid and the run goes on" in caplog.text
    assert not list(tmp_path.glob(".run.checkpoint.h5.tmp-*")), "a partial write was left"
    text = _resume(out, caplog)
    assert f"resumed from step {calls['first']} of {SHORT}" in text
    assert_same_run_file(uninterrupted, out)


def test_a_run_with_a_failing_disk_still_completes(tmp_path: Path, uninterrupted: Path,
                                                   caplog) -> None:
    out = tmp_path / "run.h5"

    def full_disk(group, name, arr):
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.MonkeyPatch.context() as mp, caplog.at_level(logging.WARNING, "sphcore"):
        mp.setattr(checkpoints, "put", full_disk)
        run_case(CaseSpec("random", 12, seed=1), _short(), out, snapshot_every=300,
                 checkpoint_every=200, progress=False)
    assert caplog.text.count("could not write the checkpoint") == 1  # said once, not per save
    assert_same_run_file(uninterrupted, out)
    assert not checkpoint_path(out).exists()


def test_checkpoint_every_must_be_a_positive_integer(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="checkpoint_every must be an integer >= 1"):
        run_case(CaseSpec("random", 12, seed=1), _short(), tmp_path / "run.h5",
                 checkpoint_every=0, progress=False)


def test_a_job_log_gets_one_progress_line_per_tenth_with_rate_and_time_left(
        tmp_path: Path, caplog) -> None:
    with caplog.at_level(logging.INFO, logger="sphcore"):
        run_case(CaseSpec("random", 12, seed=1), _short(), tmp_path / "run.h5", progress=True)
    lines = [r.getMessage() for r in caplog.records if "steps (" in r.getMessage()]
    assert [int(line.split("(")[1].split("%")[0]) for line in lines] == list(range(10, 101, 10))
    assert all("steps/s, about" in line and "s left" in line for line in lines)


def test_a_terminal_gets_a_bar_with_rate_and_time_left(tmp_path: Path, capsys,
                                                        monkeypatch) -> None:
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    run_case(CaseSpec("random", 12, seed=1), _short(), tmp_path / "run.h5", progress=True)
    err = capsys.readouterr().err
    assert "random_12" in err and f"{SHORT}/{SHORT}" in err and "step/s" in err
