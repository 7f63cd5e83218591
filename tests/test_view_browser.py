"""The pages of linkage.view in a real headless browser (Chromium from the system package manager,
driven over its DevTools pipe: tests/chromium.py): each page loads without a script error, draws
something where the plot is, and the joints it draws at frame k are the analysis' at step k.

Skips when no Chromium can be found, except on CI (``CI`` set), where a missing browser fails:
``.ci/run`` installs it.
"""
from __future__ import annotations

import io
import os

import numpy as np
import pytest

import linkage as lk
from linkage import mechanisms as M

from chromium import Chromium, find_chromium  # type: ignore[import-not-found]
from viewcheck import joint_world  # type: ignore[import-not-found]

CHROMIUM = find_chromium()
if CHROMIUM is None:
    if os.environ.get("CI"):
        raise RuntimeError("CI must run the browser tests: no Chromium found (.ci/run installs the 'chromium' package)")
    pytest.skip("no Chromium / Chrome on this machine (apt-get install -y chromium; or set ARTHROLAB_CHROMIUM)",
                allow_module_level=True)

#: A pixel counts as drawn when one colour channel differs by more than this between the page and
#: the same page with its traces hidden.
INK_THRESHOLD = 80
#: Fraction of the plot area that must be drawn for a page to count as not blank.
MIN_INK_FRACTION = 0.003


@pytest.fixture(scope="module")
def browser():
    with Chromium(CHROMIUM) as c:
        yield c


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """The demo's pages (four-bar sweep, IMP knee, 2D knee pulse) and their analyses."""
    from arthrolab import demo_views
    out = tmp_path_factory.mktemp("pages")
    return demo_views.write_pages(out)


def _load(browser, path):
    browser.open(path)
    browser.evaluate("window.arthrolabView.ready.then(() => true)")
    return browser.evaluate("window.arthrolabView.frames")


def _png(browser):
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(browser.screenshot())).convert("RGB"), dtype=int)


def _ink_fraction(browser):
    """Fraction of the plotting area that the traces draw: the page as shown against the same
    page with every trace hidden (axes, grid and tick labels cancel out)."""
    rect = browser.evaluate("(() => { const p = document.querySelector('#plot .nsewdrag')"
                            " || document.querySelector('#plot #scene');"
                            " const r = p.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; })()")
    shown = _png(browser)
    browser.evaluate("Plotly.restyle(window.arthrolabView.plot, {visible: false}).then(() => true)")
    hidden = _png(browser)
    browser.evaluate("Plotly.restyle(window.arthrolabView.plot, {visible: true}).then(() => true)")
    x, y, w, h = (int(round(v)) for v in rect)
    diff = np.abs(shown - hidden)[max(y, 0):y + h, max(x, 0):x + w].max(axis=2)
    return float((diff > INK_THRESHOLD).mean()), shown


def _drawn_joints(browser, k, role="joints"):
    """The names and plotted coordinates of the page's joints (or, ``role="points"``, its named
    points) at frame k, as the browser drew them."""
    return browser.evaluate(
        f"window.arthrolabView.show({k}).then(() => {{ const v = window.arthrolabView;"
        f" const t = v.plot.data[v.spec.roles.{role}];"
        f" return {{names: v.spec.{role}, x: t.x, y: t.y, z: t.z || null}}; }})")


@pytest.fixture(scope="module")
def knee_3d(tmp_path_factory):
    """The 3D knee's page (not a demo page): a varus pulse that opens the medial compartment."""
    from knee_models import knee_3d as k3
    from knee_models import views
    resp = k3.pulse_response_3d(pulse=k3.Pulse("varus", 10.0, 0.02), dt_s=2e-3, t_end_s=0.04, backend="python")
    return resp, views.pulse_3d_page(resp, tmp_path_factory.mktemp("knee3d") / "knee_3d_pulse.html")


def test_knee_3d_page_loads_draws_and_places_joints_and_points_as_the_run(browser, knee_3d):
    resp, page = knee_3d
    frames = _load(browser, page.path)
    assert frames == page.frames
    ink, _ = _ink_fraction(browser)
    assert browser.errors == [], browser.errors
    assert ink > MIN_INK_FRACTION, f"knee_3d: only {ink:.4%} of the plot area is drawn"
    model = resp.simulation.model
    worst = 0.0
    for k in sorted({0, 1, frames // 2, frames - 1}):
        q = resp.q[page.steps[k]]
        for role, truth in (("joints", joint_world(model, q)), ("points", lk.point_positions(model, q))):
            got = _drawn_joints(browser, k, role)
            for i, name in enumerate(got["names"]):
                drawn = np.array([got["x"][i], got["y"][i], got["z"][i]])
                worst = max(worst, float(np.max(np.abs(drawn - truth[name]))))
    assert worst < 1e-9, f"knee_3d: drawn joints / points differ from the run by {worst:.3e} m"


@pytest.mark.parametrize("name", ["four_bar", "imp_knee", "knee_pulse"])
def test_demo_page_loads_without_script_errors_and_is_not_blank(browser, pages, name):
    page = pages[name]
    frames = _load(browser, page.path)
    assert frames == page.frames
    last = browser.evaluate(f"window.arthrolabView.show({frames - 1}).then(() => document.getElementById('caption').textContent)")
    assert last == page.scene.caption(frames - 1)
    ink, _ = _ink_fraction(browser)
    assert browser.errors == [], browser.errors
    assert ink > MIN_INK_FRACTION, f"{name}: only {ink:.4%} of the plot area is drawn"


def test_blank_page_is_judged_blank(browser, tmp_path):
    """The ink measure can fail: an empty plot (axes only) stays under the threshold."""
    model = M.four_bar().compile()
    res = lk.view(model, lk.close_loops(model).q, tmp_path / "blank.html")
    text = res.html.replace("window.arthrolabView = {", "traces.length = 0; spec.dynamic = []; spec.styles = [];"
                                                       " window.arthrolabView = {")
    (tmp_path / "blank.html").write_text(text)
    _load(browser, tmp_path / "blank.html")
    ink, _ = _ink_fraction(browser)
    assert browser.errors == []
    assert ink < MIN_INK_FRACTION


@pytest.mark.parametrize("name", ["four_bar", "knee_pulse"])
def test_drawn_joints_at_frame_k_are_the_analysis_positions_at_step_k(browser, pages, name):
    page = pages[name]
    _load(browser, page.path)
    worst = 0.0
    frames = sorted({0, 1, page.frames // 3, page.frames // 2, page.frames - 1})
    for k in frames:
        got = _drawn_joints(browser, k)
        truth = joint_world(page.model, page.states_q[page.steps[k]])
        for i, joint in enumerate(got["names"]):
            drawn = [got["x"][i], got["y"][i]] + ([got["z"][i]] if got["z"] else [])
            worst = max(worst, float(np.max(np.abs(np.array(drawn) - truth[joint][:len(drawn)]))))
    assert worst < 1e-9, f"{name}: drawn joints differ from the analysis by {worst:.3e} m"
