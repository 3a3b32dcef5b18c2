"""What stands between the solver and the speed targets on this machine, measured.

    python benchmarks/limits.py [--n 80] [--distribution random] [--windows 6] [--repeats 5]
        [--gathers-cpu skylake] [--skins 0.10 0.15 0.25] [--skin-rounds 2]
        [--skip forms gathers skins]

Three measurements (docs/performance.md, the round "the limits, measured"), each scheme at
n^2 fluid particles after a 1000-step spin-up, one thread:

* forms: each scheme's large passes (`paper`: density, strain rate, forces; `tvf`: density,
  accelerations) as the solver compiles them (IEEE arithmetic, each formula in its written
  order, every sum in ascending j), and compiled again with Numba's fast-math flags:
  contracted multiply-adds, then reassociation too, which lets LLVM vectorise the sums. The
  forms are copies of the same Python functions compiled in this process (never cached: the
  cache does not key on fast-math flags) and timed in alternating windows on the same inputs:
  what the bit identity costs.
* gathers: the IEEE passes compiled for another CPU (NUMBA_CPU_NAME; ``skylake``, an AVX2 CPU
  for which LLVM emits vector gathers) and run on this one, in subprocesses that alternate
  with native ones, each CPU with a Numba cache of its own; with the count of gather
  instructions in the `paper` strain pass of each.
* skins: whole runs of one case per scheme at several Verlet skins, each in a fresh process
  with a Numba cache of its own (the skin is a constant compiled into the solver). The skin
  changes which candidates a row holds, never the pairs or their order, so every skin must
  give the same final state bit for bit: checked, and a run that differs is an error.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

FORMS = {"ieee": False, "contract": {"contract"}, "reassoc": {"contract", "reassoc"}}
PASSES = {"paper": ("density", "strain", "forces"), "tvf": ("density", "accelerations")}


def _compiled(fn, fastmath) -> Callable:
    """A fresh compilation of a solver pass's Python function (parallel, as the solver's)."""
    from numba import njit

    return njit(parallel=True, fastmath=fastmath)(fn.py_func)


def in_cell_order(scheme: str, state):
    """The particles in the cell order a run puts them in (and paired_speed times them in):
    a state spun up by ``simulate`` comes back in the layout's order."""
    from sphcore.schemes import get_scheme
    from sphcore.solver.loop import spatial_order

    return state.take(spatial_order(state, get_scheme(scheme).KERNEL_SUPPORT * state.h))


def pass_calls(scheme: str, state, params, fastmath) -> tuple[dict[str, Callable[[], None]],
                                                                dict[str, np.ndarray], dict]:
    """The scheme's large passes at ``state`` (in_cell_order) as argument-free calls,
    compiled with ``fastmath`` (False: the solver's IEEE form) at their first call; the
    arrays they write; and the compiled passes by name. Each call reads only what the calls
    before it wrote, so repeating one gives the same output."""
    from sphcore.schemes import get_scheme
    from sphcore.solver.neighbours import row_width

    st = get_scheme(scheme).Stepper(in_cell_order(scheme, state), params)
    s, k_ = st.state, st.k
    rho, p = s.rho.copy(), s.p.copy()  # the evaluation and passes write these, not the state's
    if scheme == "paper":
        from sphcore.schemes.paper import equations as eq

        # one solver evaluation builds the rows and the inputs of the passes (the volumes of
        # the densities before it) exactly as the state's next evaluation would
        st.rows, st.pairs, _ = eq.evaluate(k_, s.x, s.v, rho, p, s.mass, st.rows, st.pairs,
                                           st.scratch, st.a, st.av, st.de, st.eps, False)
        rows, (nbr, cnt, w, f) = st.rows, st.pairs
        width = row_width(rows)
        sc = st.scratch
        vol, pr2, tr2, dmin, vol_new = sc[0], sc[1], sc[2:5].T, sc[5], sc[6]
        for out in (rho, p, sc[1:], st.a, st.av, st.de, st.eps):  # what the passes must write
            out[...] = np.nan
        d, sr, fr = (_compiled(fn, fastmath) for fn in
                     (eq.summation_density, eq.strain_rate, eq.fluid_rates))
        calls = {
            "density": lambda: d(s.x, rows.cand, rows.ncand, rows.start, width, k_.h,
                                 k_.n_fluid, s.mass, vol, k_.c, rho, p, vol_new, dmin, nbr, cnt,
                                 w, f),
            "strain": lambda: sr(s.x, nbr, cnt, rows.start, width, f, vol_new, s.v, k_.eta, rho,
                                 p, st.eps, pr2, tr2),
            "forces": lambda: fr(k_, s.x, s.v, rho, pr2, tr2, st.eps, s.mass, nbr, cnt,
                                 rows.start, w, f, st.a, st.av, st.de),
        }
        return (calls, {"rho": rho, "eps": st.eps, "a": st.a, "av": st.av, "de": st.de},
                {"density": d, "strain": sr, "forces": fr})
    from sphcore.schemes.tvf import equations as eq

    st.rows, st.pairs, _ = eq.evaluate(k_, s.x, s.v, st.ut, s.v, rho, p, st.rows, st.pairs,
                                       st.vol, st.dmin, st.u_ghost, st.stress, st.a, st.ab, False)
    rows, (nbr, cnt, w, f) = st.rows, st.pairs
    width = row_width(rows)
    nf = k_.n_fluid
    for out in (rho[:nf], p[:nf], st.vol, st.dmin, st.a, st.ab):  # what the passes must write
        out[...] = np.nan
    d, acc = (_compiled(fn, fastmath) for fn in (eq.density_pass, eq.acceleration_pass))
    calls = {
        "density": lambda: d(s.x, rows.cand, rows.ncand, rows.start, width, k_.h, k_.n_fluid,
                             k_.mass, k_.c0, k_.rho0, st.vol, rho, p, st.dmin, nbr, cnt, w, f),
        "accelerations": lambda: acc(k_, s.x, s.v, st.u_ghost, st.vol, rho, p, st.stress, nbr,
                                     cnt, rows.start, width, f, st.a, st.ab),
    }
    return calls, {"rho": rho, "a": st.a, "ab": st.ab}, {"density": d, "accelerations": acc}


