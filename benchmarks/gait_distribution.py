"""Benchmark of lowerlimb.distribution on a synthetic 100-frame stance.

43 force unknowns (the thesis's 37 hip/knee muscles + patellar ligament, rounded up to the
size of Brand's lower-limb set), 6 moment rows (hip and knee, 3 axes each), moment arms and
moments varying slowly over 100 frames; every frame is feasible by construction.

Prints, per criterion and per QP backend: time per frame [ms] and per 100-frame stance [ms],
and the ratio against scipy SLSQP (warm-started, same problem) measured in the same run.

Run:  /work/venv/bin/python benchmarks/gait_distribution.py [--frames 100] [--repeat 3]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import qpsolvers
from scipy.optimize import minimize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from lowerlimb.distribution import (  # noqa: E402
    CRITERIA,
    MAX_MUSCLE_STRESS_PA,
    DistributionProblem,
    distribute_over_frames,
)

N_MUSCLES = 43
N_ROWS = 6
SEED = 20240607


def stance(rng: np.random.Generator, n_frames: int) -> list[DistributionProblem]:
    """Slowly varying, feasible frames: b(t) = R(t) f_true(t), f_true/A in [0, 0.35e6] Pa."""
    R0 = rng.normal(0.0, 0.03, (N_ROWS, N_MUSCLES))               # moment arms [m]
    R1 = rng.normal(0.0, 0.005, (N_ROWS, N_MUSCLES))
    A = rng.uniform(2e-4, 3e-3, N_MUSCLES)                        # PCSA [m^2]
    phase = rng.uniform(0, 2 * np.pi, N_MUSCLES)
    t = np.linspace(0.0, 1.0, n_frames)
    out = []
    for tk in t:
        R = R0 + R1 * np.sin(np.pi * tk)
        s = 0.175e6 * (1.0 + np.sin(2 * np.pi * tk + phase))     # [Pa]
        out.append(DistributionProblem(
            muscle_names=[f"m{i:02d}" for i in range(N_MUSCLES)], pcsa_m2=A, A_eq=R,
            b_eq=R @ (s * A), eq_labels=["hip_x", "hip_y", "hip_z", "knee_x", "knee_y", "knee_z"],
            fmax_N=A * MAX_MUSCLE_STRESS_PA))
    return out


def slsqp_stance(frames: list[DistributionProblem]) -> tuple[float, np.ndarray, int]:
    """General-NLP baseline: SLSQP on sum x^3, x = f/(A 1e6 Pa), warm-started frame to frame."""
    x = None
    forces = []
    fails = 0
    t0 = time.perf_counter()
    for p in frames:
        D = np.asarray(p.pcsa_m2) * MAX_MUSCLE_STRESS_PA
        Ax = np.asarray(p.A_eq) * D
        sc = np.max(np.abs(Ax), axis=1)
        Ax = Ax / sc[:, None]
        bx = np.asarray(p.b_eq) / sc
        x0 = np.full(p.n_muscles, 0.2) if x is None else x
        res = minimize(lambda v: float(np.sum(v**3)), x0, jac=lambda v: 3 * v**2, method="SLSQP",
                       bounds=[(0.0, 1.0)] * p.n_muscles,
                       constraints=[{"type": "eq", "fun": lambda v: Ax @ v - bx,
                                     "jac": lambda v: Ax}],
                       options={"ftol": 1e-12, "maxiter": 500})
        fails += int(not res.success)
        x = np.clip(res.x, 0.0, 1.0)
        forces.append(x * D)
    return time.perf_counter() - t0, np.array(forces), fails


def timed(frames, criterion, solver, warm, repeat):
    best = np.inf
    seq = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        seq = distribute_over_frames(frames, criterion, solver, warm_start=warm)
        best = min(best, time.perf_counter() - t0)
    assert seq is not None
    return best, seq


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    rng = np.random.default_rng(SEED)
    frames = stance(rng, args.frames)
    nf = len(frames)

    t_sl = np.inf
    for _ in range(args.repeat):
        t, f_sl, sl_fail = slsqp_stance(frames)
        t_sl = min(t_sl, t)
    print(f"synthetic stance: {nf} frames, {N_MUSCLES} muscles, {N_ROWS} equality rows; "
          f"best of {args.repeat}")
    print(f"baseline scipy SLSQP (cubic, warm): {1e3 * t_sl / nf:8.3f} ms/frame "
          f"{1e3 * t_sl * 100 / nf:9.1f} ms/100 frames  (failed frames: {sl_fail})")
    print()
    hdr = (f"{'criterion':28s} {'backend':8s} {'warm':5s} {'ms/frame':>9s} {'ms/100fr':>9s} "
           f"{'vs SLSQP':>9s} {'iters':>6s} {'QPs':>5s} {'ok':>4s} {'max|df| vs SLSQP [N]':>21s}")
    print(hdr)
    print("-" * len(hdr))
    backends = [s for s in ("osqp", "daqp", "proxqp") if s in qpsolvers.available_solvers]
    rows = []
    for crit in CRITERIA:
        smooth = crit in ("cubic_stress", "sum_force_squared", "sum_stress_squared",
                          "sum_relative_force_squared")
        for solver in (backends if smooth else ["osqp"]):
            for warm in ((True, False) if crit == "cubic_stress" else (True,)):
                t, seq = timed(frames, crit, solver, warm, args.repeat)
                ok = sum(r.converged for r in seq.results)
                dfs = (f"{np.max(np.abs(seq.forces_N - f_sl)):.2e}" if crit == "cubic_stress" else "")
                used = seq.results[0].solver
                rows.append((crit, used, warm, t))
                print(f"{crit:28s} {used:8s} {str(warm):5s} {1e3 * t / nf:9.3f} "
                      f"{1e3 * t * 100 / nf:9.1f} {t / t_sl:9.3f} {int(seq.iterations.sum()):6d} "
                      f"{sum(r.qp_solves for r in seq.results):5d} {ok:4d} {dfs:>21s}")
    cubic_warm = {r[1]: r[3] / nf for r in rows if r[0] == "cubic_stress" and r[2]}
    print()
    for s, tf in cubic_warm.items():
        verdict = "meets" if tf < 2e-3 else "misses"
        print(f"cubic_stress + {s} (warm): {1e3 * tf:.3f} ms/frame -> {verdict} the 2 ms/frame target")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
