"""Screenshots of the demo pages for the README (run by hand: ``python docs/screenshots.py [NAME ...]``,
default all; needs Chromium, see tests/chromium.py). Writes docs/view_*.png."""
from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import numpy as np  # noqa: E402
from chromium import Chromium, find_chromium  # noqa: E402

from arthrolab import demo_views  # noqa: E402

#: Page -> (frame shown, None: the frame of the largest total element tension; screenshot name).
SHOTS = {"four_bar": (40, "view_four_bar_sweep.png"), "imp_knee": (1, "view_imp_knee.png"),
         "knee_pulse": (None, "view_knee_pulse.png"), "gait": (20, "view_gait_loads.png"),
         "knee_3d": (10, "view_knee_3d_pulse.png")}
#: Pages shown zoomed onto their ligaments (the 3D knee: its leg reaches 0.24 m below the joint).
ZOOM_TO_ELEMENTS = ("knee_3d",)


def _zoom_to_elements(scene: Any, frame: int, pad: float = 0.004) -> dict[str, Any]:
    """Plotly relayout of a 3D page onto the box of its two-point elements at ``frame``."""
    P = np.vstack([np.vstack([scene.to_world(e.body_a, e.p_a, frame), scene.to_world(e.body_b, e.p_b, frame)])
                   for e in scene.elements])
    lo, hi = P.min(axis=0) - pad, P.max(axis=0) + pad
    ratio = 1.6 * (hi - lo) / float(np.max(hi - lo))
    out: dict[str, Any] = {f"scene.{a}axis.range": [float(lo[i]), float(hi[i])] for i, a in enumerate("xyz")}
    out["scene.aspectratio"] = dict(zip("xyz", map(float, ratio)))
    return out


def main() -> None:
    exe = find_chromium()
    if exe is None:
        sys.exit("no Chromium found (apt-get install -y chromium)")
    with tempfile.TemporaryDirectory() as tmp, Chromium(exe, width=1100, height=820) as browser:
        wanted = set(sys.argv[1:]) or set(SHOTS)
        pages: dict[str, Any] = {}
        if wanted & {"four_bar", "imp_knee", "knee_pulse"}:
            pages.update(demo_views.write_pages(tmp))
        if "gait" in wanted:
            from lowerlimb.loads import run_gait_loads
            from lowerlimb.views import gait_page
            pages["gait"] = gait_page(run_gait_loads(case="III", figures=False), Path(tmp) / "gait.html")
        if "knee_3d" in wanted:
            from knee_models import knee_3d as k3
            from knee_models.views import pulse_3d_page
            resp = k3.pulse_response_3d(pulse=k3.Pulse("varus", 10.0, 0.02), dt_s=2e-3, t_end_s=0.04)
            pages["knee_3d"] = pulse_3d_page(resp, Path(tmp) / "knee_3d_pulse.html")
        for name, (frame, png) in SHOTS.items():
            if name not in wanted:
                continue
            if frame is None:
                frame = int(np.argmax(np.nansum(pages[name].scene.tension, axis=1)))
            browser.open(pages[name].path)
            zoom = (f".then(() => Plotly.relayout(window.arthrolabView.plot, "
                    f"{json.dumps(_zoom_to_elements(pages[name].scene, frame))}))" if name in ZOOM_TO_ELEMENTS else "")
            browser.evaluate(f"window.arthrolabView.ready.then(() => window.arthrolabView.show({frame}))"
                             f"{zoom}.then(() => true)")
            if browser.errors:
                sys.exit(f"{name}: {browser.errors}")
            (HERE / png).write_bytes(browser.screenshot())
            print(HERE / png)


if __name__ == "__main__":
    main()
