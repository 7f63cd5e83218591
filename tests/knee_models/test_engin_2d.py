"""The Engin-Moeinzadeh 2D knee as data and builders (knee_models.engin_2d): geometry, set-ups,
start states, and the laxity of the set-ups against real knees (knee_models.laxity)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import linkage as lk
from knee_models import engin_2d as E
from knee_models import laxity as L


@pytest.fixture(scope="module")
def default_drawer():
    knee = E.laxity_knee(E.SCHUTTE_PROJECTED)
    return {a: L.drawer_curve(knee, a, (0.0, 67.0, 89.0)) for a in (25.0, 30.0, 75.0)}


def test_full_extension_contact_puts_tibial_com_where_knee_parameters_1_3_says():
    x_c, x0, y0 = E.contact_configuration(0.0, E.U_C_FULL_EXTENSION_M)
    assert x_c == pytest.approx(-0.0220, abs=1e-4)
    assert (x0, y0) == pytest.approx((-0.0299, -0.1773), abs=3e-4)


def test_femoral_arc_starts_at_the_quartics_curvature_extremum():
    """The quartic's radius of curvature is smallest (24.1 mm) at the junction, so the osculating
    circle continues it with the same point, slope, curvature and third derivative (C3)."""
    quartic = lk.PolynomialCurve(E.FEMUR_COEFFS)
    xj = E.FEMUR_ARC_JUNCTION_M

    def radius(x: float) -> float:
        _, f1, f2, _ = quartic.derivatives(x)
        return (1 + f1 * f1) ** 1.5 / abs(f2)
    assert radius(xj) < min(radius(xj - 1e-4), radius(xj + 1e-4))
    assert radius(xj) == pytest.approx(0.0241, abs=1e-4)
    on_arc = E.FEMUR_CURVE.derivatives(xj - 1e-7)
    np.testing.assert_allclose(on_arc, quartic.derivatives(xj - 1e-7), rtol=2e-3)
    assert E.FEMUR_CURVE.derivatives(0.01) == quartic.derivatives(0.01)        # the quartic kept anterior


def test_schutte_projected_has_every_seed_004_bundle_with_table_5_strains_at_full_extension():
    S = E.SCHUTTE_PROJECTED
    assert len(S.ligaments) == 13 and set(S.groups) == {"ACL", "PCL", "MCL", "LCL", "capsule"}
    assert sum(L_.k_N for L_ in S.ligaments) == pytest.approx(90.0 * 660.0)        # k = 90 A, sum of Table 5 areas
    slack = E.slack_lengths(S)
    ext = E.ligament_lengths_at(S, 0.0, E.U_C_FULL_EXTENSION_M)
    for L_ in S.ligaments:
        assert ext[L_.name] / slack[L_.name] - 1.0 == pytest.approx(L_.strain_full_extension, abs=1e-12)


@pytest.mark.parametrize("setup", list(E.SETUPS.values()), ids=list(E.SETUPS))
def test_every_set_up_starts_closed_at_55_deg_in_its_stated_start_state(setup):
    knee = E.build_knee(setup)
    assert knee.closure_residual < 1e-10
    assert E.flexion_deg_of(knee.model, knee.q0) == pytest.approx(55.0, abs=1e-9)
    assert abs(lk.contact_gaps(knee.model, knee.q0)[E.PAIR]) < 1e-10
    u = float(lk.contact_parameters(knee.model, knee.q0)[E.PAIR][1][0])
    assert u == pytest.approx(knee.start_tibial_contact_u_m, abs=1e-9)
    if setup.start_tibial_contact_u_m is None:
        # the least-energy state: the unloaded tibia at rest there (the middle of its slack range)
        ps = L.passive_state(E.laxity_knee(setup), 55.0)
        assert knee.start_tibial_contact_u_m == pytest.approx(ps.contact_coordinates_m["tibial_contact_u"], abs=1e-9)
        assert knee.start_free_slide_m == pytest.approx(ps.free_slide_m)
    assert setup.start_rule


def test_1983_start_puts_every_ligament_exactly_slack_with_the_cruciates_on_their_taut_branches():
    S = E.ENGIN_MOEINZADEH_1983
    knee = E.build_knee(S)
    states = {e.name: e for e in lk.evaluate_loads(knee.model, knee.q0).elements}
    for name in S.ligament_names:
        assert states[name].length == pytest.approx(knee.slack_lengths_m[name], abs=1e-12)
    # anterior translation (u_c falling) lengthens the ACL, posterior (u_c rising) the PCL
    u0, h = S.start_tibial_contact_u_m, 1e-4
    plus, minus = (E.ligament_lengths_at(S, 55.0, u0 + s * h) for s in (1.0, -1.0))
    assert minus["ACL"] > knee.slack_lengths_m["ACL"] and plus["PCL"] > knee.slack_lengths_m["PCL"]
    lo, hi = E.cruciate_branch_interval(S.ligaments, 55.0)
    assert lo < u0 < hi and u0 == pytest.approx(0.5 * (lo + hi))
    # so the drawer meets the cruciates at once: no free slide at the start flexion
    assert L.passive_state(E.laxity_knee(S), 55.0).free_slide_m < 2e-4


def test_mde_coordinates_are_theta_and_femoral_contact_abscissa():
    names = lk.coordinate_names(E.build_knee(E.ENGIN_MOEINZADEH_1983).model)
    assert E.THETA in names and E.X_C in names


def test_default_set_up_drawer_at_25_30_deg_lies_in_the_published_envelope(default_drawer):
    """KT-2000 on normal knees: 3.5 mm at 67 N, 4.4 mm at 89 N (25 deg); KT-1000 on intact cadaver
    knees: 5.8 mm (30 deg); the issue's band for 89 N at 25-30 deg: 2-8 mm."""
    lo, hi = L.ANTERIOR_89N_BAND_MM
    for a in (25.0, 30.0):
        c = default_drawer[a]
        assert c.converged, c.message
        assert lo < 1e3 * c.translation_at(89.0) < hi
        assert lo < -1e3 * c.translation_at(-89.0) < hi
        assert c.translation_at(67.0) < c.translation_at(89.0)
        for s in c.states:                                    # the contact pushes at every load
            assert s.contact_normal_N[E.PAIR] > -1e-6


