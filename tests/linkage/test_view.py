"""linkage.view: what the page draws is the analysis' geometry (read back from the page's own
data through the page's placement rule), tensions follow the element laws, contacts close, bad
input is refused, pages stay small and self-contained. The same pages in a real browser:
tests/test_view_browser.py."""
from __future__ import annotations

import json

import numpy as np
import pytest

import linkage as lk
from linkage import mechanisms as M
from linkage.surfaces import PolynomialSurface, SphereSurface
from linkage.views import ArrowOverlay, BodyShape, Drawing, LineOverlay, Polyline
from linkage.views.animation import frame_traces
from linkage.views.page import read_page_data
from viewcheck import joint_world  # type: ignore[import-not-found]

A, B, C, D = 0.15, 0.45, 0.35, 0.50
CRANK0 = 0.6


@pytest.fixture(scope="module")
def four_bar_sweep():
    model = M.four_bar(A, B, C, D, crank=CRANK0).compile()
    cranks = CRANK0 + np.linspace(0.0, 2.0 * np.pi, 361)
    res = lk.sweep(model, "A", cranks).raise_if_failed()
    return model, cranks, res


@pytest.fixture(scope="module")
def four_bar_page(four_bar_sweep, tmp_path_factory):
    model, _, res = four_bar_sweep
    path = tmp_path_factory.mktemp("view") / "four_bar.html"
    return lk.view(model, res, path), path


def _drawn_joints(spec, k):
    t = frame_traces(spec, k)[spec["roles"]["joints"]]
    cols = [np.array(t[a], dtype=float) for a in "xyz"[:spec["dims"]]]
    return {name: np.array([c[i] for c in cols]) for i, name in enumerate(spec["joints"])}


def test_four_bar_page_joints_at_frame_k_are_the_sweeps_and_freudensteins_at_step_k(four_bar_sweep, four_bar_page):
    model, cranks, res = four_bar_sweep
    result, path = four_bar_page
    spec = read_page_data(path.read_text())
    assert spec["frames"] == result.frames == len(res.q) == 361
    worst_analysis = worst_closed_form = 0.0
    for k in range(0, 361, 9):
        drawn = _drawn_joints(spec, k)
        truth = joint_world(model, res.q[spec["steps"][k]])
        Bp, Cp = M.four_bar_positions(A, B, C, D, cranks[k])
        for name in ("A", "B", "C", "D"):
            worst_analysis = max(worst_analysis, float(np.max(np.abs(drawn[name] - truth[name][:2]))))
        worst_closed_form = max(worst_closed_form, float(np.max(np.abs(drawn["B"] - Bp))),
                                float(np.max(np.abs(drawn["C"] - Cp))))
    assert worst_analysis < 1e-9
    assert worst_closed_form < 1e-9


def test_four_bar_page_is_planar_small_and_self_contained(four_bar_page):
    result, path = four_bar_page
    text = path.read_text()
    assert result.dims == 2 and result.all_converged
    assert path.stat().st_size == result.size_bytes < 8 * 1024 * 1024
    start = text.index("<script>")
    end = text.index("</script>", start)
    assert "plotly.js v" in text[start:start + 200]         # the library is embedded ...
    ours = text[:start] + text[end:]
    for remote in ("src=", "href=", "<link", "http:", "https:", "@import"):
        assert remote not in ours                           # ... and nothing else is fetched
    spec = read_page_data(text)
    assert spec["labels"][0] == f"A = {np.degrees(CRANK0):.6g} deg"
    assert any(t["name"] == "path of coupler_point" for t in spec["traces"])


def test_page_data_round_trips_the_poses_exactly(four_bar_sweep, four_bar_page):
    model, _, res = four_bar_sweep
    spec = read_page_data(four_bar_page[1].read_text())
    k = 123
    poses = lk.body_poses(model, res.q[k])
    for b, name in enumerate(spec["bodies"]):
        X = np.array(spec["poses"][b][12 * k:12 * k + 12])
        R, o = poses[name]
        assert np.array_equal(X[:9], R.ravel()) and np.array_equal(X[9:], o)


def _pendulum_with_ligament():
    b = lk.LinkageBuilder("ligament_pendulum")
    b.add_body("g", ground=True)
    b.add_body("arm", mass=1.0, com=(0.3, 0.0, 0.0), inertia=[1e-3, 1e-2, 1e-2])
    b.add_joint("R", "revolute", "g", "arm", origin=(0, 0, 0), axis=(0, 0, 1), input=True)
    b.add_point("anchor", "g", (0.3, 0.2, 0.0))
    b.add_point("tip", "arm", (0.3, 0.0, 0.0))
    b.add_point("mid", "arm", (0.15, 0.0, 0.0))
    b.add_point("post", "g", (-0.1, 0.1, 0.0))
    law = lk.ParabolicLinearLaw(500.0, 0.22, transition_strain=0.03)
    b.add_element(lk.Ligament("lig", "anchor", "tip", law))
    b.add_element(lk.PointSpring("spring", "post", "mid", 200.0, 0.3))
    return b.build().compile(), law


