"""lowerlimb.distribution.drivers over a sequence of frames: the cubic-stress optimum of one
moment equation in closed form, and a frame that cannot be solved kept as NaN with its status
and diagnosis, never used as the next frame's start."""
from __future__ import annotations

import numpy as np
import pytest

from linkage.results import SolverStatus
from lowerlimb.distribution import DistributionProblem
from lowerlimb.distribution.drivers import distribute_muscle_forces, distribute_over_frames

ARMS_M = np.array([0.02, 0.035, 0.05])
PCSA_M2 = np.array([1e-3, 2e-3, 4e-3])


def _frame(moment_Nm: float) -> DistributionProblem:
    return DistributionProblem(muscle_names=["a", "b", "c"], pcsa_m2=PCSA_M2, A_eq=ARMS_M[None, :],
                               b_eq=[moment_Nm], eq_labels=["knee_flexion"])


@pytest.mark.parametrize("solver, rtol", [("daqp", 1e-8), ("osqp", 1e-8), ("clarabel", 1e-4)])
def test_cubic_stress_optimum_of_one_moment_equation_in_closed_form(solver, rtol):
    """min sum (f_i/A_i)^3 s.t. sum r_i f_i = M, f >= 0 (thesis eq 37 without bounds active):
    stationarity 3 f_i^2 / A_i^3 = lambda r_i gives f_i proportional to A_i^1.5 r_i^0.5.

    The SQP backends reach it to 2e-9. Clarabel's power-cone form (the default) stops 3-6e-5 away
    in the forces at any kkt_tol (measured 1e-8 .. 1e-12): the objective is flat there (1e-10
    relative), so an interior point's gap tolerance fixes the forces only to about its square
    root."""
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
