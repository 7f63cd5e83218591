"""Seed 000 Table 3.1 on this machine (run by hand: ``python benchmarks/knee2d.py [--dt S] [--setup NAME]``).

First the issue-7 target case: the 2D knee (default set-up, knee_models.pulse_2d), 100 N
rectangular pulse of 0.15 s from 55 deg, run 0.15 s, every method; wall time, its ratio to the
fastest run of the same invocation and to the 0.3 s target. Then Table 3.1: 100 N rectangular
pulse of 0.05 s, each run taken past its turning point (0.4 s), solved by MDE/EDE x explicit Euler /
semi-implicit Euler / RK4 and Newmark; % deviation of the peaks (contact, ACL) and of the extension
at the turning point from RK4 + MDE, and wall times, beside the seed's row. Seed: all within 3.4 %,
1993 times 1:05 to 3:35 per run."""
from __future__ import annotations

import argparse
import math

from knee_models import engin_2d as E
from knee_models import pulse_2d as P

TARGET_S = 0.3


def target_runs(setup: E.LigamentSetup, dt: float) -> list[tuple[str, str, float, float]]:
    """The issue-7 target case for every method: (method, integrator, wall time [s], peak contact [N])."""
    out = []
    knee = E.build_knee(setup)
    for method, integ in (("newmark", "-"), ("ede", "euler"), ("ede", "semi_implicit_euler"), ("ede", "rk4"),
                          ("mde", "euler"), ("mde", "semi_implicit_euler"), ("mde", "rk4")):
        r = P.pulse_response(setup, amplitude_N=100.0, duration_s=0.15, method=method,
                             integrator="rk4" if integ == "-" else integ, dt_s=dt, knee=knee)
        out.append((method, integ, r.wall_time_s, r.peak_contact_force_N))
    return out


def _f(x: float, fmt: str) -> str:
    return format(x, fmt) if math.isfinite(x) else "nan".rjust(len(format(0.0, fmt)))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1e-4)
    ap.add_argument("--setup", choices=sorted(E.SETUPS), default=E.DEFAULT_SETUP.name)
    args = ap.parse_args()
    setup = E.get_setup(args.setup)
    rows = target_runs(setup, args.dt)
    fastest = min(r[2] for r in rows)
    print(f"Target case ({setup.name}): 100 N / 0.15 s rectangular pulse, run 0.15 s, dt = {args.dt:g} s "
          f"({int(round(0.15 / args.dt))} steps); target {TARGET_S} s per run")
    print(f"{'method':8s} {'integ':19s} {'wall [s]':>8s} {'/fastest':>8s} {'/target':>8s} {'N max [N]':>10s}")
    for method, integ, wall, peak in rows:
        print(f"{method:8s} {integ:19s} {wall:8.2f} {wall / fastest:8.2f} {wall / TARGET_S:8.2f} {peak:10.1f}"
              f"  {'met' if wall < TARGET_S else 'MISSED'}")
    print()
    mc = P.method_comparison(setup, dt_s=args.dt)
    print(f"Table 3.1 ({setup.name}), {mc.shape} {mc.amplitude_N:g} N / {mc.duration_s:g} s, run {mc.t_end_s:g} s, "
          f"dt = {mc.dt_s:g} s")
    print(f"{'method':8s} {'integ':19s} {'N max [N]':>10s} {'ACL max [N]':>11s} {'ext [deg]':>9s} {'t_turn':>7s} "
          f"{'dN %':>8s} {'dACL %':>8s} {'dExt %':>8s} {'opens':>5s} {'wall [s]':>8s} {'seed %':>16s} status")
    for r in mc.rows:
        seed = P.TABLE_3_1_SEED.get(f"{r.method}/{r.integrator}")
        seed_s = "-" if seed is None else f"{seed[0]}/{seed[1]}/{seed[2]} ({seed[3]})"
        print(f"{r.method:8s} {r.integrator:19s} {_f(r.peak_contact_force_N, '10.2f')} {_f(r.peak_acl_force_N, '11.2f')} "
              f"{_f(r.extension_at_turning_point_deg, '9.3f')} {_f(r.turning_point_s, '7.4f')} "
              f"{_f(r.contact_dev_pct, '+8.3f')} {_f(r.acl_dev_pct, '+8.3f')} {_f(r.extension_dev_pct, '+8.3f')} "
              f"{r.joint_openings:5d} {r.wall_time_s:8.2f} {seed_s:>16s} {r.status.value} {r.message}")
    return 0 if mc.status.value == "converged" else 1


if __name__ == "__main__":
    raise SystemExit(main())
