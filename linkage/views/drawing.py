"""Drawing data: what a model may add to the generic view of its linkage.

The generic view draws every body as lines through its joints and points. A model that knows
more (a femoral profile, a tibial plateau, a bone outline) describes it per body, in body
coordinates, with :class:`BodyShape`; quantities that are not part of the linkage (muscle lines of
action, a ground reaction) come per frame, in world coordinates, as overlays. A model hands these
to :func:`linkage.view` directly (``drawing=``, ``overlays=``) or implements
:class:`SupportsDrawing` (a ``view_drawing()`` method returning a :class:`Drawing`).
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import ModelError, SurfaceDomainError

FloatArray = NDArray[np.float64]


def _set_read_only(obj: object, **arrays: NDArray[Any]) -> None:
    """Set the fields of the frozen dataclass ``obj`` to ``arrays``, each made read-only."""
    for name, arr in arrays.items():
        arr.setflags(write=False)
        object.__setattr__(obj, name, arr)


def _points(value: ArrayLike, what: str, *, min_points: int = 1) -> FloatArray:
    arr = np.array(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or arr.shape[0] < min_points:
        raise ModelError(f"{what}: expected an array of shape (m, 3) (or (m, 2)) with m >= {min_points}, "
                         f"got shape {arr.shape}")
    if arr.shape[1] == 2:
        arr = np.column_stack([arr, np.zeros(len(arr))])
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{what}: coordinates must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Polyline:
    """A line through ``points`` (m, 3) [m] in body coordinates ((m, 2) means z = 0);
    ``closed`` joins the last point to the first. ``color`` is any CSS colour (None: the body's);
    ``dash`` one of "solid", "dash", "dot"."""

    points: FloatArray
    closed: bool = False
    name: str = ""
    color: str | None = None
    width: float = 2.0
    dash: str = "solid"

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", _points(self.points, f"polyline {self.name!r}", min_points=2))
        if self.dash not in ("solid", "dash", "dot"):
            raise ModelError(f"polyline {self.name!r}: dash must be 'solid', 'dash' or 'dot', got {self.dash!r}")


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: ``vertices`` (m, 3) [m] in body coordinates, ``faces`` (k, 3) vertex
    indices. Drawn as a surface in 3D views (2D views draw polylines only)."""

    vertices: FloatArray
    faces: NDArray[np.int64]
    name: str = ""
    color: str | None = None
    opacity: float = 0.5

    def __post_init__(self) -> None:
        v = _points(self.vertices, f"mesh {self.name!r}", min_points=3)
        f = np.array(self.faces, dtype=np.int64)
        if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1:
            raise ModelError(f"mesh {self.name!r}: faces must have shape (k, 3), got {f.shape}")
        if f.min() < 0 or f.max() >= len(v):
            raise ModelError(f"mesh {self.name!r}: face indices must lie in [0, {len(v) - 1}]")
        if not 0.0 < self.opacity <= 1.0:
            raise ModelError(f"mesh {self.name!r}: opacity must be in (0, 1], got {self.opacity!r}")
        _set_read_only(self, vertices=v, faces=f)


@dataclass(frozen=True)
class BodyShape:
    """A body's own drawing in body coordinates. With ``replaces_outline`` the generic lines
    through the body's joints and points are not drawn (the joints themselves still are)."""

    polylines: tuple[Polyline, ...] = ()
    meshes: tuple[Mesh, ...] = ()
    color: str | None = None
    replaces_outline: bool = False


@dataclass(frozen=True)
class LineOverlay:
    """A line of action given per frame in world coordinates, e.g. a muscle.

    points : ndarray, shape (n_frames, m, 3) [m]
        The path (origin, via points, insertion) at each frame.
    value : ndarray, shape (n_frames,)
        The quantity the line shows (a force [N]); NaN where it is unknown (an unsolved frame):
        such a frame draws the line grey and dotted and its hover says "unsolved".
    """

    name: str
    points: FloatArray
    value: FloatArray
    unit: str = "N"
    group: str = "muscles"

    def __post_init__(self) -> None:
        p = np.array(self.points, dtype=float)
        if p.ndim != 3 or p.shape[2] != 3 or p.shape[1] < 2:
            raise ModelError(f"overlay {self.name!r}: points must have shape (n_frames, m >= 2, 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ModelError(f"overlay {self.name!r}: points must be finite")
        v = np.array(self.value, dtype=float).reshape(-1)
        if v.shape != (p.shape[0],):
            raise ModelError(f"overlay {self.name!r}: value needs one entry per frame ({p.shape[0]}), got {v.shape}")
        _set_read_only(self, points=p, value=v)


@dataclass(frozen=True)
class ArrowOverlay:
    """A vector drawn per frame from ``origin`` (n_frames, 3) [m], e.g. the ground reaction at the
    centre of pressure: ``vector`` (n_frames, 3) in its own unit, drawn ``scale`` metres per unit.
    A frame with a NaN vector (no contact, unknown) draws nothing and says so in the hover."""

    name: str
    origin: FloatArray
    vector: FloatArray
    scale: float
    unit: str = "N"
    color: str = "#d62728"

    def __post_init__(self) -> None:
        o = np.array(self.origin, dtype=float)
        v = np.array(self.vector, dtype=float)
        if o.ndim != 2 or o.shape[1] != 3 or v.shape != o.shape:
            raise ModelError(f"arrow {self.name!r}: origin and vector must both have shape (n_frames, 3), "
                             f"got {o.shape} and {v.shape}")
        if not np.isfinite(self.scale) or self.scale <= 0:
            raise ModelError(f"arrow {self.name!r}: scale must be positive, got {self.scale!r}")
        _set_read_only(self, origin=o, vector=v)


@dataclass(frozen=True)
class Drawing:
    """Per-body drawing data (body name -> :class:`BodyShape`) and the notes a page shows.
    ``replaces_pairs`` names higher pairs whose surfaces the bodies' own meshes or polylines draw:
    the view leaves out its generic sampling of them (their contact points and normals stay)."""

    bodies: Mapping[str, BodyShape] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    replaces_pairs: tuple[str, ...] = ()


@runtime_checkable
class SupportsDrawing(Protocol):
    """Anything that can describe its bodies for :func:`linkage.view`."""

    def view_drawing(self) -> Drawing: ...


def outline_polylines(points: ArrayLike, *, name: str = "") -> tuple[Polyline, ...]:
    """Polylines through a body's attachment points (m, 3) [m]: a segment for two (or for collinear
    ones), a triangle for three, the shortest tree of segments joining them for more."""
    P = np.unique(np.array(points, dtype=float).reshape(-1, 3), axis=0)
    if len(P) < 2:
        return ()
    if len(P) == 2:
        return (Polyline(P, name=name),)
    c = P.mean(axis=0)
    _, sv, Vt = np.linalg.svd(P - c)
    span = max(float(sv[0]), 1e-12)
    if sv[1] < 1e-6 * span:                        # collinear: one segment end to end
        order = np.argsort((P - c) @ Vt[0])
        return (Polyline(P[order[[0, -1]]], name=name),)
    if len(P) == 3:
        return (Polyline(P, closed=True, name=name),)
    return tuple(Polyline(P[[a, b]], name=name) for a, b in _spanning_edges(P))


def _spanning_edges(P: FloatArray) -> list[tuple[int, int]]:
    """Edges of the Euclidean minimum spanning tree of the points (Prim)."""
    n = len(P)
    D = np.linalg.norm(P[:, None, :] - P[None, :, :], axis=2)
    inside = np.zeros(n, dtype=bool)
    inside[0] = True
    best = D[0].copy()
    parent = np.zeros(n, dtype=int)
    edges = []
    for _ in range(n - 1):
        cand = np.where(inside, np.inf, best)
        k = int(np.argmin(cand))
        edges.append((int(parent[k]), k))
        inside[k] = True
        closer = D[k] < best
        parent[closer] = k
        best = np.minimum(best, D[k])
    return edges


def grid_mesh(x: Sequence[float], z: Sequence[float], height: FloatArray, *, name: str = "",
              color: str | None = None, opacity: float = 0.5) -> Mesh:
    """Mesh of a surface y = height[i, j] over the grid x[i], z[j] [m] (body or surface frame)."""
    xs, zs = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    H = np.asarray(height, dtype=float)
    if H.shape != (len(xs), len(zs)):
        raise ModelError(f"grid mesh {name!r}: height must have shape ({len(xs)}, {len(zs)}), got {H.shape}")
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    V = np.column_stack([X.ravel(), H.ravel(), Z.ravel()])
    nx, nz = len(xs), len(zs)
    idx = np.arange(nx * nz).reshape(nx, nz)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    F = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return Mesh(V, F, name=name, color=color, opacity=opacity)


def surface_mesh(surface: Any, x: Sequence[float], z: Sequence[float], *, rotation: ArrayLike | None = None,
                 translation: ArrayLike | None = None, name: str = "", color: str | None = None,
                 opacity: float = 0.5) -> Mesh | None:
    """Mesh of a two-parameter surface of :mod:`linkage.surfaces` sampled at its parameters
    (x[i], z[j]) [m], its points ``surface.evaluate((x, z)).r`` placed in body coordinates by
    ``rotation`` (3, 3) and ``translation`` (3,) [m] (the surface's frame in the body; default
    identity). Grid points off the surface's domain are left out with the cells that use them;
    None when no cell is left."""
    xs, zs = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float)
    p = np.zeros(3) if translation is None else np.asarray(translation, dtype=float)
    V = np.full((len(xs), len(zs), 3), np.nan)      # NaN marks a grid point off the domain
    for i, xi in enumerate(xs):
        for k, zk in enumerate(zs):
            with contextlib.suppress(SurfaceDomainError):
                V[i, k] = surface.evaluate(np.array([xi, zk])).r
    ok = np.all(np.isfinite(V), axis=2).ravel()
    idx = np.arange(len(xs) * len(zs)).reshape(len(xs), len(zs))
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    cells = ok[a] & ok[b] & ok[c] & ok[d]
    if not cells.any():
        return None
    a, b, c, d = a[cells], b[cells], c[cells], d[cells]
    used = np.unique(np.concatenate([a, b, c, d]))
    renumber = np.full(len(ok), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    F = renumber[np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])]
    return Mesh(V.reshape(-1, 3)[used] @ R.T + p, F, name=name, color=color, opacity=opacity)


__all__ = ["Polyline", "Mesh", "BodyShape", "LineOverlay", "ArrowOverlay", "Drawing", "SupportsDrawing",
           "outline_polylines", "grid_mesh", "surface_mesh"]
