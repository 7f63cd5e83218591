"""Compiled model functions against the Python backend, measured in the same run (run by hand:
``python benchmarks/compiled.py [--quick] [--keep-cache]``).

Issue 11 targets, each printed beside the Python backend's time and the ratio:

* 2D knee (knee_models.engin_2d, Engin-Moeinzadeh 1983 set-up), 100 N rectangular pulse of 0.15 s,
  run 0.15 s at dt = 1e-4 s (1500 steps, the joint opens and closes once), every method:
  the simulate call <= 0.1 s and >= 20x the Python backend;
* planar four-bar sweep (361 positions over a full crank turn) <= 30 us per step;
* 14-link, 5-loop knee topology: closure from a neighbouring configuration <= 50 us;
* 14-link spring equilibrium (the flexible-ligament knee shape of benchmarks/equilibrium.py) <= 1 ms;
* the "auto" column: the default backend, timed once the analysis has spent its virtual-machine
  time (linkage.compiled_fns.backend.auto_c_after_s, 2 s) and runs as generated C;
* timed too: the IMP knee's flexible model (equilibrium of knee_models.imp_knee.flexible_linkage)
  and the three-body kick (knee_models.patella_2d, quadriceps pulse, two unilateral contacts).

Each compiled timing is taken on the SX virtual machine ("compiled") and on generated C
("compiled-c"); the first call of each builds the functions: its build time (SX tracing and
function building, and C code generation and compilation) is printed apart, and the timed calls
exclude it. Unless ``--keep-cache``, the C libraries go to a fresh temporary folder, so that the
compile time is measured. Timings on a shared machine are noisy: rely on the ratios.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import linkage as lk  # noqa: E402
from linkage import mechanisms as M  # noqa: E402
from timing import best_of  # noqa: E402

BACKENDS = ("python", "compiled", "compiled-c", "auto")
#: what each backend's column is called in the target verdicts
VERDICT_NAMES = (("compiled", "vm"), ("compiled-c", "c"), ("auto", "auto"))


def warm_auto(run: Callable[[], Any], limit_s: float = 60.0) -> tuple[int, float]:
    """Run ``run`` (an analysis on backend "auto") until "auto" runs it as generated C, i.e. until
    that analysis of its model has spent linkage.compiled_fns.backend.auto_c_after_s() seconds on
    the virtual machine (the runs of the "compiled" column count too); returns (runs, seconds)."""
    t0 = time.perf_counter()
    runs = 0
    while time.perf_counter() - t0 < limit_s:
        runs += 1
        if run().backend == "compiled-c":
            break
    return runs, time.perf_counter() - t0


HEADER = (f"{'':34s} {'python':>10s} {'compiled':>10s} {'compiled-c':>10s} {'auto':>10s}     | "
          f"vm/py     c/py  auto/py")


def row(label: str, times: dict[str, float], builds: dict[str, float], unit: str, scale: float,
        target: float | None, min_ratio: float | None = None) -> None:
    py = times.get("python", np.nan)
    cells = []
    for be in BACKENDS:
        t = times.get(be)
        cells.append(f"{t * scale:10.2f}" if t is not None else f"{'-':>10s}")
    ratios = [f"{py / times[be]:7.1f}x" if be in times and "python" in times else "       -" for be in BACKENDS[1:]]
    tgt = "" if target is None else (f"  target {target * scale:g} {unit}: "
                                     + ", ".join(f"{name} {'met' if times.get(be, np.inf) <= target else 'MISSED'}"
                                                 for be, name in VERDICT_NAMES))
    if min_ratio is not None and "python" in times:
        tgt += f"; >= {min_ratio:g}x: " + ", ".join(
            f"{name} {'met' if py / times.get(be, np.inf) >= min_ratio else 'MISSED'}"
            for be, name in VERDICT_NAMES)
    print(f"{label:34s} {' '.join(cells)} {unit:3s} | {' '.join(ratios)} | build vm {builds.get('compiled', 0.0):6.2f} s, "
          f"c {builds.get('compiled-c', 0.0):6.2f} s{tgt}")


def knee_pulse(quick: bool) -> None:
    from knee_models import engin_2d as E
    from knee_models.pulse_2d import pulse_waveform
    wave = pulse_waveform("rectangular", 100.0, 0.15)
    load = lk.TimeForce("pulse", "tibia_com", wave, (1.0, 0.0, 0.0), frame="body")
    knee = E.build_knee(extra_elements=(load,))
    cases = [("newmark", "rk4"), ("ede", "euler"), ("ede", "semi_implicit_euler"), ("ede", "rk4"),
             ("mde", "euler"), ("mde", "semi_implicit_euler"), ("mde", "rk4")]
    print(f"2D knee, 100 N / 0.15 s pulse, run 0.15 s, dt 1e-4 (1500 steps): wall time of the simulate call "
          f"[s]; target <= 0.1 s and >= 20x")
    print(HEADER)
    for method, integrator in cases:
        opts = E.simulation_options(method, integrator)
        times: dict[str, float] = {}
        builds: dict[str, float] = {}
        events: dict[str, str] = {}
        for be in BACKENDS:
            if quick and be == "python" and (method, integrator) != ("ede", "rk4"):
                continue
            if be == "auto":
                warm_auto(lambda: lk.simulate(knee.model, knee.q0, None, 0.15, 1e-4, opts, backend="auto"))
            res = lk.simulate(knee.model, knee.q0, None, 0.15, 1e-4, opts, backend=be)
            builds[be] = res.build_time_s
            if res.build_time_s > 0.0:                      # time a second, built run
                res = lk.simulate(knee.model, knee.q0, None, 0.15, 1e-4, opts, backend=be)
            times[be] = res.wall_time_s
            events[be] = f"{len(res.events)} events, {res.status.value}"
        row(f"{method} {integrator}", times, builds, "s", 1.0, 0.1, min_ratio=20.0)
        print(f"{'':34s} ({'; '.join(f'{k}: {v}' for k, v in events.items())})")


def four_bar_sweep() -> None:
    fb = M.four_bar().compile()
    q0 = lk.close_loops(fb, inputs={"A": 0.6}, backend="python").q
    values = np.linspace(0.6, 0.6 + 2 * np.pi, 361)
    times, builds = {}, {}
    for be in BACKENDS:
        data = fb.create_data()
        if be == "auto":
            warm_auto(lambda: lk.sweep(fb, "A", values, q0, data=data, backend="auto"))
        builds[be] = lk.sweep(fb, "A", values, q0, data=data, backend=be).build_time_s
        times[be] = best_of(lambda: lk.sweep(fb, "A", values, q0, data=data, backend=be), repeats=3, number=1) / 360
    row("four-bar sweep, per step", times, builds, "us", 1e6, 30e-6)


def knee_closure() -> None:
    knee = M.knee_topology_linkage().compile()
    rng = np.random.default_rng(7)
    q_near = knee.integrate(knee.design_q, 1e-3 * rng.standard_normal(knee.nv))
    times, builds = {}, {}
    for be in BACKENDS:
        data = knee.create_data()
        if be == "auto":
            warm_auto(lambda: lk.close_loops(knee, q_near, data=data, backend="auto"))
        builds[be] = lk.close_loops(knee, q_near, data=data, backend=be).build_time_s
        times[be] = best_of(lambda: lk.close_loops(knee, q_near, data=data, backend=be), number=50)
    row("14-link closure from a neighbour", times, builds, "us", 1e6, 50e-6)


def knee_equilibrium() -> None:
    from equilibrium import flexible_knee
    model = flexible_knee()
    rng = np.random.default_rng(11)
    starts = [lk.close_loops(model, model.integrate(model.design_q, 0.02 * rng.standard_normal(model.nv)),
                             backend="python").q for _ in range(5)]
    times, builds = {}, {}
    for be in BACKENDS:
        data = model.create_data()
        if be == "auto":
            warm_auto(lambda: lk.equilibrium(model, starts[0], data=data, backend="auto"))
        builds[be] = lk.equilibrium(model, starts[0], data=data, backend=be).build_time_s
        times[be] = best_of(lambda: [lk.equilibrium(model, s, data=data, backend=be) for s in starts],
                            repeats=3, number=1) / len(starts)
    row("14-link spring equilibrium", times, builds, "ms", 1e3, 1e-3)


def imp_flexible() -> None:
    from knee_models import imp_knee
    model = lk.compile_linkage(imp_knee.flexible_linkage(imp_knee.read_knee_deck()))
    q0 = np.array(model.design_q)
    times, builds = {}, {}
    for be in BACKENDS:
        data = model.create_data()
        if be == "auto":
            warm_auto(lambda: lk.equilibrium(model, q0, data=data, backend="auto"))
        res = lk.equilibrium(model, q0, data=data, backend=be)
        builds[be] = res.build_time_s
        times[be] = best_of(lambda: lk.equilibrium(model, q0, data=data, backend=be), repeats=2, number=1)
    row("IMP knee flexible equilibrium", times, builds, "ms", 1e3, None)


def three_body_kick() -> None:
    from knee_models import patella_2d as P
    times, builds = {}, {}
    for be in BACKENDS:
        if be == "auto":
            warm_auto(lambda: P.kick(backend="auto").simulation)
        res = P.kick(backend=be).simulation
        assert res is not None
        builds[be] = res.build_time_s
        if res.build_time_s > 0.0:
            res = P.kick(backend=be).simulation
            assert res is not None
        times[be] = res.wall_time_s
    row(f"three-body kick, mde rk4 ({int(round(P.KICK_DURATION_S / 1e-4))} steps)", times, builds, "s", 1.0, None)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="time the Python backend only on ede rk4 of the knee pulse")
    ap.add_argument("--keep-cache", action="store_true", help="use the user's C library cache (default: a fresh one)")
    args = ap.parse_args()
    if not args.keep_cache:
        os.environ["ARTHROLAB_CACHE_DIR"] = tempfile.mkdtemp(prefix="arthrolab-bench-cache-")
    from linkage.compiled_fns.backend import auto_c_after_s
    from linkage.compiled_fns.codegen import find_compiler
    print(f"C compiler: {find_compiler() or 'none (compiled-c runs on the VM)'}; cache "
          f"{os.environ.get('ARTHROLAB_CACHE_DIR', '(user cache)')}; load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} CPUs")
    print(f"auto: the SX virtual machine until an analysis of a model has spent {auto_c_after_s():g} s on it in "
          f"this process, then generated C; its column is timed after that (the runs to get there are not timed)")
    print(HEADER)
    four_bar_sweep()
    knee_closure()
    knee_equilibrium()
    imp_flexible()
    three_body_kick()
    print()
    knee_pulse(args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