def test_element_tension_colour_and_dash_follow_the_law_at_the_drawn_length(tmp_path):
    model, law = _pendulum_with_ligament()
    res = lk.sweep(model, "R", np.radians(np.linspace(-60.0, 60.0, 25))).raise_if_failed()
    out = lk.view(model, res, tmp_path / "lig.html")
    spec = read_page_data((tmp_path / "lig.html").read_text())
    lig = next(i for i, t in enumerate(spec["traces"]) if t.get("meta") == "ligament lig")
    style = next(s for s in spec["styles"] if s["trace"] == lig)
    seen = set()
    for k in range(out.frames):
        t = frame_traces(spec, k)[lig]
        P = np.column_stack([t["x"], t["y"]])
        T = law.force(float(np.linalg.norm(P[1] - P[0])))       # the law at the drawn length
        if T == 0.0:
            assert style["dash"][k] == "dash" and style["text"][k] == "lig (ligament): slack"
            seen.add("slack")
        else:
            assert style["dash"][k] == "solid"
            assert float(style["text"][k].split(": ")[1].split(" N")[0]) == pytest.approx(T, rel=1e-3)
            seen.add("taut")
        assert out.scene.tension[k, 0] == pytest.approx(T, rel=1e-12, abs=1e-9)
    assert seen == {"slack", "taut"}
    spring = next(i for i, t in enumerate(spec["traces"]) if t.get("meta") == "spring spring")
    colors = next(s for s in spec["styles"] if s["trace"] == spring)["color"]
    assert len(set(colors)) > 5                              # its colour follows its tension


def test_contact_points_of_a_closed_surface_pair_coincide_and_normals_are_unit(tmp_path):
    b = lk.LinkageBuilder("ball_on_plateau")
    b.add_body("g", ground=True)
    b.add_body("yoke")
    b.add_body("arm", mass=1.0, com=(0.2, -0.2, 0.0), inertia=[1e-2, 1e-2, 1e-2])
    b.add_joint("Rz", "revolute", "g", "yoke", origin=(0, 0, 0), axis=(0, 0, 1), input=True)
    b.add_joint("Rx", "revolute", "yoke", "arm", origin=(0, 0, 0), axis=(1, 0, 0))
    b.add_higher_pair("contact", "arm", SphereSurface(0.05, cap=-1), "g",
                      PolynomialSurface({(0, 0): -0.3, (2, 0): 0.5, (0, 2): 0.3, (1, 1): 0.2, (1, 0): 0.1}),
                      frame1=lk.Pose(np.eye(3), np.array([0.2, -0.2, 0.05])), params1=(0.0, 0.0),
                      params2=(0.2, 0.05))
    model = b.build().compile()
    q0 = lk.close_loops(model).raise_if_failed().q
    th0 = lk.joint_values(model, q0)["Rz"][0]
    res = lk.sweep(model, "Rz", th0 + np.radians(np.linspace(0.0, -10.0, 6))).raise_if_failed()
    out = lk.view(model, res, tmp_path / "ball.html")
    s = out.scene
    assert out.dims == 3
    assert np.max(np.abs(s.contact_point - s.contact_point2)) < 1e-9
    assert np.allclose(np.linalg.norm(s.contact_normal, axis=2), 1.0, atol=1e-12)
    spec = read_page_data((tmp_path / "ball.html").read_text())
    meshes = [t for t in spec["traces"] if t["type"] == "mesh3d"]
    assert len(meshes) == 2                                  # the sphere cap and the plateau


def test_a_configuration_that_is_not_closed_is_drawn_as_such(four_bar_sweep, tmp_path):
    model, _, res = four_bar_sweep
    q = np.array(res.q[10])
    q[0] += 0.05                                             # break the loop
    out = lk.view(model, np.vstack([res.q[10], q]), tmp_path / "bad.html")
    assert out.frame_status == ("converged", "not closed")
    assert not out.all_converged
    assert "[NOT CLOSED]" in out.scene.caption(1)
    assert out.scene.residual[1] > 1e-3 and out.scene.residual[0] < 1e-9


def test_a_sweep_that_stopped_says_so_on_the_page(tmp_path):
    model = M.four_bar(0.3, 0.2, 0.35, 0.5, crank=0.2).compile()     # not Grashof: the crank cannot turn
    res = lk.sweep(model, "A", np.radians(np.linspace(11.46, 180.0, 40)))
    assert not res.completed
    out = lk.view(model, res, tmp_path / "stopped.html")
    assert out.notes and "stopped" in out.notes[0] and str(len(res.values)) in out.notes[0]
    assert out.frames == len(res.values)
    assert "stopped" in read_page_data((tmp_path / "stopped.html").read_text())["notes"][0]


