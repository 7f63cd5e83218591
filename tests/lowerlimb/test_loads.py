"""Loads pipeline: moment balance, bounds, synergy, and the thesis's case comparisons."""
import numpy as np
import pytest

from linkage.exceptions import ModelError
from lowerlimb.distribution import MAX_MUSCLE_STRESS_PA, distribute_muscle_forces
from lowerlimb.gait import load_default_trial
from lowerlimb.inverse_dynamics import limb_motion, spatial_inverse_dynamics
from lowerlimb.loads import build_frame_problems, run_gait_loads
from lowerlimb.model import build_limb_model


@pytest.fixture(scope="module")
def case3():
    return run_gait_loads(case="III")


@pytest.fixture(scope="module")
def case1():
    return run_gait_loads(case="I")


def test_solved_frames_balance_moments_and_respect_bounds(case3, case1):
    for res in (case3, case1):
        ok = np.array([s == "converged" for s in res.frame_status])
        assert ok.sum() >= 10          # case I: 16 of 47 frames feasible with the 10 % shear cone
        assert np.all(res.force_N[ok] >= -1e-9)
        muscles = [k for k, m in enumerate(res.muscles) if m != "patellar_ligament"]
        assert np.all(res.stress_Pa[ok][:, muscles] <= MAX_MUSCLE_STRESS_PA * (1 + 1e-9))
    assert case3.status.value == "converged"
    model = build_limb_model("hinge")
    loads = spatial_inverse_dynamics(model, limb_motion(load_default_trial()))
    frames = build_frame_problems(model, loads, "III")
    for fp, f in zip(frames, case3.force_N):
        b = fp.problem.b_eq
        np.testing.assert_allclose(fp.problem.A_eq @ f, b, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(b).max()))


def test_cubic_recruits_more_muscles_than_linear():
    model = build_limb_model("hinge")
    trial = load_default_trial()
    loads = spatial_inverse_dynamics(model, limb_motion(trial, trial.kinematics_time_s[[15]]))
    prob = build_frame_problems(model, loads, "III")[0].problem
    cubic = distribute_muscle_forces(prob, "cubic_stress").raise_if_failed()
    linear = distribute_muscle_forces(prob, "sum_force").raise_if_failed()
    assert np.sum(cubic.forces_N > 1.0) > np.sum(linear.forces_N > 1.0)


def test_hinge_loads_vasti_more_than_moving_contact(case3, case1):
    """Table 7: vastus intermedius 884.8 N (III) vs 466.1 N (I) at midstance (ratio 1.90);
    on the frames both cases solve here the ratio of the peaks is about 1.7."""
    ok = np.array([a == b == "converged" for a, b in zip(case3.frame_status, case1.frame_status)])
    vi3 = case3.force("vastus_intermedius")[ok]
    vi1 = case1.force("vastus_intermedius")[ok]
    assert vi3.max() > 1.5 * vi1.max()


def test_case1_contact_is_compressive_and_inside_the_shear_limit_eq36(case1):
    """Eq 36 on every converged moving-contact frame: F_ck . n > 0 (n from the femur into
    the tibial plateau) and |F_shear| <= 0.1 |F_ck|."""
    model = build_limb_model("moving_contact")
    loads = spatial_inverse_dynamics(model, limb_motion(load_default_trial()))
    from lowerlimb.model import limb_pose
    ok = [k for k, s in enumerate(case1.frame_status) if s == "converged"]
    assert len(ok) >= 10
    for k in ok:
        n = limb_pose(model, loads.q[k]).contact_normal
        F = case1.knee_contact_force_N[k]
        assert F @ n > 0.5 * np.linalg.norm(F)
        assert case1.knee_contact_shear_ratio[k] <= 0.1 + 1e-6
    bad = [k for k, s in enumerate(case1.frame_status) if s == "infeasible"]
    assert all(case1.violated_constraints[k] for k in bad)      # reported, never relaxed


def test_run_all_cases_figure_and_summary(tmp_path):
    from lowerlimb.loads import run_all_cases
    allr = run_all_cases(cases=("III", "V"), out_dir=tmp_path)
    assert (tmp_path / "muscle_forces_all_cases.png").stat().st_size > 10_000
    summ = allr.summary()
    assert summ["III"]["converged"] == summ["III"]["frames"] == 47
    assert summ["V"]["infeasible"] == summ["V"]["failed"] == 0
    d = allr.as_dict()
    assert set(d["cases"]) == {"III", "V"} and d["status"] == "converged"


def test_default_case_converges_on_every_frame(case3):
    from lowerlimb.loads import DEFAULT_CASE
    assert DEFAULT_CASE == case3.case == "III"
    assert all(s == "converged" for s in case3.frame_status)


def test_flexion_only_knee_changes_gastrocnemius_pattern(case3):
    """Cases IV-V vs the six-equation cases: the gastrocnemius pattern changes."""
    case5 = run_gait_loads(case="V")
    gl3, gl5 = case3.force("gastrocnemius_lateral"), case5.force("gastrocnemius_lateral")
    assert np.max(np.abs(gl3 - gl5)) > 0.1 * np.max(gl3)
    assert case5.moment_residual_Nm.max() < 1e-6


def test_outputs_and_writers(case3, tmp_path):
    d = case3.as_dict()
    for key in ("time_s", "muscles", "force_N", "stress_N_cm2", "frame_status",
                "max_moment_residual_Nm", "knee_contact_force_N", "patellofemoral_force_N",
                "ligament_force_N", "criterion", "case", "solver", "time_per_frame_s"):
        assert key in d
    assert len(d["force_N"][0]) == len(d["muscles"]) == 38
    assert np.all(np.array(d["knee_contact_force_N"]) > 0)


def test_unknown_case_raises():
    with pytest.raises(ModelError, match="unknown case"):
        run_gait_loads(case="VII")
