"""What a view shows, as numbers: the static geometry of a linkage in body coordinates and, per
frame, the body poses, element tensions, contact points and the caption. The page writer and the
animation writer both draw a :class:`Scene`; neither computes any kinematics of its own.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import Model
from ..constraints import body_poses, constraint_residual, joint_values, scaled
from ..exceptions import ModelError, SurfaceDomainError
from ..loads import evaluate_loads
from ..model import JointType
from .drawing import (ArrowOverlay, BodyShape, Drawing, LineOverlay, Mesh, Polyline, SupportsDrawing,
                      outline_polylines, surface_mesh)

FloatArray = NDArray[np.float64]

#: Unit-free closure residual above which a frame is drawn as "not closed" (the default closure
#: tolerance is 1e-10; sweeps and simulations stay far below this).
CLOSED_TOL = 1e-6
#: Distinct body colours (colour-blind safe qualitative palette, Okabe-Ito without black).
BODY_COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#7f7f7f")
GROUND_COLOR = "#555555"
TWO_POINT_KINDS = ("spring", "ligament", "damper")


@dataclass(frozen=True)
class BodyGeometry:
    """One body: its lines (body coordinates [m]), meshes and colour."""

    name: str
    color: str
    is_ground: bool
    lines: tuple[Polyline, ...]
    meshes: tuple[Mesh, ...]


@dataclass(frozen=True)
class JointGeometry:
    """One joint: origin and axis of its element frame on body 1 (body-1 coordinates)."""

    name: str
    type: JointType
    body: str
    origin: FloatArray
    axis: FloatArray


@dataclass(frozen=True)
class ElementGeometry:
    """A two-point element (spring, ligament, damper): attachment points in their bodies."""

    name: str
    kind: str
    body_a: str
    p_a: FloatArray
    body_b: str
    p_b: FloatArray


@dataclass(frozen=True)
class PointGeometry:
    """A named point of the linkage (body coordinates [m]); ``path`` draws its locus over the frames."""

    name: str
    body: str
    position: FloatArray
    path: bool


@dataclass(frozen=True)
class PairGeometry:
    """A higher pair: its two contact geometries sampled as lines / meshes in body coordinates."""

    name: str
    body1: str
    body2: str
    lines1: tuple[Polyline, ...]
    lines2: tuple[Polyline, ...]
    meshes1: tuple[Mesh, ...]
    meshes2: tuple[Mesh, ...]


@dataclass(frozen=True)
class Scene:
    """Everything a view draws.

    Attributes
    ----------
    title : str
    dims : int
        2 when every drawn point stays in the plane z = const (a planar mechanism), else 3.
    bodies, joints, elements, pairs, points : tuples of the static geometry
    steps : ndarray of int, shape (n,)
        Index of each frame in the states given to :func:`build_scene` (frames may be thinned).
    poses : ndarray, shape (n, n_bodies, 12)
        World rotation (row-major 3x3) and origin [m] of each body frame at each frame.
    label_name, label_unit : str
        What the slider runs over ("t" [s], a joint's input [deg | mm], "frame").
    label_values : ndarray, shape (n,)
    status : tuple of str, length n
        "converged", "not closed", or the analysis' status of that frame.
    residual : ndarray, shape (n,)
        Unit-free closure residual (infinity norm) of each drawn configuration.
    tension : ndarray, shape (n, n_elements) [N]
        Tension of each two-point element (positive pulls; NaN where it could not be evaluated).
    slack : ndarray of bool, shape (n, n_elements)
    contact_point, contact_normal : ndarray, shape (n, n_pairs, 3)
        Contact point on body 1 [m] and unit outward normal of body 1 (world; NaN off a domain).
    contact_point2 : ndarray, shape (n, n_pairs, 3)
        The contact point on body 2 (differs from the first where the pair is open).
    contact_force : ndarray, shape (n, n_pairs) [N] or None
        Compressive normal force when the analysis reports it.
    pair_open : ndarray of bool, shape (n, n_pairs)
        A unilateral pair the simulation had released (open) at that frame: its closure is not
        checked and the caption says "open".
    joint_values : mapping of joint name to ndarray, shape (n, dof) [rad | m]
    quantities : mapping of name to (unit, ndarray (n,))
        Extra per-frame numbers shown in the caption.
    overlays : tuple of LineOverlay / ArrowOverlay, already thinned to the frames
    notes : tuple of str
        Page-level notes (a sweep that stopped, a simulation's failure, model notes).
    length_scale : float [m]
    caption_elements : tuple of str or None
        The two-point elements the caption names (None: all; each one's hover names it anyway).
    """

    title: str
    dims: int
    bodies: tuple[BodyGeometry, ...]
    joints: tuple[JointGeometry, ...]
    elements: tuple[ElementGeometry, ...]
    pairs: tuple[PairGeometry, ...]
    points: tuple[PointGeometry, ...]
    steps: NDArray[np.int64]
    poses: FloatArray
    label_name: str
    label_unit: str
    label_values: FloatArray
    status: tuple[str, ...]
    residual: FloatArray
    tension: FloatArray
    slack: NDArray[np.bool_]
    contact_point: FloatArray
    contact_point2: FloatArray
    contact_normal: FloatArray
    contact_force: FloatArray | None
    joint_values: Mapping[str, FloatArray]
    quantities: Mapping[str, tuple[str, FloatArray]]
    overlays: tuple[LineOverlay | ArrowOverlay, ...]
    notes: tuple[str, ...]
    length_scale: float
    body_index: Mapping[str, int] = field(default_factory=dict)
    labels: tuple[str, ...] | None = None
    pair_open: NDArray[np.bool_] | None = None
    caption_elements: tuple[str, ...] | None = None

    @property
    def n_frames(self) -> int:
        return int(self.poses.shape[0])

    # world coordinates (the same transforms the page does in JavaScript) ------------------
    def to_world(self, body: str, local: ArrayLike, frame: int) -> FloatArray:
        """Points (m, 3) given in ``body`` coordinates, in world coordinates [m] at ``frame``."""
        X = self.poses[frame, self.body_index[body]]
        P = np.asarray(local, dtype=float).reshape(-1, 3)
        out: FloatArray = P @ X[:9].reshape(3, 3).T + X[9:]
        return out

    def joint_positions(self, frame: int) -> dict[str, FloatArray]:
        """World origin [m] of every joint's body-1 element frame at ``frame``."""
        return {j.name: self.to_world(j.body, j.origin, frame)[0] for j in self.joints}

    def caption(self, frame: int) -> str:
        """The caption of one frame: label, status, the main quantities."""
        parts = [self.label_text(frame)]
        st = self.status[frame]
        if st != "converged":
            parts.append(f"[{st.upper()}]")
        for k, e in enumerate(self.elements):
            if self.caption_elements is not None and e.name not in self.caption_elements:
                continue
            T = self.tension[frame, k]
            parts.append(f"{e.name} " + ("n/a" if not np.isfinite(T) else ("slack" if self.slack[frame, k] else f"{T:.4g} N")))
        for k, p in enumerate(self.pairs):
            if self.pair_open is not None and self.pair_open[frame, k]:
                parts.append(f"{p.name} open")
            elif self.contact_force is not None:
                F = self.contact_force[frame, k]
                parts.append(f"{p.name} " + ("n/a" if not np.isfinite(F) else f"{F:.4g} N"))
        for name, (unit, vals) in self.quantities.items():
            v = vals[frame]
            parts.append(f"{name} " + ("n/a" if not np.isfinite(v) else f"{v:.4g}{(' ' + unit) if unit else ''}"))
        return " | ".join(parts)

    def label_text(self, frame: int) -> str:
        """What the slider shows at ``frame`` ("t = 0.05 s", "A = 34.4 deg", "frame 3")."""
        if self.labels is not None:
            return self.labels[frame]
        v = self.label_values[frame]
        if self.label_name == "frame":
            return f"frame {int(v)}"
        return f"{self.label_name} = {v:.6g} {self.label_unit}".rstrip()


@dataclass(frozen=True)
class _Frames:
    q: FloatArray
    v: FloatArray | None
    t: FloatArray | None
    label_name: str
    label_unit: str
    label_values: FloatArray
    status: tuple[str, ...]
    contact_force: Mapping[str, FloatArray] | None
    notes: tuple[str, ...]
    released: tuple[frozenset[str], ...] | None = None


def _released_at(t: FloatArray, events: Sequence[Any], forces: Mapping[str, FloatArray]
                 ) -> tuple[frozenset[str], ...]:
    """The unilateral pairs a simulation had released (open) at each output time ``t`` [s]: its
    last contact event at or before the sample released the pair and the sample records no
    contact force on it (a release at a sample's own time comes after that sample)."""
    ordered = sorted(events, key=lambda e: e.t)
    out: list[frozenset[str]] = []
    open_now: set[str] = set()
    i = 0
    for n, ti in enumerate(t):
        while i < len(ordered) and ordered[i].t <= ti:
            if ordered[i].kind == "release":
                open_now.add(ordered[i].pair)
            else:
                open_now.discard(ordered[i].pair)
            i += 1
        out.append(frozenset(p for p in open_now if p in forces and forces[p][n] == 0.0))
    return tuple(out)


def _frames_of(model: Model, states: Any) -> _Frames:
    """Configurations and labels from one q, an (n, nq) array, or an analysis result."""
    from ..analysis.position import ClosureResult, SweepResult
    from ..analysis.simulate import SimulationResult

    if isinstance(states, SweepResult):
        rec = model.record(states.joint)
        kind = rec.type.variable_kinds[0] if rec.type.variable_kinds else "angle"
        vals = np.asarray(states.values, dtype=float)
        label_vals, unit = (np.degrees(vals), "deg") if kind == "angle" else (1e3 * vals, "mm")
        notes: tuple[str, ...] = ()
        if not states.completed:
            stop = "" if states.stopped_at is None else (
                f" at {np.degrees(states.stopped_at):.6g} deg" if kind == "angle" else f" at {1e3 * states.stopped_at:.6g} mm")
            notes = (f"sweep of {states.joint} stopped{stop} ({states.status.value}): {states.reason}; "
                     f"only the {len(vals)} positions reached are drawn",)
        q = np.asarray(states.q, dtype=float).reshape(-1, model.nq)
        return _Frames(q, None, None, states.joint, unit, label_vals, ("converged",) * len(q), None, notes)
    if isinstance(states, SimulationResult):
        q = np.asarray(states.q, dtype=float)
        notes = () if states.converged else (f"simulation {states.status.value}: {states.message}",)
        forces = {k: np.asarray(v, dtype=float) for k, v in states.contact_forces.items()}
        t = np.asarray(states.t, dtype=float)
        return _Frames(q, np.asarray(states.v, dtype=float), t, "t", "s", t, ("converged",) * len(q), forces, notes,
                       _released_at(t, states.events, forces))
    if isinstance(states, ClosureResult):
        q = np.asarray(states.q, dtype=float).reshape(1, -1)
        notes = () if states.converged else (f"closure {states.status.value}: {states.message}",)
        return _Frames(q, None, None, "frame", "", np.zeros(1), (states.status.value,), None, notes)
    arr = np.asarray(states, dtype=float)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != model.nq or arr.shape[0] < 1:
        raise ModelError(f"view: expected a configuration of shape ({model.nq},), an array (n, {model.nq}), "
                         f"a SweepResult, a SimulationResult or a ClosureResult; got shape {np.shape(states)}")
    return _Frames(arr, None, None, "frame", "", np.arange(len(arr), dtype=float), ("converged",) * len(arr),
                   None, ())


def _thin(n: int, max_frames: int) -> NDArray[np.int64]:
    if max_frames < 1:
        raise ModelError(f"view: max_frames must be at least 1, got {max_frames}")
    if n <= max_frames:
        return np.arange(n, dtype=np.int64)
    return np.unique(np.round(np.linspace(0, n - 1, max_frames)).astype(np.int64))


def _resolve_drawing(drawing: Drawing | SupportsDrawing | None) -> Drawing:
    if drawing is None:
        return Drawing()
    if isinstance(drawing, Drawing):
        return drawing
    if isinstance(drawing, SupportsDrawing):
        out = drawing.view_drawing()
        if not isinstance(out, Drawing):
            raise ModelError(f"view_drawing() of {type(drawing).__name__} returned {type(out).__name__}, not a Drawing")
        return out
    raise ModelError(f"view: drawing must be a linkage.views.Drawing or have a view_drawing() method, "
                     f"got {type(drawing).__name__}")


def _attachments(model: Model) -> dict[str, list[FloatArray]]:
    """Every body's joint origins and points, body coordinates [m]."""
    out: dict[str, list[FloatArray]] = {b.name: [] for b in model.linkage.bodies}
    for j in model.linkage.joints:
        out[j.body1].append(np.asarray(j.frame1.translation, dtype=float))
        out[j.body2].append(np.asarray(j.frame2.translation, dtype=float))
    for p in model.linkage.points:
        out[p.body].append(np.asarray(p.position, dtype=float))
    return out


def _sample_range(values: FloatArray, domain: tuple[float, float] | None, pad: float) -> FloatArray:
    if domain is not None:
        lo, hi = float(domain[0]), float(domain[1])
    else:
        finite = values[np.isfinite(values)]
        lo, hi = (float(finite.min()) - pad, float(finite.max()) + pad) if finite.size else (-pad, pad)
    return np.linspace(lo, hi, 41)


def _surface_geometry(surface: Any, frame: Any, params: FloatArray, pad: float, name: str
                      ) -> tuple[tuple[Polyline, ...], tuple[Mesh, ...]]:
    """Sample a curve or surface of a higher pair, in its body's coordinates."""
    R, p = np.asarray(frame.rotation), np.asarray(frame.translation)
    if int(surface.n_params) == 1:
        domain = getattr(surface, "domain", None)
        xs = _sample_range(params[:, 0], domain, pad)
        pts = []
        for x in xs:
            try:
                pts.append(surface.evaluate(np.array([x])).r)
            except SurfaceDomainError:
                continue
        P = np.array(pts).reshape(-1, 3)
        if domain is None and params.size:
            # a polynomial without a stated domain can run off far from where it is used: keep
            # the arc within a few pads of the contact points
            used = np.array([surface.evaluate(np.array([x])).r for x in (params[:, 0].min(), params[:, 0].max())])
            near = np.min(np.linalg.norm(P[:, None, :] - used[None, :, :], axis=2), axis=1) <= 2.0 * pad
            P = P[near]
        if len(P) < 2:
            return (), ()
        return (Polyline(P @ R.T + p, name=name),), ()
    domain = getattr(surface, "domain", None)
    radius = getattr(surface, "radius", None)
    if domain is None and radius is not None:          # a sphere cap: up to 60 deg from its pole
        half = 0.85 * float(radius)
        domain = ((-half, half), (-half, half))
    xs = _sample_range(params[:, 0], None if domain is None else domain[0], 0.5 * pad)[::2]
    zs = _sample_range(params[:, 1], None if domain is None else domain[1], 0.5 * pad)[::2]
    mesh = surface_mesh(surface, xs.tolist(), zs.tolist(), rotation=R, translation=p, name=name, opacity=0.45)
    return (), (() if mesh is None else (mesh,))


def _applied_load(e: Any, X: Mapping[str, tuple[FloatArray, FloatArray]], points: Mapping[str, Any],
                  t: float) -> tuple[FloatArray, FloatArray]:
    """World point [m] and force vector [N] of a PointForce or TimeForce at one frame."""
    def world(name: str) -> FloatArray:
        R, o = X[points[name].body]
        out: FloatArray = R @ np.asarray(points[name].position, dtype=float) + o
        return out

    origin = world(e.point)
    if type(e).__name__ == "PointForce":
        if e.along is not None:
            d = world(e.along[1]) - world(e.along[0])
        else:
            d = np.asarray(e.direction, dtype=float)
        magnitude = float(e.magnitude_N)
    else:
        d = np.asarray(e.direction, dtype=float)
        if e.frame == "body":
            d = X[points[e.point].body][0] @ d
        magnitude = float(e.waveform(t))
    norm = float(np.linalg.norm(d))
    return origin, (magnitude / norm) * d if norm > 0 else np.zeros(3)


def build_scene(model: Model, states: Any, *, drawing: Drawing | SupportsDrawing | None = None,
                overlays: Sequence[LineOverlay | ArrowOverlay] = (),
                quantities: Mapping[str, tuple[ArrayLike, str]] | None = None,
                title: str | None = None, max_frames: int = 400, dims: int | None = None,
                paths: Sequence[str] | None = None, labels: Sequence[str] | None = None,
                frame_status: Sequence[str] | None = None, caption_elements: Sequence[str] | None = None) -> Scene:
    """The :class:`Scene` of ``model`` at ``states``.

    Parameters
    ----------
    model : Model
    states : ndarray (nq,) or (n, nq), SweepResult, SimulationResult or ClosureResult
    drawing : Drawing or SupportsDrawing, optional
        Per-body drawing data of the model (see :mod:`linkage.views.drawing`).
    overlays : sequence of LineOverlay / ArrowOverlay
        Per-frame world geometry (one entry per state, before thinning).
    quantities : mapping of name to (values (n,), unit), optional
        Extra numbers for the caption, one per state.
    title : str, optional
    max_frames : int
        States beyond this many are thinned evenly (first and last kept).
    dims : {2, 3}, optional
        Force a 2D or 3D view (default: 2D when everything stays in one plane z = const).
    paths : sequence of str, optional
        Named points whose loci are drawn (default: the points on moving bodies that no force
        element uses, e.g. a coupler point; ``()`` draws none).
    labels : sequence of str, optional
        One slider label per state (default: the time, the swept input, or the frame number).
    frame_status : sequence of str, optional
        One status per state from the caller's own analysis (e.g. a muscle distribution that was
        infeasible at that frame); "converged" keeps the closure check.
    caption_elements : sequence of str, optional
        The two-point elements the caption names (default: all).

    Returns
    -------
    Scene

    Raises
    ------
    ModelError
        States of the wrong shape, overlays or quantities with the wrong number of frames.
    """
    fr = _frames_of(model, states)
    n_all = len(fr.q)
    if labels is not None and len(labels) != n_all:
        raise ModelError(f"view: {len(labels)} labels for {n_all} states")
    if frame_status is not None:
        if len(frame_status) != n_all:
            raise ModelError(f"view: {len(frame_status)} frame statuses for {n_all} states")
        fr = dataclasses.replace(fr, status=tuple(str(a) if str(a) != "converged" else str(b)
                                                 for a, b in zip(frame_status, fr.status)))
    steps = _thin(n_all, max_frames)
    drawn = _resolve_drawing(drawing)
    unknown = sorted(set(drawn.bodies) - {b.name for b in model.linkage.bodies})
    if unknown:
        raise ModelError(f"view: drawing names unknown bodies {unknown}; known: {[b.name for b in model.linkage.bodies]}")
    unknown = sorted(set(drawn.replaces_pairs) - {r.name for r in model.pair_records})
    if unknown:
        raise ModelError(f"view: drawing replaces unknown higher pairs {unknown}; known: "
                         f"{[r.name for r in model.pair_records]}")
    for ov in overlays:
        n_ov = len(ov.points) if isinstance(ov, LineOverlay) else len(ov.origin)
        if n_ov != n_all:
            raise ModelError(f"view: overlay {ov.name!r} has {n_ov} frames, the states have {n_all}")
    quants: dict[str, tuple[str, FloatArray]] = {}
    for name, (vals, unit) in (quantities or {}).items():
        arr = np.asarray(vals, dtype=float).reshape(-1)
        if arr.shape != (n_all,):
            raise ModelError(f"view: quantity {name!r} has {arr.size} values, the states have {n_all}")
        quants[name] = (unit, arr[steps])

    link = model.linkage
    L = model.length_scale
    attach = _attachments(model)
    bodies = []
    palette = iter(BODY_COLORS * (1 + len(link.bodies) // len(BODY_COLORS)))
    for b in link.bodies:
        shape = drawn.bodies.get(b.name, BodyShape())
        color = shape.color or (GROUND_COLOR if b.is_ground else next(palette))
        lines: tuple[Polyline, ...] = ()
        if not shape.replaces_outline:
            lines = outline_polylines(np.array(attach[b.name]).reshape(-1, 3), name=b.name) if attach[b.name] else ()
        bodies.append(BodyGeometry(b.name, color, b.is_ground, lines + tuple(shape.polylines), tuple(shape.meshes)))
    body_index = {b.name: k for k, b in enumerate(bodies)}
    joints = tuple(JointGeometry(j.name, j.type, j.body1, np.asarray(j.frame1.translation, dtype=float),
                                 np.asarray(j.frame1.rotation, dtype=float)[:, 2]) for j in link.joints)
    points = {p.name: p for p in link.points}
    two_point = [e for e in link.elements if type(e).__name__ in ("PointSpring", "Ligament", "PointDamper")]
    kinds = {"PointSpring": "spring", "Ligament": "ligament", "PointDamper": "damper"}
    elements = tuple(ElementGeometry(e.name, kinds[type(e).__name__], points[e.point_a].body,
                                     np.asarray(points[e.point_a].position, dtype=float),
                                     points[e.point_b].body, np.asarray(points[e.point_b].position, dtype=float))
                     for e in two_point)
    if caption_elements is not None:
        missing = sorted(set(caption_elements) - {e.name for e in elements})
        if missing:
            raise ModelError(f"view: caption_elements names unknown springs / ligaments / dampers {missing}")

    used = {getattr(e, a) for e in link.elements for a in ("point", "point_a", "point_b") if hasattr(e, a)}
    used |= {p for e in link.elements for p in (getattr(e, "along", None) or ())}
    ground = link.ground.name
    if paths is None:
        traced = {p.name for p in link.points if p.name not in used and p.body != ground} if n_all > 2 else set()
    else:
        traced = set(paths)
        missing = sorted(traced - set(points))
        if missing:
            raise ModelError(f"view: paths name unknown points {missing}; known: {sorted(points)}")
    point_geo = tuple(PointGeometry(p.name, p.body, np.asarray(p.position, dtype=float), p.name in traced)
                      for p in link.points)

    n = len(steps)
    nb = len(bodies)
    poses = np.zeros((n, nb, 12))
    residual = np.zeros(n)
    status = []
    tension = np.full((n, len(elements)), np.nan)
    slack = np.zeros((n, len(elements)), dtype=bool)
    n_pairs = len(model.pair_records)
    cp1 = np.full((n, n_pairs, 3), np.nan)
    cp2 = np.full((n, n_pairs, 3), np.nan)
    cn = np.full((n, n_pairs, 3), np.nan)
    pair_open = np.zeros((n, n_pairs), dtype=bool)
    params: list[list[FloatArray]] = [[] for _ in range(2 * n_pairs)]
    applied = [e for e in link.elements if type(e).__name__ in ("PointForce", "TimeForce")]
    load_origin = np.zeros((n, len(applied), 3))
    load_vector = np.zeros((n, len(applied), 3))
    jv: dict[str, list[FloatArray]] = {j.name: [] for j in link.joints}
    elem_pos = {e.name: k for k, e in enumerate(elements)}
    for f, s in enumerate(steps):
        q = model.check_configuration(fr.q[s], f"state {s}")
        X = body_poses(model, q)
        for name, (R, p) in X.items():
            poses[f, body_index[name], :9] = R.ravel()
            poses[f, body_index[name], 9:] = p
        released = frozenset() if fr.released is None else fr.released[s]
        if model.n_constraints:
            r, _ = scaled(model, residual=constraint_residual(model, q))
            assert r is not None
            keep = np.ones(r.size, dtype=bool)
            for k, rec in enumerate(model.pair_records):
                if rec.name in released:          # an open contact has no closure to check
                    pair_open[f, k] = True
                    keep[rec.row_offset:rec.row_offset + rec.pair.n_rows] = False
            residual[f] = float(np.max(np.abs(r[keep]))) if keep.any() else 0.0
        st = fr.status[s]
        status.append("not closed" if st == "converged" and residual[f] > CLOSED_TOL else st)
        for name, x in joint_values(model, q).items():
            jv[name].append(np.atleast_1d(x))
        if elements:
            v = None if fr.v is None else fr.v[s]
            t = 0.0 if fr.t is None else float(fr.t[s])
            try:
                ev = evaluate_loads(model, q, v, wrenches=False, t=t)
            except (ModelError, ValueError):
                ev = None
            for es in (ev.elements if ev is not None else ()):
                if es.name in elem_pos and isinstance(es.force, float):
                    tension[f, elem_pos[es.name]] = es.force
                    slack[f, elem_pos[es.name]] = es.slack
        for k, e in enumerate(applied):
            load_origin[f, k], load_vector[f, k] = _applied_load(e, X, points, 0.0 if fr.t is None else float(fr.t[s]))
        for k, rec in enumerate(model.pair_records):
            hp = rec.pair
            k1 = int(hp.surface1.n_params)
            s1, s2 = q[rec.iq:rec.iq + k1], q[rec.iq + k1:rec.iq + hp.n_params]
            params[2 * k].append(s1)
            params[2 * k + 1].append(s2)
            try:
                e1, e2 = hp.surface1.evaluate(s1), hp.surface2.evaluate(s2)
            except SurfaceDomainError:
                continue
            R1, o1 = X[hp.body1]
            R2, o2 = X[hp.body2]
            F1R, F1p = np.asarray(hp.frame1.rotation), np.asarray(hp.frame1.translation)
            F2R, F2p = np.asarray(hp.frame2.rotation), np.asarray(hp.frame2.translation)
            cp1[f, k] = R1 @ (F1R @ e1.r + F1p) + o1
            cp2[f, k] = R2 @ (F2R @ e2.r + F2p) + o2
            nrm = R1 @ F1R @ e1.nu
            cn[f, k] = hp.surface1.outward * nrm / np.linalg.norm(nrm)
    contact_force = None
    if fr.contact_force is not None and n_pairs:
        contact_force = np.full((n, n_pairs), np.nan)
        for k, rec in enumerate(model.pair_records):
            series = fr.contact_force.get(rec.name)
            if series is not None:
                contact_force[:, k] = np.asarray(series, dtype=float)[steps]
    pairs = []
    for k, rec in enumerate(model.pair_records):
        hp = rec.pair
        P1 = np.array(params[2 * k]) if params[2 * k] else np.zeros((0, int(hp.surface1.n_params)))
        P2 = np.array(params[2 * k + 1]) if params[2 * k + 1] else np.zeros((0, int(hp.surface2.n_params)))
        l1: tuple[Polyline, ...] = ()
        l2: tuple[Polyline, ...] = ()
        m1: tuple[Mesh, ...] = ()
        m2: tuple[Mesh, ...] = ()
        if hp.name not in drawn.replaces_pairs:
            l1, m1 = _surface_geometry(hp.surface1, hp.frame1, P1, 0.3 * L, f"{hp.name} ({hp.body1})")
            l2, m2 = _surface_geometry(hp.surface2, hp.frame2, P2, 0.3 * L, f"{hp.name} ({hp.body2})")
        pairs.append(PairGeometry(hp.name, hp.body1, hp.body2, l1, l2, m1, m2))

    thinned: list[LineOverlay | ArrowOverlay] = []
    for ov in overlays:
        if isinstance(ov, LineOverlay):
            thinned.append(LineOverlay(ov.name, ov.points[steps], ov.value[steps], ov.unit, ov.group))
        else:
            thinned.append(ArrowOverlay(ov.name, ov.origin[steps], ov.vector[steps], ov.scale, ov.unit, ov.color))
    if applied:
        peak = float(np.max(np.linalg.norm(load_vector, axis=2)))
        scale = 0.3 * L / peak if peak > 0 else 1.0
        for k, e in enumerate(applied):
            thinned.append(ArrowOverlay(f"load {e.name}", load_origin[:, k], load_vector[:, k], scale))
    notes = tuple(fr.notes) + tuple(drawn.notes)
    scene = Scene(title or model.name, 3, tuple(bodies), joints, elements, tuple(pairs), point_geo, steps, poses,
                  fr.label_name, fr.label_unit, fr.label_values[steps], tuple(status), residual, tension, slack,
                  cp1, cp2, cn, contact_force,
                  {k: np.array(v).reshape(n, -1) for k, v in jv.items()}, quants, tuple(thinned), notes, L, body_index)
    if dims is None:
        dims = 2 if _is_planar(scene) else 3
    if dims not in (2, 3):
        raise ModelError(f"view: dims must be 2 or 3, got {dims!r}")
    return dataclasses.replace(scene, dims=dims,
                               labels=None if labels is None else tuple(str(labels[s]) for s in steps),
                               pair_open=pair_open,
                               caption_elements=None if caption_elements is None else tuple(caption_elements))


def all_world_points(scene: Scene) -> FloatArray:
    """Every drawn point at every frame (world [m]), shape (m, 3): for bounds and the 2D test."""
    in_body: list[tuple[str, ArrayLike]] = []        # (body, its points in body coordinates)
    for b in scene.bodies:
        in_body += [(b.name, line.points) for line in b.lines] + [(b.name, mesh.vertices) for mesh in b.meshes]
    for p in scene.pairs:
        in_body += [(p.body1, line.points) for line in p.lines1] + [(p.body2, line.points) for line in p.lines2]
        in_body += [(p.body1, mesh.vertices) for mesh in p.meshes1] + [(p.body2, mesh.vertices) for mesh in p.meshes2]
    in_body += [(j.body, j.origin) for j in scene.joints]
    for e in scene.elements:
        in_body += [(e.body_a, e.p_a), (e.body_b, e.p_b)]
    in_body += [(pt.body, pt.position) for pt in scene.points]
    chunks = [scene.to_world(body, points, k) for k in range(scene.n_frames) for body, points in in_body]
    for ov in scene.overlays:
        if isinstance(ov, LineOverlay):
            chunks.append(ov.points.reshape(-1, 3))
        else:
            ok = np.all(np.isfinite(ov.vector), axis=1)
            chunks.append(ov.origin[ok])
            chunks.append(ov.origin[ok] + ov.scale * ov.vector[ok])
    pts = np.concatenate([c for c in chunks if c.size]) if chunks else np.zeros((0, 3))
    out: FloatArray = pts[np.all(np.isfinite(pts), axis=1)]
    return out


def _is_planar(scene: Scene) -> bool:
    """Everything in one plane z = const, and no joint axis that would need depth to be seen."""
    pts = all_world_points(scene)
    if pts.size == 0:
        return True
    if float(np.ptp(pts[:, 2])) > 1e-9 * scene.length_scale:
        return False
    for b in scene.bodies:
        if b.meshes:
            return False
    for p in scene.pairs:
        if p.meshes1 or p.meshes2:
            return False
    return True


__all__ = ["Scene", "BodyGeometry", "JointGeometry", "ElementGeometry", "PairGeometry", "PointGeometry", "build_scene",
           "all_world_points", "CLOSED_TOL"]