def test_long_simulations_are_thinned_and_frames_map_to_their_steps(tmp_path):
    model, _ = _pendulum_with_ligament()
    q0 = lk.close_loops(model).raise_if_failed().q
    sim = lk.simulate(model, q0, None, 0.2, 1e-3, lk.SimulationOptions(method="ede", integrator="rk4"))
    assert sim.converged and len(sim.t) > 150
    out = lk.view(model, sim, tmp_path / "sim.html", max_frames=50)
    assert out.frames == 50 and out.steps[0] == 0 and out.steps[-1] == len(sim.t) - 1
    spec = read_page_data((tmp_path / "sim.html").read_text())
    for k in (0, 17, 49):
        drawn = _drawn_joints(spec, k)["R"]
        assert np.allclose(drawn, joint_world(model, sim.q[out.steps[k]])["R"][:2], atol=1e-12)
        assert spec["labels"][k] == f"t = {sim.t[out.steps[k]]:.6g} s"


def test_drawing_data_and_overlays_are_drawn_and_unsolved_frames_marked(four_bar_sweep, tmp_path):
    model, _, res = four_bar_sweep
    n = len(res.q)
    outline = Polyline(np.array([[0.0, 0.0], [0.05, 0.02], [0.15, 0.0]]), name="web", color="#123456")
    drawing = Drawing({"crank": BodyShape(polylines=(outline,))}, notes=("drawing note",))
    force = np.linspace(0.0, 100.0, n)
    force[5] = np.nan
    path = np.stack([np.tile([0.0, 0.0, 0.0], (n, 1)), np.column_stack([np.zeros(n), np.full(n, 0.1), np.zeros(n)])], axis=1)
    muscle = LineOverlay("m1", path, force)
    grf = ArrowOverlay("grf", np.zeros((n, 3)), np.tile([0.0, 50.0, 0.0], (n, 1)), scale=1e-3)
    out = lk.view(model, res, tmp_path / "ov.html", drawing=drawing, overlays=[muscle, grf],
                  quantities={"rocker torque": (np.ones(n), "N m")})
    spec = read_page_data((tmp_path / "ov.html").read_text())
    web = next(i for i, t in enumerate(spec["traces"]) if t["name"] == "crank: web")
    t = frame_traces(spec, 40)[web]
    X = lk.body_poses(model, res.q[40])["crank"]
    assert np.allclose(np.column_stack([t["x"], t["y"]]), (outline.points @ X[0].T + X[1])[:, :2], atol=1e-12)
    m = next(i for i, t in enumerate(spec["traces"]) if t.get("meta") == "m1")
    style = next(s for s in spec["styles"] if s["trace"] == m)
    assert style["text"][5] == "m1: unsolved" and style["dash"][5] == "dot"
    assert style["text"][6].startswith("m1: ") and style["dash"][6] == "solid"
    assert "drawing note" in out.notes
    assert "rocker torque 1 N m" in out.scene.caption(3)


def test_bad_input_is_refused_with_a_clear_error(four_bar_sweep, tmp_path):
    model, _, res = four_bar_sweep
    with pytest.raises(lk.ModelError, match="expected a configuration of shape"):
        lk.view(model, np.zeros(model.nq + 1), tmp_path / "x.html")
    with pytest.raises(lk.ModelError, match="non-finite"):
        lk.view(model, np.full(model.nq, np.nan), tmp_path / "x.html")
    with pytest.raises(lk.ModelError, match="unknown bodies"):
        lk.view(model, res, tmp_path / "x.html", drawing=Drawing({"femurr": BodyShape()}))
    with pytest.raises(lk.ModelError, match="should end in .html"):
        lk.view(model, res, tmp_path / "x.png")
    with pytest.raises(lk.ModelError, match="overlay 'm' has 2 frames"):
        lk.view(model, res, tmp_path / "x.html", overlays=[LineOverlay("m", np.zeros((2, 2, 3)), [1.0, 2.0])])
    with pytest.raises(lk.ModelError, match="quantity 'f' has 3 values"):
        lk.view(model, res, tmp_path / "x.html", quantities={"f": ([1.0, 2.0, 3.0], "N")})
    with pytest.raises(lk.ModelError, match="unknown points"):
        lk.view(model, res, tmp_path / "x.html", paths=["nowhere"])
    with pytest.raises(lk.ModelError, match="unknown higher pairs"):
        lk.view(model, res, tmp_path / "x.html", drawing=Drawing(replaces_pairs=("contact",)))
    with pytest.raises(lk.ModelError, match="caption_elements names unknown"):
        lk.view(model, res, tmp_path / "x.html", caption_elements=["spring"])
    with pytest.raises(lk.ModelError, match="expected a .gif or .mp4"):
        lk.view(model, res.q[:3], tmp_path / "x.html", gif=tmp_path / "x.avi")
    from linkage.views.animation import find_ffmpeg
    if find_ffmpeg() is None:
        with pytest.raises(lk.SolverNotFoundError, match="ffmpeg"):
            lk.view(model, res.q[:3], tmp_path / "x.html", gif=tmp_path / "x.mp4")
    assert not (tmp_path / "x.html").exists() or (tmp_path / "x.html").stat().st_size > 0


