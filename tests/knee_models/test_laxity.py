"""The laxity bench (knee_models.laxity) on its reference knee, whose laxity has closed forms."""
from __future__ import annotations

import math

import numpy as np
import pytest

import linkage as lk
from knee_models import laxity as L


def test_the_reference_knee_is_a_laxity_knee():
    assert isinstance(L.reference_knee(), L.LaxityKnee)


def test_drawer_of_two_opposed_quadratic_ligaments_matches_the_closed_form():
    """At 0 deg the plateau slides under the condyle's apex along the ligaments' line: with both
    ligaments just slack at rest, a drawer force F stretches the one behind by d, F = K d^2."""
    K = 2e6
    knee = L.reference_knee(K_N_per_m2=K)
    c = L.drawer_curve(knee, 0.0, (0.0, 20.0, 89.0))
    assert c.converged, c.message
    for F in (20.0, 89.0):
        assert c.translation_at(F) == pytest.approx(math.sqrt(F / K), rel=1e-6)
        assert c.translation_at(-F) == pytest.approx(-math.sqrt(F / K), rel=1e-6)
    assert c.passive.free_slide_m == pytest.approx(2 * math.sqrt(L.PROBE_FORCE_N / K), rel=1e-4)
    for s in c.states:
        assert s.contact_normal_N["contact"] == pytest.approx(L.REFERENCE_PRELOAD_N, rel=1e-9)  # only the preload
        assert s.residual < 1e-6
    with pytest.raises(lk.ModelError, match="no drawer point"):
        c.translation_at(50.0)


def test_free_slide_is_the_all_slack_range_and_the_drawer_is_measured_from_its_middle():
    K, slack = 1e9, 0.004
    knee = L.reference_knee(slack_m=slack, K_N_per_m2=K)
    ps = L.passive_state(knee, 0.0).raise_if_failed()
    toe = math.sqrt(L.PROBE_FORCE_N / K)
    assert ps.free_slide_m == pytest.approx(2 * slack + 2 * toe, rel=1e-4)
    assert ps.state.tibial_centre_m[0] == pytest.approx(0.0, abs=1e-9)              # the middle
    c = L.drawer_curve(knee, 0.0, (89.0,), passive=ps)
    assert c.translation_at(89.0) == pytest.approx(slack + math.sqrt(89.0 / K), rel=1e-6)


def test_holding_moment_is_minus_the_slope_of_the_least_energy_curve():
    """Envelope theorem (virtual work): the moment that holds the flexion equals -dV/d(flexion) of
    the least total potential energy; the rotational spring makes it restoring (positive toward
    extension in hyperextension)."""
    knee = L.reference_knee(k_flexion_Nm_per_rad=3.0)
    h = L.hyperextension_curve(knee, (2.0, -4.0))
    assert h.converged, h.message
    assert h.extension_moment_Nm[1] > 0.0 > h.extension_moment_Nm[0]
    step = 0.05
    for phi, M in zip(h.flexion_deg, h.extension_moment_Nm):
        V = [L.passive_state(knee, phi + s * step).state.potential_J for s in (-1.0, 1.0)]
        assert M == pytest.approx(-(V[1] - V[0]) / math.radians(2 * step), rel=1e-4)


def test_a_pulling_contact_is_reported_infeasible_not_as_a_result():
    knee = L.reference_knee()
    # a load with a distal component larger than the preload pulls the tibia off the condyle
    st = L.solve_state(knee, 0.0, 50.0, direction=np.array([0.6, -0.8, 0.0]))
    assert st.status is lk.SolverStatus.INFEASIBLE and "pull" in st.message
    assert np.all(np.isnan(st.q)) and math.isnan(st.extension_moment_Nm)
    with pytest.raises(lk.ModelError, match="finite"):
        L.solve_state(knee, float("nan"), 1.0)


def test_report_json_has_the_cli_keys_and_no_nan():
    import json
    rep = L.laxity_report(L.reference_knee(), flexions_deg=(0.0,), forces_N=(0.0, 89.0), path_flexions_deg=(0.0, 5.0),
                          hyperextension_flexions_deg=(0.0, -2.0))
    doc = rep.as_dict(89.0)
    json.dumps(doc, allow_nan=False)
    for key in ("setup", "flexion_deg", "force_N", "anterior_mm", "posterior_mm", "passive_path", "status"):
        assert key in doc
    assert set(doc["passive_path"]) >= {"flexion_deg", "tibial_contact_u_mm", "femoral_contact_x_mm"}
    assert doc["anterior_mm"][0] == pytest.approx(1e3 * math.sqrt(89.0 / 2e6), rel=1e-6)


def test_cli_laxity_prints_one_json_document_with_the_issue_keys(capsys):
    import json
    from arthrolab.cli import main
    rc = main(["knee", "laxity", "--setup", "engin_tumer_1993", "--flexion", "25", "75", "--force", "67", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and doc["status"] == "converged"
    for key in ("setup", "flexion_deg", "force_N", "anterior_mm", "posterior_mm", "passive_path", "status",
                "start_rule"):
        assert key in doc
    assert doc["setup"] == "engin_tumer_1993" and doc["flexion_deg"] == [25.0, 75.0] and doc["force_N"] == 67.0
    assert set(doc["passive_path"]) >= {"flexion_deg", "tibial_contact_u_mm", "femoral_contact_x_mm"}
    assert doc["anterior_mm"][1] < doc["anterior_mm"][0]           # this set's laxity falls with flexion
    assert main(["knee", "laxity", "--force", "nan", "--json"]) == 2
