"""The pages of ``arthrolab demo`` (:func:`linkage.view`): the four-bar sweep, the IMP knee and
the 2D-knee pulse, each a self-contained HTML page. Each page runs its own analysis (the same
cases as the demo's figures), so that a page and its numbers always belong together."""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

import linkage as lk

FloatArray = NDArray[np.float64]

#: The demo's four-bar (link lengths a, b, c, d [m], crank at 0.6 rad) and its full-turn sweep.
FOUR_BAR = (0.15, 0.45, 0.35, 0.50)
FOUR_BAR_CRANK0 = 0.6
FOUR_BAR_POINTS = 361


@dataclass(frozen=True)
class DemoPage:
    """One page: the view, the model drawn, the configurations of the analysis (one row per
    state, in the order of ``result.steps``) and the wall times [s] of the analysis and the page."""

    name: str
    result: lk.ViewResult
    model: lk.Model
    states_q: FloatArray
    analysis_time_s: float

    @property
    def path(self) -> Path:
        assert self.result.path is not None
        return self.result.path

    @property
    def frames(self) -> int:
        return self.result.frames

    @property
    def steps(self) -> NDArray[np.int64]:
        return self.result.steps

    @property
    def scene(self) -> Any:
        return self.result.scene

    @property
    def page_time_s(self) -> float:
        return self.result.scene_time_s + self.result.write_time_s

    def summary(self) -> dict[str, Any]:
        return {"page": self.path.name, "frames": self.frames, "size_bytes": self.result.size_bytes,
                "analysis_time_s": self.analysis_time_s, "page_time_s": self.page_time_s,
                "frame_status": self.result.as_dict()["frame_status"], "notes": list(self.result.notes)}


def four_bar_page(out: Path) -> DemoPage:
    """The demo's four-bar, swept through a full turn of the crank."""
    from linkage import mechanisms as M
    t0 = time.perf_counter()
    model = M.four_bar(*FOUR_BAR, crank=FOUR_BAR_CRANK0).compile()
    res = lk.sweep(model, "A", FOUR_BAR_CRANK0 + np.linspace(0.0, 2.0 * np.pi, FOUR_BAR_POINTS))
    t1 = time.perf_counter()
    page = lk.view(model, res, out / "four_bar_sweep.html",
                   title="Four-bar crank-rocker (a, b, c, d = 0.15, 0.45, 0.35, 0.50 m): full-turn sweep")
    return DemoPage("four_bar", page, model, np.asarray(res.q), t1 - t0)


def imp_knee_page(out: Path) -> DemoPage:
    """The IMP knee of seed 003, tension-only flexible model, design position and equilibrium."""
    from knee_models import imp_knee, views
    t0 = time.perf_counter()
    fl = imp_knee.flexible_analysis(tension_only=True)
    t1 = time.perf_counter()
    page = views.imp_knee_page(out / "imp_knee.html", analysis=fl)
    model = lk.compile_linkage(imp_knee.flexible_linkage(stiffness_lbf_per_in=fl.stiffness_lbf_per_in,
                                                         tension_only=True))
    return DemoPage("imp_knee", page, model, np.vstack([model.design_q, fl.q]), t1 - t0)


def knee_pulse_page(out: Path) -> DemoPage:
    """The demo's 2D-knee pulse (the case of :func:`knee_models.figures_2d.demo_pulse`)."""
    from knee_models import pulse_2d, views
    t0 = time.perf_counter()
    resp = pulse_2d.pulse_response(amplitude_N=100.0, duration_s=0.05, t_end_s=0.08, method="mde",
                                   integrator="rk4", dt_s=5e-4)
    t1 = time.perf_counter()
    page = views.pulse_page(resp, out / "knee_pulse.html")
    assert resp.simulation is not None and resp.simulation.model is not None
    return DemoPage("knee_pulse", page, resp.simulation.model, np.asarray(resp.simulation.q), t1 - t0)


PAGES: dict[str, Callable[[Path], DemoPage]] = {
    "four_bar": four_bar_page, "imp_knee": imp_knee_page, "knee_pulse": knee_pulse_page}


def write_pages(out_dir: str | Path) -> dict[str, DemoPage]:
    """Write every demo page into ``out_dir``; the knee pages only where ``knee_models`` is present."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pages: dict[str, DemoPage] = {}
    for name, make in PAGES.items():
        try:
            pages[name] = make(out)
        except ModuleNotFoundError as exc:
            if exc.name != "knee_models":
                raise
    return pages


__all__ = ["DemoPage", "write_pages", "four_bar_page", "imp_knee_page", "knee_pulse_page", "PAGES"]
