"""Seed 000 Table 3.1 on this machine (run by hand: ``python benchmarks/knee2d.py [--dt S]``).

First the issue-7 target case: the 2D knee of knee_models.engin_2d (engin_moeinzadeh_1983 set-up),
100 N rectangular pulse of 0.15 s from 55 deg, run 0.15 s (the joint opens and closes once), every
method; wall time, its ratio to the fastest run of the same invocation and to the 0.3 s target.
Then Table 3.1: 100 N rectangular pulse of 0.05 s, run 0.08 s (the joint stays closed), solved
by MDE/EDE x RK4/Euler and Newmark; % deviation of the maxima from RK4 + MDE and wall times side
by side. Seed: all within 3.4 %, 1993 times 1:05 to 3:35 per run."""
from __future__ import annotations

import argparse

from knee_models import engin_2d as E

TARGET_S = 0.3


def target_runs(dt: float) -> list[tuple[str, str, float, float]]:
    """The issue-7 target case: 100 N rectangular pulse of 0.15 s, run 0.15 s (the joint opens
    and closes again once), every method; (method, integrator, wall time [s], peak contact [N])."""
    out = []
    for method, integ in (("newmark", "-"), ("ede", "euler"), ("ede", "semi_implicit_euler"), ("ede", "rk4"),
                          ("mde", "euler"), ("mde", "semi_implicit_euler"), ("mde", "rk4")):
        r = E.pulse_response(amplitude_N=100.0, duration_s=0.15, method=method,
                             integrator="rk4" if integ == "-" else integ, dt_s=dt)
        out.append((method, integ, r.wall_time_s, r.peak_contact_force_N))
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1e-4)
    args = ap.parse_args()
    rows = target_runs(args.dt)
    fastest = min(r[2] for r in rows)
    print(f"Target case: 100 N / 0.15 s rectangular pulse, run 0.15 s, dt = {args.dt:g} s "
          f"({int(round(0.15 / args.dt))} steps); target {TARGET_S} s per run")
    print(f"{'method':8s} {'integ':19s} {'wall [s]':>8s} {'/fastest':>8s} {'/target':>8s} {'N max [N]':>10s}")
    for method, integ, wall, peak in rows:
        print(f"{method:8s} {integ:19s} {wall:8.2f} {wall / fastest:8.2f} {wall / TARGET_S:8.2f} {peak:10.1f}"
              f"  {'met' if wall < TARGET_S else 'MISSED'}")
    print()
    mc = E.method_comparison(dt_s=args.dt)
    print(f"Table 3.1, {mc.shape} {mc.amplitude_N:g} N / {mc.duration_s:g} s, run {mc.t_end_s:g} s, dt = {mc.dt_s:g} s")
    print(f"{'method':8s} {'integ':19s} {'N max [N]':>10s} {'ACL max [N]':>11s} {'ext [deg]':>9s} {'dN %':>8s} "
          f"{'dACL %':>8s} {'dExt %':>8s} {'wall [s]':>8s} {'target':>7s} {'seed %':>16s} status")
    for r in mc.rows:
        seed = E.TABLE_3_1_SEED.get((r.method, r.integrator))
        seed_s = "-" if seed is None else f"{seed[0]}/{seed[1]}/{seed[2]} ({seed[3]})"
        print(f"{r.method:8s} {r.integrator:19s} {r.peak_contact_force_N:10.2f} {r.peak_acl_force_N:11.2f} "
              f"{r.max_extension_deg:9.3f} {r.contact_dev_pct:+8.3f} {r.acl_dev_pct:+8.3f} {r.extension_dev_pct:+8.3f} "
              f"{r.wall_time_s:8.2f} {'met' if r.wall_time_s < TARGET_S else 'MISSED':>7s} {seed_s:>16s} {r.status.value}")
    return 0 if mc.status.value == "converged" else 1


if __name__ == "__main__":
    raise SystemExit(main())
