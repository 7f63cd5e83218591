"""The 3D knee on this machine (run by hand: ``python benchmarks/knee3d.py [--dt S] [--samples N]``).

1. One 0.2 s run per method (100 N anterior rectangular pulse of 0.1 s from rest, seed 004
   ligaments): wall time, its ratio to the fastest run of the same invocation and to the
   issue-15 target (0.5 s per run with the compiled backend), peaks.
2. The sensitivity study's throughput: samples per second on 1 and 2 workers (process pool) for
   the same small study (2 parameters, n = N base samples; pulse runs only), and the 2-worker
   speed-up measured in the same invocation.

Timings taken while other jobs share the machine are noisy: compare the ratios, not the seconds."""
from __future__ import annotations

import argparse
import time

from knee_models import knee_3d as k3
from knee_models import knee_3d_sensitivity as ks

TARGET_S = 0.5


def method_runs(dt: float, backend: str) -> list[tuple[str, str, float, float, int, float, float, str, str]]:
    """(method, integrator, wall [s], build [s], evaluations, lateral peak [N], ACL peak [N], status,
    backend that ran) per method run; a compiled run is repeated once its functions are built, so
    that its wall time is the cached one."""
    pulse = k3.Pulse("anterior", 100.0, 0.1)
    out = []
    for method, integ in k3.METHOD_RUNS:
        kw = dict(pulse=pulse, method=method, integrator="rk4" if integ == "-" else integ, dt_s=dt, t_end_s=0.2,
                  backend=backend)
        r = k3.pulse_response_3d(**kw)   # type: ignore[arg-type]
        build = r.build_time_s
        if build > 0.0:
            r = k3.pulse_response_3d(**kw)   # type: ignore[arg-type]
        out.append((method, integ, r.wall_time_s, build, r.function_evaluations, r.peak_contact_force_N["lateral"],
                    r.peak_ligament_force_N["ACL"], r.status_value, r.backend))
    return out


def throughput(samples: int, workers: int) -> tuple[float, int]:
    spec = ks.StudySpec(parameters=(ks.Parameter("ACL", "stiffness_factor", 0.7, 1.3),
                                    ks.Parameter("ACL", "femoral_x_mm", -3.0, 3.0)),
                        n_base=samples, pulse_duration_s=0.02, t_end_s=0.04, dt_s=1e-3, drawer_flexion_deg=None)
    t0 = time.perf_counter()
    res = ks.sensitivity_study(spec, executor="serial" if workers == 1 else "process", workers=workers, bootstrap=0)
    return res.runs / (time.perf_counter() - t0), res.runs


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--samples", type=int, default=4)
    args = ap.parse_args()
    py = method_runs(args.dt, "python")
    co = method_runs(args.dt, "compiled")
    print(f"0.2 s run, 100 N / 0.1 s anterior pulse, dt = {args.dt:g} s ({int(round(0.2 / args.dt))} steps); "
          f"target {TARGET_S} s per run with the compiled backend")
    print(f"{'method':8s} {'integ':19s} {'python [s]':>10s} {'compiled [s]':>12s} {'py/comp':>7s} {'build [s]':>9s} "
          f"{'evals':>6s} {'lat max [N]':>11s} {'ACL max [N]':>11s} {'d peaks':>8s} status")
    for p, c in zip(py, co):
        method, integ, wall_p, _, _, lat_p, acl_p, st_p, _ = p
        _, _, wall_c, build, evals, lat, acl, st_c, ran = c
        dpeak = max(abs(lat - lat_p) / max(abs(lat_p), 1e-12), abs(acl - acl_p) / max(abs(acl_p), 1e-12))
        print(f"{method:8s} {integ:19s} {wall_p:10.2f} {wall_c:12.3f} {wall_p / wall_c:7.1f} {build:9.2f} {evals:6d} "
              f"{lat:11.1f} {acl:11.1f} {dpeak:8.1e} {st_p}/{st_c} ({ran}) "
              f"{'met' if wall_c <= TARGET_S else 'MISSED'}")
    print()
    one, n = throughput(args.samples, 1)
    two, _ = throughput(args.samples, 2)
    print(f"sensitivity study, {n} runs: {one:.2f} samples/s on 1 worker, {two:.2f} on 2 (process pool); "
          f"speed-up {two / one:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
