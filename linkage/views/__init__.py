"""Views of a linkage in motion: a self-contained HTML page (plotly.js embedded, works offline)
and an animated GIF / MP4 (matplotlib).

>>> res = lk.sweep(model, "A", angles)
>>> lk.view(model, res, "four_bar.html", gif="four_bar.gif")      # doctest: +SKIP
ViewResult(path=PosixPath('four_bar.html'), frames=73, ...)

Bodies are drawn as lines through their joints and points (or with a model's own drawing
data, :mod:`linkage.views.drawing`), joints as markers with their axes, springs and ligaments as
lines coloured by tension (slack dashed), contacts as points with their normals, higher-pair
curves and surfaces as lines and meshes, and the ground frame. Every position drawn comes from
the analysis' configurations through the model's forward kinematics.
"""
from __future__ import annotations

import dataclasses
import html as _html
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import Model
from ..exceptions import ModelError
from .drawing import (ArrowOverlay, BodyShape, Drawing, LineOverlay, Mesh, Polyline, SupportsDrawing, grid_mesh,
                      outline_polylines, surface_mesh)
from .scene import CLOSED_TOL, Scene, build_scene

#: The four-bar sweep page must stay under this size (issue 17) and so must every page we write
#: by default; plotly.js alone is about 4.7 MB.
PAGE_BUDGET_BYTES = 8 * 1024 * 1024


@dataclass(frozen=True)
class ViewResult:
    """A written view.

    Attributes
    ----------
    path : Path or None
        The HTML page (None when only the text was asked for).
    frames : int
        Frames drawn.
    steps : ndarray of int, shape (frames,)
        Index in the given states of each frame (states beyond ``max_frames`` are thinned).
    dims : int
        2 or 3.
    size_bytes : int
        Size of the page [bytes].
    scene_time_s, write_time_s : float
        Wall time to compute the scene (kinematics, tensions, contacts) and to render and write
        the page [s].
    gif_path : Path or None
        The animation, when one was asked for; ``gif_time_s`` its wall time [s].
    frame_status : tuple of str
        Each frame's status ("converged", "not closed", or the analysis' status).
    notes : tuple of str
        Page-level notes (a sweep that stopped, a failed simulation).
    html : str
        The page text (also what a notebook shows inline).
    scene : Scene
        The numbers drawn.
    """

    path: Path | None
    frames: int
    steps: NDArray[np.int64] = field(repr=False)
    dims: int
    size_bytes: int
    scene_time_s: float
    write_time_s: float
    gif_path: Path | None
    gif_time_s: float
    frame_status: tuple[str, ...] = field(repr=False)
    notes: tuple[str, ...] = field(repr=False)
    html: str = field(repr=False)
    scene: Scene = field(repr=False)

    @property
    def all_converged(self) -> bool:
        """True when every frame drawn is a converged, closed configuration."""
        return all(s == "converged" for s in self.frame_status)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        counts: dict[str, int] = {}
        for s in self.frame_status:
            counts[s] = counts.get(s, 0) + 1
        return {"html": None if self.path is None else str(self.path),
                "gif": None if self.gif_path is None else str(self.gif_path),
                "frames": self.frames, "dims": self.dims, "size_bytes": self.size_bytes,
                "scene_time_s": self.scene_time_s, "write_time_s": self.write_time_s,
                "gif_time_s": self.gif_time_s if self.gif_path is not None else None,
                "frame_status": counts, "notes": list(self.notes)}

    def _repr_html_(self) -> str:
        return (f"<iframe srcdoc=\"{_html.escape(self.html, quote=True)}\" "
                "style=\"width:100%;height:640px;border:1px solid #ddd\"></iframe>")


def _default_up(model: Model) -> tuple[float, float, float] | None:
    g = np.asarray(model.linkage.gravity, dtype=float)
    n = float(np.linalg.norm(g))
    if n == 0.0:
        return None
    up = -g / n
    return float(up[0]), float(up[1]), float(up[2])