def test_gif_has_one_frame_per_page_frame_and_is_not_blank(four_bar_sweep, tmp_path):
    from PIL import Image
    model, _, res = four_bar_sweep
    out = lk.view(model, res.q[::30], tmp_path / "fb.html", gif=tmp_path / "fb.gif")
    with Image.open(tmp_path / "fb.gif") as im:
        assert im.n_frames == out.frames == len(res.q[::30])
        im.seek(3)
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    coloured = np.abs(rgb - rgb[0, 0]).max(axis=2) > 60
    assert coloured.mean() > 0.005


def test_mp4_decodes_to_the_frames_of_the_gif(four_bar_sweep, tmp_path):
    """The MP4 (ffmpeg on the PATH or the 'video' extra's, libx264) decodes, with the same ffmpeg,
    to one frame per page frame, each within a few grey levels of the same frame of the GIF (two
    lossy encodings of the same drawings: 128-colour palette, yuv420p)."""
    import subprocess
    from PIL import Image
    from linkage.views.animation import find_ffmpeg
    ffmpeg = find_ffmpeg()
    if ffmpeg is None:
        pytest.skip("no ffmpeg: neither on the PATH nor from imageio-ffmpeg (the 'video' extra)")
    model, _, res = four_bar_sweep
    qs = res.q[::30]
    out = lk.view(model, qs, tmp_path / "fb.html", gif=tmp_path / "fb.mp4")
    lk.view(model, qs, tmp_path / "fb2.html", gif=tmp_path / "fb.gif")
    with Image.open(tmp_path / "fb.gif") as im:
        w, h = im.size
        gif = []
        for k in range(im.n_frames):
            im.seek(k)
            gif.append(np.asarray(im.convert("RGB"), dtype=float)[: h - h % 2, : w - w % 2])
    proc = subprocess.run([ffmpeg, "-loglevel", "error", "-i", str(tmp_path / "fb.mp4"), "-f", "rawvideo",
                           "-pix_fmt", "rgb24", "-"], capture_output=True, check=True)
    h2, w2 = gif[0].shape[:2]
    mp4 = np.frombuffer(proc.stdout, dtype=np.uint8).reshape(-1, h2, w2, 3).astype(float)
    assert mp4.shape[0] == out.frames == len(qs) == len(gif)
    differences = [float(np.mean(np.abs(m - g))) for m, g in zip(mp4, gif)]
    assert max(differences) < 6.0, differences
    # and the frames differ from one another as the linkage moves (not one frame repeated)
    assert float(np.mean(np.abs(mp4[0] - mp4[len(qs) // 2]))) > 0.5


def test_cli_view_writes_the_page_and_prints_one_json_document(tmp_path, capsys):
    from arthrolab.cli import main
    from pathlib import Path
    deck = Path(__file__).resolve().parents[2] / "examples" / "decks" / "fourbar.imp"
    page = tmp_path / "deck.html"
    rc = main(["view", str(deck), "--sweep", "JA", "63.435", "123.435", "15", "--length-unit", "0.0254",
               "--html", str(page), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and doc["status"] == "converged" and doc["frames"] == 5 and doc["dims"] == 2
    assert page.stat().st_size == doc["size_bytes"]
    assert doc["sweep"]["values"] == pytest.approx([63.435, 78.435, 93.435, 108.435, 123.435])
    rc = main(["view", str(deck), "--sweep", "JA", "0", "10", "-1", "--html", str(tmp_path / "y.html"), "--json"])
    bad = json.loads(capsys.readouterr().out)
    assert rc == 2 and bad["status"] == "error" and "STEP" in bad["message"]
    rc = main(["view", str(deck), "--html", str(tmp_path / "no_such_folder" / "w.html"), "--json"])
    assert rc == 2 and "does not exist" in json.loads(capsys.readouterr().out)["message"]
    rc = main(["view", str(tmp_path / "missing.imp"), "--html", str(tmp_path / "z.html"), "--json"])
    assert rc == 2 and json.loads(capsys.readouterr().out)["status"] == "error"
    assert not (tmp_path / "y.html").exists() and not (tmp_path / "z.html").exists()
