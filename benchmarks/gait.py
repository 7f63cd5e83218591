"""Time per frame and per stance of the real gait pipeline (case III, default trial) for each
criterion and QP backend, warm-started, with scipy SLSQP (cubic criterion) as the baseline.

Run: PYTHONPATH=. python benchmarks/gait.py
"""
from __future__ import annotations

import time

import numpy as np
import qpsolvers
from scipy.optimize import minimize

from lowerlimb.distribution import distribute_over_frames
from lowerlimb.gait import load_default_trial
from lowerlimb.inverse_dynamics import limb_motion, spatial_inverse_dynamics
from lowerlimb.loads import build_frame_problems
from lowerlimb.model import build_limb_model


def _slsqp(problems):
    t0 = time.perf_counter()
    x = None
    for p in problems:
        A = p.pcsa_m2
        cons = [{"type": "eq", "fun": (lambda f, p=p: p.A_eq @ f - p.b_eq), "jac": (lambda f, p=p: p.A_eq)}]
        x0 = np.full(p.n_muscles, 10.0) if x is None else x
        r = minimize(lambda f: np.sum((f / A / 1e6) ** 3), x0,
                     jac=lambda f: 3 * (f / A / 1e6) ** 2 / (A * 1e6), method="SLSQP",
                     bounds=list(zip(p.lower_N, p.upper_N)), constraints=cons,
                     options={"maxiter": 500, "ftol": 1e-12})
        x = r.x
    return time.perf_counter() - t0


def main() -> None:
    model = build_limb_model("hinge")
    loads = spatial_inverse_dynamics(model, limb_motion(load_default_trial()))
    problems = [fp.problem for fp in build_frame_problems(model, loads, "III")]
    n = len(problems)
    base = _slsqp(problems)
    print(f"{n} frames (case III); baseline scipy SLSQP cubic: {base:.3f} s/stance, "
          f"{1e3 * base / n:.2f} ms/frame")
    print(f"{'criterion':28s} {'solver':8s} {'ms/frame':>9s} {'s/stance':>9s} {'vs SLSQP':>9s} status")
    for crit in ("cubic_stress", "sum_stress_squared", "sum_force", "minmax_stress"):
        for solver in [s for s in ("osqp", "daqp", "proxqp") if s in qpsolvers.available_solvers]:
            distribute_over_frames(problems[:2], crit, solver)          # warm-up
            t0 = time.perf_counter()
            seq = distribute_over_frames(problems, crit, solver, warm_start=True)
            dt = time.perf_counter() - t0
            print(f"{crit:28s} {seq.results[0].solver:8s} {1e3 * dt / n:9.2f} {dt:9.3f} "
                  f"{base / dt:9.1f}x {seq.status.value}")
            if crit in ("sum_force", "minmax_stress"):
                break                                                    # LP: HiGHS only


if __name__ == "__main__":
    main()
