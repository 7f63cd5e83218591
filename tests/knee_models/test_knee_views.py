"""Knee pages (knee_models.views): what they draw is the knee models' own state - ligament
tensions, contact points on both profiles, flexion - and the CLI writes them with --html."""
from __future__ import annotations

import json

import numpy as np
import pytest

import linkage as lk
from knee_models import engin_2d, imp_knee, pulse_2d, views
from linkage.views.animation import frame_traces
from linkage.views.page import read_page_data


@pytest.fixture(scope="module")
def pulse():
    # the default knee lifts off the condyle at 47 ms (every bundle slack at the start): stop before
    return pulse_2d.pulse_response(amplitude_N=100.0, duration_s=0.05, t_end_s=0.04, method="mde",
                                   integrator="rk4", dt_s=1e-3)


def test_pulse_page_draws_the_responses_ligaments_contact_and_flexion(pulse, tmp_path):
    page = views.pulse_page(pulse, tmp_path / "pulse.html")
    s = page.scene
    assert page.dims == 2 and page.all_converged
    steps = page.steps
    for k, name in enumerate(e.name for e in s.elements):
        np.testing.assert_allclose(s.tension[:, k], pulse.ligament_force_N[name][steps], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(s.quantities["flexion"][1], pulse.flexion_deg[steps], rtol=0, atol=1e-12)
    closed = pulse.contact_force_N[steps] > 0
    assert closed.any()
    gap = np.linalg.norm(s.contact_point[closed, 0] - s.contact_point2[closed, 0], axis=1)
    assert gap.max() < 1e-9                                  # the contact point lies on both profiles
    np.testing.assert_allclose(s.contact_force[:, 0], pulse.contact_force_N[steps], rtol=0, atol=0)
    spec = read_page_data((tmp_path / "pulse.html").read_text())
    names = [t["name"] for t in spec["traces"]]
    assert "TF_contact (femur)" in names and "TF_contact (tibia)" in names and "load pulse" in names
    # the femoral profile drawn is the model's curve: y = -f(x) in the (fixed) femur
    fem = frame_traces(spec, 0)[names.index("TF_contact (femur)")]
    f = [engin_2d.FEMUR_CURVE.derivatives(x)[0] for x in fem["x"]]
    np.testing.assert_allclose(fem["y"], -np.array(f), atol=1e-12)


def test_pulse_page_refuses_a_response_without_its_run(pulse, tmp_path):
    import dataclasses
    with pytest.raises(lk.ModelError, match="no simulation"):
        views.pulse_page(dataclasses.replace(pulse, simulation=None), tmp_path / "x.html")


def test_imp_knee_page_shows_the_tension_only_equilibrium(tmp_path):
    fl = imp_knee.flexible_analysis(tension_only=True)
    page = views.imp_knee_page(tmp_path / "imp.html", analysis=fl)
    s = page.scene
    assert page.dims == 3 and page.frames == 2
    names = [e.name for e in s.elements]
    for lig, T_lbf in fl.ligament_force.items():
        assert s.tension[1, names.index(lig)] == pytest.approx(T_lbf * imp_knee.FORCE_UNIT_N, rel=1e-9, abs=1e-9)
    for lig in fl.slack:
        assert s.slack[1, names.index(lig)]
    assert np.max(np.abs(s.tension[0])) < 1e-9               # the design position is unloaded
    spec = read_page_data((tmp_path / "imp.html").read_text())
    assert spec["labels"][1].startswith("equilibrium") and len([t for t in spec["traces"] if t["name"].startswith("load ")]) == 2


def test_knee_cli_writes_pages_with_html(tmp_path, capsys):
    from arthrolab.cli import main
    page = tmp_path / "pulse.html"
    assert main(["knee", "pulse", "--dt", "1e-3", "--t-end", "0.02", "--html", str(page), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["html"] == str(page) and page.stat().st_size > 0
    page = tmp_path / "kick.html"
    assert main(["knee", "kick", "--dt", "1e-3", "--t-end", "0.01", "--html", str(page), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["html"] == str(page)
    spec = read_page_data(page.read_text())
    assert any(t["name"] == "patella" for t in spec["traces"])
