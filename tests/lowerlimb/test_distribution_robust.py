"""Cubic criterion on the real walking frames where the SQP used to stall (MAX_ITER).

Every frame must end CONVERGED with the KKT conditions met (checked here independently of the
solver, with the inequality rows of eq 36 and case VI's moment band) or INFEASIBLE, proved by
the feasibility LP and reported with the violated rows. The optimum is checked against scipy
SLSQP on the same scaled problem.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import lsq_linear, minimize

from linkage.results import SolverStatus
from lowerlimb.distribution import (
    MAX_MUSCLE_STRESS_PA,
    DistributionProblem,
    distribute_muscle_forces,
    distribute_over_frames,
)
from lowerlimb.gait import load_default_trial
from lowerlimb.inverse_dynamics import limb_motion, spatial_inverse_dynamics
from lowerlimb.loads import build_frame_problems
from lowerlimb.model import build_limb_model


@pytest.fixture(scope="module")
def moving_contact_loads():
    model = build_limb_model("moving_contact")
    return model, spatial_inverse_dynamics(model, limb_motion(load_default_trial()))


@pytest.fixture(scope="module")
def frames(moving_contact_loads):
    model, loads = moving_contact_loads
    return {case: [fp.problem for fp in build_frame_problems(model, loads, case)]
            for case in ("II", "IV", "VI")}


def _scaled(p: DistributionProblem):
    """x = f / (A 1e6 Pa); rows divided by their largest coefficient."""
    D = p.pcsa_m2 * MAX_MUSCLE_STRESS_PA
    Ae = p.A_eq * D
    se = np.max(np.abs(Ae), axis=1)
    Gi = p.G * D
    sg = np.max(np.abs(Gi), axis=1)
    return D, Ae / se[:, None], p.b_eq / se, Gi / sg[:, None], p.h / sg


def cubic_kkt_with_inequalities(p: DistributionProblem, f: np.ndarray, tol: float = 1e-7
                                ) -> tuple[float, float]:
    """Scaled stationarity residual of min sum x^3 with multipliers fitted under their signs.

    g + Ae' y + Gi_act' lam - mu_lo + mu_hi = 0 with lam, mu >= 0 (bounded least squares);
    returns (max |stationarity| / max |g|, max primal violation).
    """
    D, Ae, be, Gi, hi = _scaled(p)
    x = f / D
    g = 3.0 * x**2
    lo = x <= p.lower_N / D + tol
    up = x >= p.upper_N / D - tol
    act = hi - Gi @ x <= tol
    n = x.size
    B = np.hstack([Ae.T, Gi[act].T, -np.eye(n)[:, lo], np.eye(n)[:, up]])
    me = Ae.shape[0]
    lb = np.concatenate([np.full(me, -np.inf), np.zeros(B.shape[1] - me)])
    mult = lsq_linear(B, -g, bounds=(lb, np.full(B.shape[1], np.inf)), method="bvls").x
    stat = float(np.max(np.abs(g + B @ mult))) / max(1.0, float(np.max(g)))
    prim = max(float(np.max(np.abs(Ae @ x - be))), float(np.max(Gi @ x - hi, initial=0.0)))
    return stat, prim


def slsqp_cubic(p: DistributionProblem) -> np.ndarray:
    D, Ae, be, Gi, hi = _scaled(p)
    cons = [{"type": "eq", "fun": lambda x: Ae @ x - be, "jac": lambda x: Ae}]
    if p.n_ineq:
        cons.append({"type": "ineq", "fun": lambda x: hi - Gi @ x, "jac": lambda x: -Gi})
    r = minimize(lambda x: float(np.sum(x**3)), np.full(p.n_muscles, 0.1), jac=lambda x: 3 * x**2,
                 method="SLSQP", bounds=list(zip(p.lower_N / D, p.upper_N / D)),
                 constraints=cons, options={"ftol": 1e-16, "maxiter": 2000})
    return r.x * D


# Frames that ended MAX_ITER before the fix (osqp, warm-started): II 26 (OSQP reached its
# iteration cap on the SQP subproblem), VI 3 (moment band of case VI plus the shear cone leave
# a feasible sliver only ~2.5e-6 wide in scaled units), VI 26.
@pytest.mark.parametrize("case,k", [("II", 26), ("VI", 3), ("VI", 26)])
def test_previously_stalling_frames_meet_kkt_and_match_slsqp(frames, case, k):
    p = frames[case][k]
    res = distribute_muscle_forces(p, "cubic_stress", "osqp")
    assert res.status is SolverStatus.CONVERGED, res.message
    f = np.asarray(res.forces_N)
    stat, prim = cubic_kkt_with_inequalities(p, f)
    assert stat < 1e-7 and prim < 1e-9
    assert res.dual_residual < 1e-8
    np.testing.assert_allclose(p.A_eq @ f, p.b_eq, atol=1e-6 * max(1.0, np.max(np.abs(p.b_eq))))
    assert np.all(p.G @ f <= p.h + 1e-6)
    assert np.all(res.stress_Pa <= MAX_MUSCLE_STRESS_PA * (1 + 1e-9))
    f_sl = slsqp_cubic(p)
    D = p.pcsa_m2 * MAX_MUSCLE_STRESS_PA
    obj, obj_sl = float(np.sum((f / D) ** 3)), float(np.sum((f_sl / D) ** 3))
    assert obj <= obj_sl * (1 + 1e-9)                      # never worse than SLSQP
    assert obj == pytest.approx(obj_sl, rel=1e-7)
    np.testing.assert_allclose(f / D, f_sl / D, atol=1e-5)


@pytest.mark.parametrize("case", ["II", "IV", "VI"])
def test_every_stance_frame_is_converged_or_proved_infeasible(frames, case):
    seq = distribute_over_frames(frames[case], "cubic_stress", "osqp", warm_start=True)
    statuses = {r.status for r in seq.results}
    assert statuses <= {SolverStatus.CONVERGED, SolverStatus.INFEASIBLE}, \
        [(k, r.status.value, r.message) for k, r in enumerate(seq.results) if not (
            r.converged or r.status is SolverStatus.INFEASIBLE)]
    for p, r in zip(frames[case], seq.results):
        if r.converged:
            assert r.dual_residual < 1e-8
            assert cubic_kkt_with_inequalities(p, np.asarray(r.forces_N))[0] < 1e-6
        else:
            assert r.violated_constraints, r.message
            assert np.max(np.abs(r.constraint_slack)) > 0.0
    if case == "VI":    # the thin-sliver frames: OSQP's subproblem fails, interior point finishes
        assert any("interior point" in r.message for r in seq.results if r.converged)

