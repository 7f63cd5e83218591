"""Animated GIF / MP4 of a view through matplotlib, drawn from the same page spec as the HTML
page (:func:`frame_traces` is the page player's placement of every trace, in Python)."""
from __future__ import annotations

import copy
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..exceptions import ModelError, SolverNotFoundError

FloatArray = NDArray[np.float64]

_DASH = {"solid": "-", "dash": "--", "dot": ":", "dashdot": "-."}
_MARKER = {"circle": "o", "circle-open": "o", "square": "s", "square-open": "s", "diamond": "D",
           "diamond-open": "D", "cross": "P", "cross-open": "P", "x": "X", "x-open": "X", "hexagon-open": "h",
           "star-open": "*", "arrow": ">"}


def _place(pose: list[float], k: int, p: tuple[float, float, float]) -> tuple[float, float, float]:
    b = 12 * k
    x, y, z = p
    return (pose[b] * x + pose[b + 1] * y + pose[b + 2] * z + pose[b + 9],
            pose[b + 3] * x + pose[b + 4] * y + pose[b + 5] * z + pose[b + 10],
            pose[b + 6] * x + pose[b + 7] * y + pose[b + 8] * z + pose[b + 11])


def frame_traces(spec: dict[str, Any], k: int) -> list[dict[str, Any]]:
    """The page's traces with their coordinates and styles at frame ``k`` (what player.js draws)."""
    if not 0 <= k < int(spec["frames"]):
        raise ModelError(f"frame {k} is outside the view's {spec['frames']} frames")
    dims = int(spec["dims"])
    traces: list[dict[str, Any]] = copy.deepcopy(spec["traces"])
    nan = float("nan")
    for d in spec["dynamic"]:
        pts: list[tuple[float, ...]] = []
        if d["kind"] == "rigid":
            pose, xyz = spec["poses"][d["body"]], d["xyz"]
            for i in range(0, len(xyz), 3):
                pts.append((nan,) * 3 if xyz[i] is None else _place(pose, k, (xyz[i], xyz[i + 1], xyz[i + 2])))
        elif d["kind"] == "refs":
            r = d["refs"]
            for i in range(0, len(r), 4):
                pts.append((nan,) * 3 if r[i] < 0 else _place(spec["poses"][int(r[i])], k, (r[i + 1], r[i + 2], r[i + 3])))
        else:
            f = d["frames"][k]
            for i in range(0, len(f), dims):
                pts.append(tuple(nan if v is None else float(v) for v in f[i:i + dims]) + (0.0,) * (3 - dims))
        arr = np.array(pts, dtype=float).reshape(-1, 3)
        for axis, name in enumerate("xyz"[:dims]):
            traces[d["trace"]][name] = arr[:, axis].tolist()
    for s in spec["styles"]:
        t = traces[s["trace"]]
        line = dict(t.get("line", {}))
        for key in ("color", "dash", "width"):
            if key in s:
                line[key] = s[key][k]
        t["line"] = line
        if "text" in s:
            t["text"] = s["text"][k]
    return traces


def _coords(trace: dict[str, Any], dims: int) -> FloatArray:
    cols = [np.array([np.nan if v is None else v for v in trace.get(a, [])], dtype=float) for a in "xyz"[:dims]]
    if not cols or cols[0].size == 0:
        return np.zeros((0, dims))
    return np.column_stack(cols)


