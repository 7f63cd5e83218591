"""lowerlimb.distribution.drivers over a sequence of frames: the cubic-stress optimum of one
moment equation in closed form, and a frame that cannot be solved kept as NaN with its status
and diagnosis, never used as the next frame's start."""
from __future__ import annotations

import numpy as np
import pytest

from linkage.results import SolverStatus
from lowerlimb.distribution import DistributionOptions, DistributionProblem
from lowerlimb.distribution.drivers import distribute_muscle_forces, distribute_over_frames

ARMS_M = np.array([0.02, 0.035, 0.05])
PCSA_M2 = np.array([1e-3, 2e-3, 4e-3])


def _frame(moment_Nm: float) -> DistributionProblem:
    return DistributionProblem(muscle_names=["a", "b", "c"], pcsa_m2=PCSA_M2, A_eq=ARMS_M[None, :],
                               b_eq=[moment_Nm], eq_labels=["knee_flexion"])


@pytest.mark.parametrize("solver, rtol", [("daqp", 1e-8), ("osqp", 1e-8), ("clarabel", 1e-12)])
def test_cubic_stress_optimum_of_one_moment_equation_in_closed_form(solver, rtol):
    """min sum (f_i/A_i)^3 s.t. sum r_i f_i = M, f >= 0 (thesis eq 37 without bounds active):
    stationarity 3 f_i^2 / A_i^3 = lambda r_i gives f_i proportional to A_i^1.5 r_i^0.5.

    The SQP backends reach it to 2e-9. Clarabel's power-cone form (the default) stops 3-6e-5 away
    in the forces (the objective is flat there, so an interior point's gap tolerance fixes the
    forces only to about its square root); the Newton polish on its active set then reaches it
    to round-off."""
    res = distribute_muscle_forces(_frame(40.0), solver=solver).raise_if_failed()
    shape = PCSA_M2 ** 1.5 * np.sqrt(ARMS_M)
    expected = 40.0 * shape / float(ARMS_M @ shape)
    np.testing.assert_allclose(res.forces_N, expected, rtol=rtol)
    assert res.primal_residual < 1e-8 and res.iterations >= 1


def test_an_unsolvable_frame_is_nan_with_status_and_the_next_frame_is_solved_on_its_own():
    # the largest moment the bounds allow: every muscle at 100 N/cm^2
    capacity = float(ARMS_M @ (PCSA_M2 * 1e6))
    seq = distribute_over_frames([_frame(30.0), _frame(1.5 * capacity), _frame(35.0)])
    assert seq.failed_frames == (1,) and seq.status is SolverStatus.INFEASIBLE
    bad = seq.results[1]
    assert np.all(np.isnan(bad.forces_N)) and np.isnan(bad.objective)
    assert bad.diagnosis is not None and bad.message
    assert np.all(np.isnan(seq.forces_N[1])) and np.all(np.isfinite(seq.forces_N[[0, 2]]))
    alone = distribute_muscle_forces(_frame(35.0)).raise_if_failed()
    np.testing.assert_allclose(seq.results[2].forces_N, alone.forces_N, rtol=1e-7)
    with pytest.raises(Exception, match="frame|infeasible|Infeasible"):
        seq.raise_if_failed()


def test_clarabel_results_are_polished_to_a_kkt_point_on_gait_frames(monkeypatch):
    """Every 4th frame of case I (bundled trial; the shear cone active in about half of them): the
    default solver's forces satisfy the KKT conditions (checked independently of the solvers,
    tests/lowerlimb/kkt.py: sign-constrained multipliers fitted to the active constraints) to
    1e-10, where Clarabel's own point, unpolished, stops at 1e-8 .. 1e-4 (measured 2.6e-8 ..
    3.1e-5 on these frames)."""
    from kkt import kkt_residual
    from lowerlimb.distribution import backends as be
    from lowerlimb.gait import load_default_trial
    from lowerlimb.inverse_dynamics import limb_motion, spatial_inverse_dynamics
    from lowerlimb.loads import build_frame_problems
    from lowerlimb.model import build_limb_model
    model = build_limb_model("moving_contact")
    loads = spatial_inverse_dynamics(model, limb_motion(load_default_trial()))
    problems = [fp.problem for fp in build_frame_problems(model, loads, "I")[::4]]
    polished, cones = [], 0
    for p in problems:
        res = distribute_muscle_forces(p).raise_if_failed()
        assert "polished on its active set" in res.message
        polished.append(kkt_residual(p, res.forces_N, active_row_tol=1e-7))
        cones += any("shear" in s for s in res.active_set)
    assert cones >= 3 and max(polished) < 1e-10, polished
    monkeypatch.setattr(be, "polish_on_active_set", lambda sc, z: be.Polish(None, np.nan, np.nan, 0, "off"))
    raw = [kkt_residual(p, distribute_muscle_forces(p).forces_N, active_row_tol=1e-7) for p in problems]
    assert float(np.median(raw)) > 1e-7, raw


def test_the_polish_refuses_a_start_whose_active_set_is_wrong():
    """A start with a muscle on its lower bound where the optimum has it pulling: Newton on that
    active set balances the moment without it, and the bound's multiplier comes out with the
    wrong sign, so the point is not taken (and the driver keeps the interior point's)."""
    from lowerlimb.distribution import backends as be
    problem = _frame(40.0)
    sc = be.scale_problem(problem, problem.upper_N, DistributionOptions(), ())
    be.set_criterion(sc, problem, "cubic_stress")
    shape = PCSA_M2 ** 1.5 * np.sqrt(ARMS_M)
    z_opt = 40.0 * shape / float(ARMS_M @ shape) / sc.force_per_unit_N
    good = be.polish_on_active_set(sc, z_opt * (1.0 + 1e-5))
    assert good.z is not None and np.allclose(good.z, z_opt, rtol=1e-13, atol=0.0)
    wrong = z_opt.copy()
    wrong[0] = 0.0
    refused = be.polish_on_active_set(sc, wrong)
    assert refused.z is None and "bound" in refused.reason
