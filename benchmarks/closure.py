"""Closure timings (run by hand: ``python benchmarks/closure.py``).

Prints the time per closure solve and per sweep step for the planar four-bar and for the
14-link, 5-loop spatial linkage of the seed 003 knee topology (the 1-DOF sweep uses its
13-link, 4-loop variant with one ligament slack, the configuration the thesis sweeps), next to
baselines measured in the same run: the closed-form four-bar position and one dense 22x22
least-squares solve (the size of the knee's Newton system). Targets on a 2-core machine:
14-link closure from a neighbouring configuration < 0.5 ms; 100-step sweep < 50 ms.

Every call here is the plain one, on the default backend and without ``data=`` (a new workspace
each call, as a user's first loop would be written). The compiled backends' own targets
(issue 11), each against the Python backend and with a workspace kept, are timed by
``benchmarks/compiled.py``.
"""
from __future__ import annotations

import numpy as np

import linkage as lk
from linkage import mechanisms as M
from timing import best_of

#: Batches per timing (the best batch's mean is reported).
REPEATS = 7


def main() -> None:
    rng = np.random.default_rng(7)
    A = rng.standard_normal((22, 22))
    b = rng.standard_normal(22)
    t_lstsq = best_of(lambda: np.linalg.lstsq(A, b, rcond=None), REPEATS, number=500)
    t_closed = best_of(lambda: M.four_bar_positions(0.15, 0.45, 0.35, 0.5, 0.9), REPEATS, number=500)
    print(f"baseline: closed-form four-bar position {1e6 * t_closed:8.1f} us; "
          f"22x22 numpy lstsq {1e6 * t_lstsq:8.1f} us")

    fb = M.four_bar().compile()
    q_fb = lk.close_loops(fb, inputs={"A": 0.6}).q
    t_fb = best_of(lambda: lk.close_loops(fb, q_fb, {"A": 0.61}), REPEATS, number=50)
    t_fb_sweep = best_of(lambda: lk.sweep(fb, "A", np.linspace(0.6, 0.6 + 2 * np.pi, 101), q_fb), REPEATS, number=3)
    print(f"four-bar: closure from a neighbour {1e6 * t_fb:8.1f} us ({t_fb / t_closed:6.1f} x closed form); "
          f"100-step sweep {1e3 * t_fb_sweep:6.2f} ms ({1e6 * t_fb_sweep / 100:6.1f} us/step)")

    knee = M.knee_topology_linkage()
    model = knee.compile()
    topo = lk.topology(model)
    q_near = model.integrate(model.design_q, 1e-3 * rng.standard_normal(model.nv))
    res = lk.close_loops(model, q_near)
    t_knee = best_of(lambda: lk.close_loops(model, q_near), REPEATS, number=50)
    print(f"knee topology ({topo.links} links, {topo.loops} loops, nv = {model.nv}): closure from a "
          f"neighbour {1e6 * t_knee:8.1f} us, {res.iterations} iterations "
          f"({t_knee / t_lstsq:5.1f} x one lstsq); target 500 us -> {'met' if t_knee < 5e-4 else 'NOT met'}")

    slack_b = lk.LinkageBuilder.from_linkage(knee)
    slack_b.remove_body("ACL")
    slack = slack_b.build().compile()
    th0 = lk.joint_values(slack, slack.design_q)["med_R1"][0]
    values = th0 + np.radians(np.linspace(0.0, 20.0, 101))
    sw = lk.sweep(slack, "med_R1", values)
    t_sweep = best_of(lambda: lk.sweep(slack, "med_R1", values), REPEATS, number=3)
    print(f"knee topology, one ligament slack ({lk.topology(slack).links} links, {lk.topology(slack).loops} loops): "
          f"100-step sweep {1e3 * t_sweep:6.2f} ms ({1e6 * t_sweep / 100:6.1f} us/step, "
          f"{sw.iterations.sum()} Newton iterations, status {sw.status.value}); target 50 ms -> "
          f"{'met' if t_sweep < 0.05 else 'NOT met'}")


if __name__ == "__main__":
    main()
