"""Inverse dynamics: 3D RNEA vs the thesis's segment equations vs OpenSim's reference."""
import numpy as np
import pytest

from lowerlimb.gait import load_default_trial, load_reference_inverse_dynamics
from lowerlimb.inverse_dynamics import (compare_with_reference, limb_motion,
                                        segment_inverse_dynamics, spatial_inverse_dynamics)
from lowerlimb.model import build_limb_model


@pytest.fixture(scope="module", params=["hinge", "moving_contact"])
def both(request):
    model = build_limb_model(request.param)
    motion = limb_motion(load_default_trial())
    return model, spatial_inverse_dynamics(model, motion), segment_inverse_dynamics(model, motion)


def _rms(a, b):
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def test_rnea_is_self_consistent(both):
    _, s3, _ = both
    assert s3.residual < 1e-8


def test_segment_equations_match_3d_sagittal_moments(both):
    model, s3, s1 = both
    # knee: moment about the knee centre on the femoral flexion axis; hip and ankle: generalized
    # planar-motion assumption: differences well below 1 N m on sagittal components
    assert _rms(s3.knee_moment_Nm[:, 2], s1.knee_moment_Nm[:, 2]) < 1.0
    assert _rms(s3.hip_moment_Nm[:, 2], s1.hip_moment_Nm[:, 2]) < 1.0
    assert _rms(s3.generalized_Nm["ankle_angle_r"], s1.generalized_Nm["ankle_angle_r"]) < 0.5
    np.testing.assert_allclose(s3.knee_force_N[:, :2], s1.knee_force_N[:, :2], atol=5.0)


def test_3d_id_against_opensim_reference():
    model = build_limb_model("hinge")
    s3 = spatial_inverse_dynamics(model, limb_motion(load_default_trial()))
    cmp = compare_with_reference(s3, load_reference_inverse_dynamics())
    # measured with the default GCV smoothing spline: hip 3.3, knee 4.7, ankle 1.8 N m RMS
    # (reference peaks 59, 59, 128 N m); OpenSim's own ID used a 6 Hz low-pass on the
    # coordinates, which the Butterworth option reproduces more closely at the hip (1.9 N m)
    assert cmp.rms_Nm["hip_flexion_r"] < 4.0
    assert cmp.rms_Nm["knee_angle_r"] < 6.0
    assert cmp.rms_Nm["ankle_angle_r"] < 3.0
    bw = compare_with_reference(spatial_inverse_dynamics(model, limb_motion(load_default_trial(),
                                                                            smoothing="butterworth")),
                                load_reference_inverse_dynamics())
    assert bw.rms_Nm["hip_flexion_r"] < cmp.rms_Nm["hip_flexion_r"] < 4.0
