"""The 3D knee's page (knee_models.views.pulse_3d_page): what it draws at frame k is the run's
state at step k - body poses, ligament attachments, contact points, the model's own condyle
spheres and plateau planes over the contact domain the run used - the caption is the response's,
an open compartment is drawn open (not as a failed closure), and ``knee3d pulse --html / --gif``
writes it or refuses a bad name before the run."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import linkage as lk
from knee_models import knee_3d as k3
from knee_models import views
from linkage.constraints import constraint_residual, scaled
from linkage.views import PAGE_BUDGET_BYTES
from linkage.views.animation import frame_traces
from linkage.views.page import read_page_data

#: Varus moment: the medial compartment opens at once and closes again at 28 ms (dt 2 ms).
PULSE = k3.Pulse("varus", 10.0, 0.02)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    resp = k3.pulse_response_3d(pulse=PULSE, dt_s=2e-3, t_end_s=0.04, backend="python")
    path = tmp_path_factory.mktemp("knee3d") / "knee3d.html"
    page = views.pulse_3d_page(resp, path)
    return resp, page, read_page_data(path.read_text())


def _trace(traces, name):
    return next(t for t in traces if t["name"] == name)


def _xyz(trace):
    return np.column_stack([np.array([np.nan if v is None else v for v in trace[a]], dtype=float) for a in "xyz"])


def test_page_poses_attachments_and_contacts_at_frame_k_are_the_runs_at_step_k(run):
    resp, page, spec = run
    model = resp.simulation.model
    knee = k3.build_knee_3d(pulse=PULSE)
    assert page.dims == 3 and page.frames == len(resp.t_s) and page.size_bytes < PAGE_BUDGET_BYTES
    assert list(spec["steps"]) == list(range(page.frames))
    worst = 0.0
    for k in range(page.frames):
        q = resp.q[spec["steps"][k]]
        for b, (R, o) in lk.body_poses(model, q).items():
            drawn = np.array(spec["poses"][spec["bodies"].index(b)][12 * k:12 * k + 12])
            worst = max(worst, float(np.max(np.abs(drawn - np.concatenate([R.ravel(), o])))))
        traces = frame_traces(spec, k)
        pts = lk.point_positions(model, q)
        drawn_pts = _xyz(traces[spec["roles"]["points"]])
        truth = np.array([pts[n] for n in spec["points"]])
        worst = max(worst, float(np.max(np.abs(drawn_pts - truth))))
        lig = _xyz(_trace(traces, "ligaments (13)"))               # the first bundle's line
        first = knee.config.ligaments[0].name
        worst = max(worst, float(np.max(np.abs(lig - np.array([pts[f"{first}@F"], pts[f"{first}@T"]])))))
        contacts = _xyz(_trace(traces, "contact points"))          # femoral, tibial point per condyle
        for c, cond in enumerate(k3.CONDYLES):
            worst = max(worst, float(np.max(np.abs(contacts[2 * c] - resp.contact_point_F_m[cond][k]))))
    assert worst < 1e-9, f"page differs from the run by {worst:.3e}"
    # the tensions drawn are the run's own: the ACL's bundles sum to the response's ACL force
    names = [e.name for e in page.scene.elements]
    acl = sum(page.scene.tension[:, names.index(b)] for b in knee.ligament_names["ACL"])
    np.testing.assert_allclose(acl, resp.ligament_force_N["ACL"], rtol=1e-9, atol=1e-9)


def test_surfaces_are_the_models_spheres_and_planes_over_the_contact_domain_used(run):
    resp, page, spec = run
    model = resp.simulation.model
    geo = k3.seed002_geometry()
    margin = views.SURFACE_MARGIN_M
    for k in (0, page.frames // 2, page.frames - 1):
        traces = frame_traces(spec, k)
        R_T, o_T = lk.body_poses(model, resp.q[k])["tibia"]
        for c in k3.CONDYLES:
            cond, plat = geo.condyles[c], geo.plateaus[c]
            V = _xyz(_trace(traces, f"femur: {c} condyle"))
            r = cond.surface.radius
            np.testing.assert_allclose(np.linalg.norm(V - cond.frame.translation, axis=1), r, rtol=0, atol=1e-12)
            W = _xyz(_trace(traces, f"tibia: {c} plateau"))
            normal = R_T @ plat.frame.rotation[:, 1]
            origin = R_T @ plat.frame.translation + o_T
            assert np.max(np.abs((W - origin) @ normal)) < 1e-12
    # the patches reach `margin` beyond every contact parameter the run used (the caps unclipped here)
    for rec in model.pair_records:
        for side, (body, frame) in enumerate(((rec.pair.body1, rec.pair.frame1), (rec.pair.body2, rec.pair.frame2))):
            used = resp.q[:, rec.iq + 2 * side:rec.iq + 2 * side + 2]
            mesh = next(m for b in page.scene.bodies if b.name == body for m in b.meshes if m.name.startswith(rec.name))
            local = (mesh.vertices - frame.translation) @ frame.rotation      # back in the surface frame
            for a, col in ((0, 0), (1, 2)):
                assert local[:, col].min() == pytest.approx(used[:, a].min() - margin, abs=1e-12)
                assert local[:, col].max() == pytest.approx(used[:, a].max() + margin, abs=1e-12)
    assert not any(p.meshes1 or p.meshes2 for p in page.scene.pairs)    # not drawn twice


def test_caption_has_time_flexion_contact_forces_and_acl_and_open_is_not_a_failure(run):
    resp, page, _ = run
    s = page.scene
    model = resp.simulation.model
    opened = [k for k in range(page.frames) if s.pair_open[k, 0]]
    assert opened and not s.pair_open[:, 1].any()
    assert page.all_converged                                  # an open compartment is not an unsolved frame
    worst = max(float(np.max(np.abs(scaled(model, residual=constraint_residual(model, resp.q[k]))[0])))
                for k in opened)
    assert worst > 1e-3                                        # ... though its closure rows do not vanish
    for k in (0, opened[0], page.frames - 1):
        cap = s.caption(k)
        assert cap.startswith(f"t = {resp.t_s[k]:.6g} s")
        assert f"flexion {resp.jcs['flexion_deg'][k]:.4g} deg" in cap and f"ACL {resp.ligament_force_N['ACL'][k]:.4g} N" in cap
        for c, cond in enumerate(k3.CONDYLES):
            F = resp.contact_force_N[cond][k]
            assert (f"{cond} open" if s.pair_open[k, c] else f"{cond} {F:.4g} N") in cap
        assert "ACLant" not in cap                             # bundles in the hover, not the caption
    assert resp.contact_force_N["medial"][opened].max() == 0.0


def test_page_refuses_a_response_without_its_run_and_a_bad_name(run, tmp_path):
    resp, _, _ = run
    with pytest.raises(lk.ModelError, match="no simulation"):
        views.pulse_3d_page(dataclasses.replace(resp, simulation=None), tmp_path / "x.html")
    with pytest.raises(lk.ModelError, match=r"\.html"):
        views.pulse_3d_page(resp, tmp_path / "x.png")


def test_knee3d_cli_writes_the_page_and_animation_or_refuses_bad_names_first(tmp_path, capsys):
    from PIL import Image

    from arthrolab.cli import main
    page, film = tmp_path / "k3.html", tmp_path / "k3.gif"
    assert main(["knee3d", "pulse", "--dt", "2e-3", "--t-end", "0.008", "--backend", "python", "--html", str(page),
                 "--gif", str(film), "--json", "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["html"] == str(page) and doc["gif"] == str(film)
    frames = read_page_data(page.read_text())["frames"]
    assert frames == len(doc["t_s"]) and Image.open(film).n_frames == frames
    for argv, message in ((["--html", str(tmp_path / "none" / "k.html")], "does not exist"),
                          (["--html", str(tmp_path / "k.png")], "ending in .htm or .html"),
                          (["--html", str(tmp_path)], "is a folder"),
                          (["--gif", str(tmp_path / "k.png")], "ending in .gif or .mp4")):
        assert main(["knee3d", "pulse", *argv]) == 2
        assert message in capsys.readouterr().err
