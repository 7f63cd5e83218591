"""Dynamics timings and agreement (run by hand: ``python benchmarks/dynamics.py [--t-end T]``).

Side by side, in one run, newmark and the ede / mde formulations with explicit Euler and RK4 on
(a) a planar four-bar of slender rods (1 kg/m) falling under gravity, and
(b) the shape of seed 000's 2D knee: a tibia on a planar joint (3 freedoms) touching a fixed
    femoral profile (curve-on-curve contact: 2 DOF left), restrained by four tension-only
    ligaments (QuadraticLaw), under gravity, starting with an angular velocity of 2 rad/s.
    Profiles: knee_parameters.md section 1.1 (seed 004 Schutte eqs 6-7; femoral y distal, so the
    femoral frame is turned 180 deg about x); ligament points, slack lengths and K: the
    recommended 2D set of section 1.4 (derived from seed 004, not Moeinzadeh's own numbers);
    tibia 3.5 kg, 0.05 kg m^2 (ASSUMED: round values for a lower leg without foot).
Both 0.3 s at dt = 1e-4 s (3000 steps). Printed per run: wall time, its ratio to the fastest,
time per step, the issue-4 target (each fixed-step 3000-step run under 0.3 s), the largest
closure residual, and the percentage differences of peak values from the mde + RK4 reference
(the layout of seed 000 Table 3.1).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import linkage as lk
from linkage import mechanisms as M
from linkage.surfaces import PolynomialCurve

TARGET_S = 0.3
RUNS = (("newmark", "-"), ("ede", "euler"), ("ede", "rk4"), ("mde", "euler"), ("mde", "rk4"))
REFERENCE = ("mde", "rk4")

# knee_parameters.md 1.1: femur y = f(x) (femoral frame, y distal), tibia v = g(u) (tibial frame
# at the tibial centre of mass, v proximal) [m]
FEMUR = (0.02778, -0.17135, -4.7673, -187.1483, -5944.2399)
TIBIA = (0.14765, -0.03156, 0.74282)
TIBIA_COM_G = (-0.0299, -0.1773, 0.0)          # section 1.3: full extension, contact at x_c = -0.022
# section 1.4: name, femur (x, y) [femoral frame], tibia (u, v), strain at full extension, K [N/m^2]
LIGAMENTS = (("ACL", (-0.0359, 0.0052), (0.0035, 0.1477), 0.05, 1.2e8),
             ("PCL", (-0.0369, 0.0102), (-0.0250, 0.1427), -0.01, 1.2e8),
             ("MCL", (-0.0304, 0.0002), (-0.0005, 0.1027), 0.01, 2.0e7),
             ("LCL", (-0.0399, 0.0052), (-0.0250, 0.1127), 0.05, 1.1e7))


def four_bar_model() -> tuple[lk.Model, np.ndarray, np.ndarray]:
    b = lk.LinkageBuilder.from_linkage(M.four_bar(masses=True))
    b.set_gravity((0.0, -9.81, 0.0))
    model = b.build().compile()
    q0 = lk.close_loops(model).raise_if_failed().q
    return model, q0, np.zeros(model.nv)


def knee_model() -> tuple[lk.Model, np.ndarray, np.ndarray]:
    b = lk.LinkageBuilder("knee_2d_contact")
    b.add_body("femur", ground=True)
    b.add_body("tibia", mass=3.5, inertia=[0.05, 0.01, 0.05], pose=lk.Pose(np.eye(3), np.array(TIBIA_COM_G)))
    b.add_joint("TF", "planar", "femur", "tibia", origin=TIBIA_COM_G, axis=(0, 0, 1))
    flip = lk.Pose(np.diag([1.0, -1.0, -1.0]), np.zeros(3))          # femoral y distal
    b.add_higher_pair("contact", "femur", PolynomialCurve(FEMUR), "tibia", PolynomialCurve(TIBIA),
                      frame1=flip, params1=(-0.0220,), params2=(0.0079,))
    com = np.array(TIBIA_COM_G)
    for name, (x, y), (u, v), e_ext, K in LIGAMENTS:
        pf = np.array([x, -y, 0.0])                                    # femoral y distal -> world
        pt = np.array([u, v, 0.0])
        b.add_point(f"{name}_f", "femur", pf)
        b.add_point(f"{name}_t", "tibia", pt)
        length = float(np.linalg.norm(com + pt - pf))
        b.add_element(lk.Ligament(name, f"{name}_f", f"{name}_t", lk.QuadraticLaw(K, length / (1.0 + e_ext))))
    b.set_gravity((0.0, -9.81, 0.0))
    model = b.build().compile()
    q0 = lk.close_loops(model).raise_if_failed().q
    names = lk.coordinate_names(model)
    v_try = np.zeros(model.nv)
    v_try[names.index("TF.v2")] = 2.0                                  # 2 rad/s about z
    return model, q0, v_try


def peaks(model: lk.Model, res: lk.SimulationResult) -> dict[str, float]:
    """Peak values compared between runs: |joint variables|, |element forces|, contact force."""
    out: dict[str, float] = {}
    for n, x in res.joints().items():
        x0 = x[0]
        for k in range(x.shape[1]):
            out[f"{n}[{k}] swing"] = float(np.max(np.abs(x[:, k] - x0[k])))
    forces: dict[str, float] = {}
    for t, q, v in zip(res.t, res.q, res.v):
        for e in lk.evaluate_loads(model, q, v, wrenches=False, t=float(t)).elements:
            if isinstance(e.force, float):
                forces[e.name] = max(forces.get(e.name, 0.0), abs(e.force))
    out.update({f"{n} force": f for n, f in forces.items()})
    for n, c in res.contact_forces.items():
        out[f"{n} force"] = float(np.max(np.abs(c)))
    return out


def bench(title: str, build, t_end: float, dt: float) -> None:
    model, q0, v0 = build()
    print(f"\n== {title}: nq = {model.nq}, nv = {model.nv}, {model.n_constraints} constraint rows, "
          f"{t_end:g} s at dt = {dt:g} s ({int(round(t_end / dt))} steps)")
    results = {}
    every = max(1, int(round(t_end / dt / 300)))
    for method, integ in RUNS:
        opts = lk.SimulationOptions(method=method, integrator="rk4" if integ == "-" else integ,
                                    output_every=every)
        t0 = time.perf_counter()
        res = lk.simulate(model, q0, v0, t_end, dt, opts)
        wall = time.perf_counter() - t0
        results[(method, integ)] = (res, wall, peaks(model, res))
    fastest = min(w for _, w, _ in results.values())
    ref = results[REFERENCE][2]
    keys = list(ref)
    print(f"{'method':8s} {'integr.':7s} {'wall [s]':>9s} {'x fastest':>9s} {'ms/step':>8s} "
          f"{'target':>7s} {'evals':>6s} {'max |Phi|':>9s} {'status':>10s}  "
          + "  ".join(f"{k[:16]:>16s}" for k in keys))
    for (method, integ), (res, wall, pk) in results.items():
        diffs = []
        for k in keys:
            r = ref[k]
            diffs.append("ref" if (method, integ) == REFERENCE else
                         (f"{100.0 * (pk.get(k, 0.0) - r) / r:+.3f} %" if r > 1e-12 else f"{pk.get(k, 0.0):.1e}"))
        ok = "met" if wall < TARGET_S else "MISSED"
        print(f"{method:8s} {integ:7s} {wall:9.3f} {wall / fastest:9.2f} {1e3 * wall / max(res.steps, 1):8.3f} "
              f"{ok:>7s} {res.function_evaluations:6d} {res.max_closure_residual:9.1e} {res.status.value:>10s}  "
              + "  ".join(f"{d:>16s}" for d in diffs))
    print(f"reference peaks ({REFERENCE[0]} + {REFERENCE[1]}): "
          + ", ".join(f"{k} = {v:.5g}" for k, v in ref.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-end", type=float, default=0.3)
    ap.add_argument("--dt", type=float, default=1e-4)
    args = ap.parse_args()
    print(f"target: each fixed-step run of {int(round(args.t_end / args.dt))} steps under {TARGET_S} s "
          "(issue 4); wall times include the per-output-sample bookkeeping of simulate")
    bench("(a) planar four-bar, rods 1 kg/m, gravity", four_bar_model, args.t_end, args.dt)
    bench("(b) 2D knee: tibia on a planar joint, femoral/tibial profiles in contact, 4 ligaments",
          knee_model, args.t_end, args.dt)


if __name__ == "__main__":
    main()