def call_seconds(call: Callable[[], None]) -> float:
    """One timed call [s]."""
    t0 = time.perf_counter()
    call()
    return time.perf_counter() - t0


def time_forms(scheme: str, n: int, distribution: str, forms: list[str], windows: int,
               repeats: int) -> dict[str, dict[str, float]]:
    """Best time of each pass in each form over alternating windows [us]."""
    import numba

    from benchmarks import paired_speed

    state, params = paired_speed.spun_up(scheme, n, distribution)
    numba.set_num_threads(1)  # after the spin-up, which runs on two threads
    calls = {form: pass_calls(scheme, state, params, FORMS[form])[0] for form in forms}
    sides = tuple((form, name) for form in forms for name in PASSES[scheme])
    for form, name in sides:  # compile, in pass order (each reads what the one before wrote)
        calls[form][name]()
    times = paired_speed.timed_windows(lambda side: call_seconds(calls[side[0]][side[1]]),
                                       sides, windows, repeats)
    return {form: {name: 1e6 * min(times[(form, name)]) for name in PASSES[scheme]}
            for form in forms}


def strain_gathers() -> int:
    """Vector gather instructions in the `paper` strain pass as compiled for this process's
    CPU (NUMBA_CPU_NAME when set), compiled on a small case."""
    from benchmarks import paired_speed

    calls, _, passes = pass_calls("paper", *paired_speed.spun_up("paper", 20, "regular"), False)
    calls["density"]()
    calls["strain"]()
    return sum(asm.count("vgather") for asm in passes["strain"].inspect_asm().values())


def _subprocess(args: list[str], env: dict[str, str]) -> dict:
    out = subprocess.run([sys.executable, "-m", "benchmarks.limits", *args],
                         env={**os.environ, **env}, capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1])
    return json.loads(out.stdout.strip().splitlines()[-1])


def time_gathers(cpu: str, n: int, distribution: str, rounds: int, repeats: int,
                 caches: Path) -> dict[str, dict]:
    """The IEEE passes of both schemes compiled natively and for ``cpu``, alternately in
    subprocesses: each CPU's best over the rounds [us], and its strain-pass gathers."""
    sides = {"native": {"NUMBA_CACHE_DIR": str(caches / "native")},
             cpu: {"NUMBA_CACHE_DIR": str(caches / cpu), "NUMBA_CPU_NAME": cpu}}
    from benchmarks import paired_speed

    best: dict[str, dict] = {}
    for order in paired_speed.window_orders(tuple(sides), rounds):
        for side in order:
            got = _subprocess(["--_passes", str(n), distribution, str(repeats)], sides[side])
            mine = best.setdefault(side, {"gathers": got.pop("gathers")})
            for key, us in got.items():
                mine[key] = min(mine.get(key, float("inf")), us)
    return best