def write_animation(spec: dict[str, Any], path: str | Path, *, fps: float | None = None, dpi: int = 100,
                    size_in: tuple[float, float] = (7.0, 5.5)) -> float:
    """Write the view as an animated GIF or an MP4 movie, by the file's suffix.

    Frames are drawn by matplotlib (Agg, the axes drawn once and the moving artists blitted onto
    them) and encoded by Pillow (GIF, one adaptive palette for the whole film) or ffmpeg (MP4).

    Parameters
    ----------
    spec : dict
        :func:`linkage.views.page.page_spec` of the scene.
    path : str or Path
        ``*.gif`` or ``*.mp4``.
    fps : float, optional
        Frames per second (default: the page's).
    dpi : int
    size_in : (float, float)
        Figure size [in].

    Returns
    -------
    float
        Wall time of the writing [s].

    Raises
    ------
    ModelError
        Unknown suffix.
    SolverNotFoundError
        MP4 asked for and no ffmpeg (:func:`find_ffmpeg`).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t0 = time.perf_counter()
    out = Path(path)
    suffix = out.suffix.lower()
    rate = float(fps if fps is not None else spec.get("fps", 20.0))
    if suffix not in (".gif", ".mp4"):
        raise ModelError(f"animation file {out.name!r}: expected a .gif or .mp4 name")
    ffmpeg = find_ffmpeg() if suffix == ".mp4" else None
    if suffix == ".mp4" and ffmpeg is None:
        raise SolverNotFoundError(f"writing {out.name}: MP4 needs ffmpeg, on the PATH or from the 'video' extra "
                                  "(pip install 'arthrolab[video]': imageio-ffmpeg); neither found; available: .gif")
    dims = int(spec["dims"])
    fig = Figure(figsize=size_in, dpi=dpi)
    canvas: Any = FigureCanvasAgg(fig)
    ax: Any = fig.add_subplot(111, projection="3d" if dims == 3 else None)
    _axes(ax, spec["layout"], dims)
    fig.suptitle(spec["title"], fontsize=10)
    label = fig.text(0.01, 0.01, "", fontsize=7, family="monospace", animated=True)
    artists = [_draw(ax, t, dims) for t in frame_traces(spec, 0)]
    moving = [a for a in artists if a is not None]
    for a in moving:
        a.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames: list[NDArray[np.uint8]] = []
    for k in range(int(spec["frames"])):
        if k:
            for artist, t in zip(artists, frame_traces(spec, k)):
                _update(artist, t, dims)
        canvas.restore_region(background)
        for a in moving:
            if dims == 3 and hasattr(a, "do_3d_projection"):
                a.do_3d_projection()
            ax.draw_artist(a)
        caption = spec["captions"][k]
        label.set_text(caption if len(caption) < 160 else caption[:157] + "...")
        label.set_color("#222222" if spec["status"][k] == "converged" else "#b00020")
        fig.draw_artist(label)
        frames.append(np.asarray(canvas.buffer_rgba())[:, :, :3].copy())
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        _write_gif(frames, out, rate)
    else:
        _write_mp4(frames, out, rate, str(ffmpeg))
    return time.perf_counter() - t0


def find_ffmpeg() -> str | None:
    """The ffmpeg executable: ``ffmpeg`` on the PATH, else the one the optional ``imageio-ffmpeg``
    package ships (the ``video`` extra), else None."""
    found = shutil.which("ffmpeg")
    if found is not None:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError:                     # installed without a binary for this platform
        return None


def _write_gif(frames: list[NDArray[np.uint8]], out: Path, fps: float) -> None:
    from PIL import Image
    picks = sorted({0, len(frames) // 2, len(frames) - 1})
    montage = Image.fromarray(np.concatenate([frames[i] for i in picks], axis=0))
    palette = montage.quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    images[0].save(out, save_all=True, append_images=images[1:], duration=int(round(1000.0 / fps)), loop=0,
                   optimize=False)


def _write_mp4(frames: list[NDArray[np.uint8]], out: Path, fps: float, ffmpeg: str) -> None:
    h, w = frames[0].shape[:2]
    h2, w2 = h - h % 2, w - w % 2                      # yuv420p needs even sizes
    cmd = [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w2}x{h2}",
           "-r", f"{fps:g}", "-i", "-", "-pix_fmt", "yuv420p", "-vcodec", "libx264", str(out)]
    proc = subprocess.run(cmd, input=b"".join(f[:h2, :w2].tobytes() for f in frames), capture_output=True)
    if proc.returncode != 0:
        raise OSError(f"ffmpeg could not write {out}: {proc.stderr.decode(errors='replace').strip()}")


def _axes(ax: Any, layout: dict[str, Any], dims: int) -> None:
    if dims == 2:
        ax.set_xlim(*layout["xaxis"]["range"])
        ax.set_ylim(*layout["yaxis"]["range"])
        ax.set_aspect("equal")
        ax.grid(True, color="#eeeeee")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        return
    sc = layout["scene"]
    ax.set_xlim(*sc["xaxis"]["range"])
    ax.set_ylim(*sc["yaxis"]["range"])
    ax.set_zlim(*sc["zaxis"]["range"])
    r = sc["aspectratio"]
    ax.set_box_aspect((r["x"], r["y"], r["z"]))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def _update(artist: Any, t: dict[str, Any], dims: int) -> None:
    """Move one artist to a trace's new coordinates and style."""
    if artist is None:
        return
    if t.get("type") == "mesh3d":
        V = _coords(t, 3)
        artist.set_verts(V[np.column_stack([t["i"], t["j"], t["k"]])])
        return
    P = _coords(t, dims)
    if P.size == 0:
        P = np.full((1, dims), np.nan)
    if dims == 2:
        artist.set_data(P[:, 0], P[:, 1])
    else:
        artist.set_data_3d(P[:, 0], P[:, 1], P[:, 2])
    line = t.get("line", {})
    if "lines" in str(t.get("mode", "lines")):
        artist.set_color(line.get("color", "#333333"))
        artist.set_linestyle(_DASH.get(str(line.get("dash", "solid")), "-"))
        artist.set_linewidth(0.75 * float(line.get("width", 2.0)))


def _draw(ax: Any, t: dict[str, Any], dims: int) -> Any:
    """A matplotlib artist for one trace (None for what an animation does not show)."""
    if t.get("type") == "mesh3d":
        if dims != 3:
            return None
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # type: ignore[import-untyped]
        V = _coords(t, 3)
        F = np.column_stack([t["i"], t["j"], t["k"]])
        return ax.add_collection3d(Poly3DCollection(V[F], facecolor=t.get("color", "#888888"), edgecolor="none",
                                                    alpha=float(t.get("opacity", 0.5))))
    P = _coords(t, dims)
    if P.size == 0:
        P = np.full((1, dims), np.nan)
    mode = str(t.get("mode", "lines"))
    line = t.get("line", {})
    kw: dict[str, Any] = {}
    if "lines" in mode:
        kw.update(color=line.get("color", "#333333"), linestyle=_DASH.get(str(line.get("dash", "solid")), "-"),
                  linewidth=0.75 * float(line.get("width", 2.0)))
    else:
        kw.update(linestyle="none")
    marker = t.get("marker", {})
    if "markers" in mode and float(np.max(np.atleast_1d(marker.get("size", 6)))) > 1:
        sym = marker.get("symbol", "circle")
        sym = sym[0] if isinstance(sym, list) else sym
        kw.update(marker=_MARKER.get(str(sym), "o"), markersize=4 if dims == 3 else 6,
                  markerfacecolor="none" if str(sym).endswith("open") else marker.get("color", "#222222"),
                  markeredgecolor=marker.get("color", "#222222"))
        if "lines" not in mode:
            kw["color"] = marker.get("color", "#222222")
    elif "lines" not in mode:
        return None
    if dims == 2:
        return ax.plot(P[:, 0], P[:, 1], **kw)[0]
    return ax.plot(P[:, 0], P[:, 1], P[:, 2], **kw)[0]


__all__ = ["frame_traces", "write_animation"]
