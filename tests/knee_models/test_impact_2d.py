"""Impact on the 2D knee (knee_models.impact_2d, seed 000 section 3.4): classical (bilateral) and
unilateral impulse ratios, and finite-duration pulses tending to them."""
from __future__ import annotations

import numpy as np
import pytest

import linkage as lk
from knee_models import engin_2d as E
from knee_models import impact_2d as I


def test_beta0_impulse_is_compressive_along_a_rollback_path_and_rises_with_flexion():
    """Seed 000 Figs 3.9-3.10: compressive at beta = 0, rising with flexion. Along the default
    set-up's passive (rollback) path the contact sits behind the tibial axis from about 25 deg on."""
    r = [I.impact_ratio(a, 0.0) for a in (15.0, 35.0, 55.0)]
    assert all(x.contact_path == "passive" for x in r)
    assert r[0].tibial_contact_u_m > r[1].tibial_contact_u_m > r[2].tibial_contact_u_m       # rollback
    assert r[1].contact_impulse_ratio > 0 and not r[1].tensile
    assert r[0].contact_impulse_ratio < r[1].contact_impulse_ratio < r[2].contact_impulse_ratio


def test_fig_3_10_shape_for_a_contact_16_mm_behind_the_axis():
    """Seed 000 Fig 3.10 (35 deg): compressive at 0, peak at 80 deg, tensile at 180; with the contact
    16 mm behind the tibial axis our geometry gives the seed's peak (the mirror of 0 and 180 holds
    for any contact)."""
    betas = np.arange(0.0, 181.0, 2.0)
    r = I.impact_ratios(35.0, list(betas), u_c_m=-0.016)
    ratio = np.array([x.contact_impulse_ratio for x in r])
    assert ratio[0] > 0.15 and ratio[-1] == pytest.approx(-ratio[0], rel=1e-9)
    assert betas[int(np.argmax(ratio))] == pytest.approx(I.SEED_PEAK_BETA_DEG, abs=2.0)


def test_tensile_classical_impulse_is_flagged_and_released_unilaterally():
    # at full extension the default contact sits in front of the axis: a posterior blow would pull
    r = I.impact_ratio(0.0, 0.0)
    assert r.tensile and r.contact_impulse_ratio < 0 and "separate" in r.message
    assert r.unilateral_contact_impulse_ratio == 0.0
    # released, the blow acts on a free tibia: a different (larger) spin than the bilateral one
    assert abs(r.unilateral_delta_theta_dot_rad_s) != pytest.approx(abs(r.delta_theta_dot_rad_s), rel=1e-3)
    c = I.impact_ratio(35.0, 90.0)
    assert not c.tensile and c.unilateral_contact_impulse_ratio == pytest.approx(c.contact_impulse_ratio, rel=1e-12)


def test_classical_impact_ignores_ligaments():
    a = I.impact_ratio(35.0, 60.0, setup=E.SCHUTTE_PROJECTED, u_c_m=0.0)
    b = I.impact_ratio(35.0, 60.0, setup=E.ENGIN_TUMER_1993, u_c_m=0.0)
    assert a.contact_impulse_ratio == pytest.approx(b.contact_impulse_ratio, rel=1e-9)


@pytest.fixture(scope="module")
def sweep_35():
    return I.duration_sweep((0.004, 0.002, 0.001), dt_s=1e-4)


def test_unilateral_finite_impulse_tends_to_the_unilateral_classical_one(sweep_35):
    s = sweep_35
    assert s.converged, s.message
    assert s.classical.released == ()                     # compressive at 35 deg: the contact holds
    err = s.contact_impulse_error
    assert np.all(np.diff(err) < 0), err
    assert err[-1] < 0.15 * abs(s.classical_contact_impulse_Ns)
    for run in s.runs:                                     # a unilateral contact never pulls (beyond its band)
        assert run.min_contact_force_N >= -E.RELEASE_FORCE_N - 1e-9
        assert run.contact_open_s is not None and run.contact_open_s >= 0.0


def test_a_blow_that_would_pull_opens_the_joint_and_its_impulse_tends_to_zero():
    # at full extension the ligaments press the plateau with ~710 N: only pulses of 1 ms or less
    # (10 N s) overcome that and open the joint
    s = I.duration_sweep((0.001, 0.0005), flexion_deg=0.0, dt_s=5e-5)
    assert s.converged, s.message
    assert s.classical.released == (E.PAIR,) and s.classical_contact_impulse_Ns == 0.0
    assert all(r.contact_open_s > 0.0 for r in s.runs)
    assert s.runs[1].contact_impulse_Ns < s.runs[0].contact_impulse_Ns
    bil = I.duration_sweep((0.001,), flexion_deg=0.0, dt_s=1e-4, unilateral=False)
    assert bil.runs[0].min_contact_force_N < -10.0 and bil.classical_contact_impulse_Ns < 0.0   # held bilateral, it pulls