def run_at_skin(scheme: str, n: int, distribution: str, skin: float) -> dict:
    """One whole run at Verlet skin ``skin`` [h] in this process (call before anything is
    compiled): wall time [s], candidates per particle at the end, digest of the final x, v."""
    from sphcore.schemes.paper import equations as paper_equations
    from sphcore.schemes.tvf import equations as tvf_equations

    paper_equations.SKIN = skin  # frozen into the solver when it compiles, below
    tvf_equations.SKIN = skin
    from benchmarks import throughput
    from sphcore.cavity.case import cavity_particles
    from sphcore.cavity.layouts import fluid_layout
    from sphcore.params import CaseSpec
    from sphcore.records import HISTORY_FIELDS
    from sphcore.schemes import get_scheme
    from sphcore.schemes.tvf.params import TVFParams

    params = throughput.case_params(scheme, n, 7500) if scheme == "paper" else TVFParams()
    start = cavity_particles(fluid_layout(CaseSpec(distribution, n), params.length), n, params)
    throughput.simulate(start, params, steps=2, progress=False)  # compile first
    t0 = time.perf_counter()
    end = throughput.simulate(start, params, progress=False).particles
    wall = time.perf_counter() - t0
    stepper = get_scheme(scheme).Stepper(end, params)
    digest = hashlib.sha256(end.x.tobytes() + end.v.tobytes()).hexdigest()[:16]
    stepper.advance(True, 1, np.full((1, len(HISTORY_FIELDS)), np.nan))  # rows at the end
    return {"wall": wall, "candidates": float(stepper.rows.ncand.mean()), "digest": digest}


def time_skins(schemes: list[str], n: int, distribution: str, skins: list[float], rounds: int,
               caches: Path) -> dict[str, dict[float, dict]]:
    """Whole runs per scheme and skin, alternately, each in a fresh process: the best wall
    time [s], candidates per particle and the digest, which must be the same at every skin."""
    from benchmarks import paired_speed

    out: dict[str, dict[float, dict]] = {}
    for scheme in schemes:
        got: dict[float, dict] = {}
        for order in paired_speed.window_orders(tuple(skins), rounds):
            for skin in order:
                res = _subprocess(["--_skin", scheme, str(n), distribution, str(skin)],
                                  {"NUMBA_CACHE_DIR": str(caches / f"skin{skin}")})
                prev = got.setdefault(skin, res)
                prev["wall"] = min(prev["wall"], res["wall"])
        digests = {v["digest"] for v in got.values()}
        if len(digests) != 1:
            raise SystemExit(f"{scheme}: the skins gave different final states {digests}: "
                             "the Verlet rows lost or reordered a pair")
        out[scheme] = got
    return out


def main() -> None:
    if sys.argv[1:2] == ["--_passes"]:  # a gathers subprocess: both schemes' IEEE passes
        n, distribution, repeats = int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
        res = {"gathers": strain_gathers()}
        for scheme in PASSES:
            for name, us in time_forms(scheme, n, distribution, ["ieee"], 1,
                                       repeats)["ieee"].items():
                res[f"{scheme} {name}"] = us
        print(json.dumps(res))
        return
    if sys.argv[1:2] == ["--_skin"]:
        scheme, n, distribution, skin = sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5]
        print(json.dumps(run_at_skin(scheme, n, distribution, float(skin))))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=80)
    ap.add_argument("--distribution", default="random")
    ap.add_argument("--windows", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--gathers-cpu", default="skylake")
    ap.add_argument("--gather-rounds", type=int, default=2)
    ap.add_argument("--skins", type=float, nargs="+", default=[0.10, 0.15, 0.25])
    ap.add_argument("--skin-rounds", type=int, default=2)
    ap.add_argument("--skip", nargs="*", default=[], choices=["forms", "gathers", "skins"])
    a = ap.parse_args()
    case = f"{a.n}^2 {a.distribution}, one thread"
    with tempfile.TemporaryDirectory(prefix="limits-") as tmp:
        if "forms" not in a.skip:
            print(f"The passes with and without the bit identity ({case}; best, us):")
            for scheme in PASSES:
                res = time_forms(scheme, a.n, a.distribution, list(FORMS), a.windows,
                                 a.repeats)
                for form, us in res.items():
                    cells = "  ".join(f"{k} {v:6.0f}" for k, v in us.items())
                    print(f"  {scheme:5s} {form:8s} {cells}  sum {sum(us.values()):6.0f}")
        if "gathers" not in a.skip:
            print(f"The IEEE passes compiled for {a.gathers_cpu} and run here ({case}; us):")
            res = time_gathers(a.gathers_cpu, a.n, a.distribution, a.gather_rounds,
                               a.repeats, Path(tmp))
            for side, us in res.items():
                cells = "  ".join(f"{k} {v:6.0f}" for k, v in us.items() if k != "gathers")
                print(f"  {side:8s} {cells}  (paper strain pass: {us['gathers']} gathers)")
        if "skins" not in a.skip:
            print(f"Whole runs by Verlet skin ({a.n}^2 {a.distribution}, one thread; best s):")
            for scheme, got in time_skins(list(PASSES), a.n, a.distribution, a.skins,
                                          a.skin_rounds, Path(tmp)).items():
                for skin, r in sorted(got.items()):
                    print(f"  {scheme:5s} skin {skin:.2f} h: {r['wall']:6.2f} s, "
                          f"{r['candidates']:.1f} candidates per particle, final state "
                          f"{r['digest']}")


if __name__ == "__main__":
    from sphcore.runtime import configure

    configure()
    main()