def view(model: Model, states: Any, path: str | Path | None = None, *, gif: str | Path | None = None,
         drawing: Drawing | SupportsDrawing | None = None,
         overlays: Sequence[LineOverlay | ArrowOverlay] = (),
         quantities: Mapping[str, tuple[ArrayLike, str]] | None = None, title: str | None = None,
         max_frames: int = 400, fps: float = 20.0, up: tuple[float, float, float] | None = None,
         dims: int | None = None, paths: Sequence[str] | None = None, labels: Sequence[str] | None = None,
         frame_status: Sequence[str] | None = None, notes: Sequence[str] = (),
         caption_elements: Sequence[str] | None = None) -> ViewResult:
    """Draw ``model`` at ``states`` as an HTML page (and optionally an animated GIF / MP4).

    Parameters
    ----------
    model : Model
    states : ndarray, shape (nq,) or (n, nq); SweepResult; SimulationResult; ClosureResult
        The configurations to draw, one frame each (a sweep's input or a simulation's time runs
        on the slider).
    path : str or Path, optional
        Where to write the page (``*.html``); None keeps the page text in the result only.
    gif : str or Path, optional
        Also write an animation (``*.gif``, or ``*.mp4`` with ffmpeg: on the PATH or from the ``video`` extra).
    drawing : Drawing or SupportsDrawing, optional
        The model's own body drawings (body coordinates).
    overlays : sequence of LineOverlay / ArrowOverlay
        Per-frame world geometry (muscles, a ground reaction), one entry per state.
    quantities : mapping of name to (values, unit), optional
        Extra per-state numbers for the caption.
    title : str, optional
        Default: the model's name.
    max_frames : int
        States beyond this many are thinned evenly; ``ViewResult.steps`` maps frames to states.
    fps : float
        Playback rate of the page and the animation [frames/s].
    up : (float, float, float), optional
        The 3D camera's up direction (default: against gravity, else +z).
    dims : {2, 3}, optional
        Force a 2D or 3D view (default: 2D for planar mechanisms).
    paths : sequence of str, optional
        Named points whose loci are drawn (default: points on moving bodies that no force
        element uses, e.g. a coupler point; ``()`` for none).
    labels : sequence of str, optional
        One slider label per state (default: the time, the swept input or the frame number).
    frame_status : sequence of str, optional
        One status per state from the caller's analysis (shown in the caption, red unless
        "converged").
    notes : sequence of str
        Extra notes shown above the plot.
    caption_elements : sequence of str, optional
        The springs / ligaments / dampers the caption names (default: all; a model with many
        bundles names a few and reports the rest as ``quantities``; every one keeps its hover).

    Returns
    -------
    ViewResult

    Raises
    ------
    ModelError
        States, overlays or quantities of the wrong shape; a page that would exceed
        :data:`PAGE_BUDGET_BYTES`; an animation name that is not .gif / .mp4.
    SolverNotFoundError
        MP4 asked for without ffmpeg.
    OSError
        The page or the animation cannot be written.
    """
    from .page import page_spec, plotly_js, render_page

    if not isinstance(model, Model):
        raise ModelError(f"view: model must be a compiled linkage.Model, got {type(model).__name__}")
    if not np.isfinite(fps) or fps <= 0:
        raise ModelError(f"view: fps must be positive, got {fps!r}")
    if path is not None and Path(path).suffix.lower() not in (".html", ".htm"):
        raise ModelError(f"view: the page name {str(path)!r} should end in .html")
    t0 = time.perf_counter()
    scene = build_scene(model, states, drawing=drawing, overlays=overlays, quantities=quantities, title=title,
                        max_frames=max_frames, dims=dims, paths=paths, labels=labels,
                        frame_status=frame_status, caption_elements=caption_elements)
    if notes:
        scene = dataclasses.replace(scene, notes=scene.notes + tuple(notes))
    t1 = time.perf_counter()
    spec = page_spec(scene, up=up if up is not None else _default_up(model), fps=fps)
    text = render_page(spec, plotly_js())
    data = text.encode("utf-8")
    if len(data) > PAGE_BUDGET_BYTES:
        raise ModelError(f"view: the page would be {len(data) / 2**20:.1f} MB, over the {PAGE_BUDGET_BYTES / 2**20:.0f} MB "
                         f"budget; lower max_frames (now {max_frames}) or draw fewer overlays")
    out: Path | None = None
    if path is not None:
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(data)
    t2 = time.perf_counter()
    gif_path: Path | None = None
    gif_time = 0.0
    if gif is not None:
        from .animation import write_animation
        gif_path = Path(gif)
        gif_time = write_animation(spec, gif_path, fps=fps)
    return ViewResult(out, scene.n_frames, scene.steps, scene.dims, len(data), t1 - t0, t2 - t1, gif_path, gif_time,
                      scene.status, scene.notes, text, scene)


__all__ = ["view", "ViewResult", "Scene", "build_scene", "Drawing", "BodyShape", "Polyline", "Mesh",
           "LineOverlay", "ArrowOverlay", "SupportsDrawing", "outline_polylines", "grid_mesh", "surface_mesh", "CLOSED_TOL",
           "PAGE_BUDGET_BYTES"]