@pytest.mark.xfail(strict=True, reason="the seed-004 ACL bundles, projected to the sagittal plane, slacken with "
                                       "flexion (unloaded strain -7.7 / -7.4 % at 25 deg, -26 / -20 % at 75 deg): the "
                                       "drawer takes up that slack first (knee_models/docs/engin_2d_findings.md)")
def test_default_set_up_anterior_laxity_falls_with_flexion_as_in_real_knees(default_drawer):
    assert default_drawer[75.0].translation_at(89.0) < default_drawer[25.0].translation_at(89.0)


def test_the_bench_tells_the_set_ups_apart():
    """The 1983 set (every ligament slack at 55 deg, cruciates catching at once) is far stiffer than
    normal knees; the calibrated 1993 set falls with flexion."""
    k83 = E.laxity_knee(E.ENGIN_MOEINZADEH_1983)
    assert 1e3 * L.drawer_curve(k83, 25.0, (89.0,)).translation_at(89.0) < 1.0
    k93 = E.laxity_knee(E.ENGIN_TUMER_1993)
    a25, a75 = (L.drawer_curve(k93, a, (89.0,)).translation_at(89.0) for a in (25.0, 75.0))
    assert a75 < a25


def test_passive_path_of_the_default_set_up_rolls_back():
    """Seed 004 (after Iseki): the tibio-femoral contact moves posteriorly on the tibia with flexion."""
    pp = L.passive_path(E.laxity_knee(), (0.0, 20.0, 40.0, 55.0, 75.0))
    assert pp.converged, pp.message
    u = pp.contact_coordinates_m["tibial_contact_u"]
    assert np.all(np.diff(u) < 0)
    assert u[0] == pytest.approx(E.U_C_FULL_EXTENSION_M, abs=5e-4)      # extension: the section 1.3 contact
    assert u[0] - u[-1] > 0.01
    x = pp.contact_coordinates_m["femoral_contact_x"]
    assert np.all(np.diff(x) < 0)                                         # posterior on the condyle too


def test_hyperextension_moment_rises_steeply_past_full_extension():
    h = L.hyperextension_curve(E.laxity_knee(), (0.0, -2.5, -5.0))
    assert h.converged, h.message
    assert 0.0 < h.extension_moment_Nm[0] < h.extension_moment_Nm[1] < h.extension_moment_Nm[2]
    assert h.extension_moment_Nm[2] - h.extension_moment_Nm[1] > h.extension_moment_Nm[1] - h.extension_moment_Nm[0]


def test_unknown_names_and_bad_values_raise_model_errors():
    with pytest.raises(lk.ModelError, match="schutte_projected"):
        E.get_setup("moeinzadeh")
    with pytest.raises(lk.ModelError, match="known"):
        E.SCHUTTE_PROJECTED.ligament("ACL")
    with pytest.raises(lk.ModelError, match="start flexion"):
        E.build_knee(start_flexion_deg=120.0)
    with pytest.raises(lk.ModelError, match="mass"):
        E.build_knee(mass_kg=-1.0)
    with pytest.raises(lk.ModelError, match="off the plateau"):
        E.contact_configuration(0.0, 0.2)
    with pytest.raises(lk.ModelError, match="no femoral contact point"):
        E.contact_configuration(-math.radians(100.0), 0.0)
    with pytest.raises(lk.ModelError, match="group"):
        E.LigamentData("x", (0.0, 0.0), (0.0, 0.1), 1.0, 1.0, 0.0, group="meniscus")
