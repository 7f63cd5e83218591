"""Spring-restrained equilibrium timing (run by hand: ``python benchmarks/equilibrium.py``).

The seed 003 flexible-ligament knee shape: femur and tibia joined by two equivalent linkages
(10 revolutes) and four ligament springs. Counting the springs as links (seed 003 eq 2) this is
the 14-link, 5-loop linkage (N + S = 14, J = 18); the framework models the springs as force
elements, leaving 10 bodies, 1 loop and F = 4 free coordinates. Each solve starts from a
randomly perturbed, re-closed configuration. Baseline measured in the same run: one evaluation
of the loads and closure Jacobian (the unit of work of a Newton step). Target: < 5 ms per solve.
"""
from __future__ import annotations

import time

import numpy as np

import linkage as lk
from linkage import mechanisms as M


def flexible_knee() -> lk.Model:
    return M.flexible_knee_linkage().compile()


def main() -> None:
    model = flexible_knee()
    rng = np.random.default_rng(11)
    starts = [lk.close_loops(model, model.integrate(model.design_q, 0.02 * rng.standard_normal(model.nv))).q
              for _ in range(10)]
    q = starts[0]
    n = 200
    t0 = time.perf_counter()
    for _ in range(n):
        lk.evaluate_loads(model, q)
        lk.constraint_jacobian(model, q)
    t_unit = (time.perf_counter() - t0) / n
    times, iters, statuses = [], [], []
    for q0 in starts:
        t0 = time.perf_counter()
        res = lk.equilibrium(model, q0)
        times.append(time.perf_counter() - t0)
        iters.append(res.iterations)
        statuses.append(res.status.value)
    t = float(np.median(times))
    print(f"flexible knee: {len(model.linkage.bodies)} bodies + 4 springs, nv = {model.nv}, "
          f"{lk.mobility(model).mobility} free coordinates")
    print(f"baseline: loads + closure Jacobian {1e6 * t_unit:8.1f} us")
    print(f"equilibrium from a perturbed start: median {1e3 * t:7.2f} ms (min {1e3 * min(times):.2f}, "
          f"max {1e3 * max(times):.2f}), {t / t_unit:6.1f} x baseline, Newton iterations {iters}, "
          f"status {set(statuses)}; target 5 ms -> {'met' if t < 5e-3 else 'NOT met'}")


if __name__ == "__main__":
    main()
