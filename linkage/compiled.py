"""Compilation of a :class:`~linkage.model.Linkage` to Pinocchio: spanning tree from ground
(breadth first, input joints preferred), one cut joint per independent loop, closure rows."""
from __future__ import annotations

import hashlib
import math
import pickle
from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ._frozen import FrozenMapping
from ._pin import FramePlan, PinData, PinTree
from .exceptions import ModelError
from .joints import LINEAR_TREE_TYPES, joint_motion, pin_coordinates, pin_tree_joint
from .model import HigherPair, Joint, JointType, Linkage
from .spatial import Pose

if TYPE_CHECKING:
    from .constraints import _RowPlan
    from .loads import _LoadsPlan

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ModelPlans:
    """Evaluation plans derived from the compiled model, all built by :func:`compile_linkage`
    (nothing is filled in later): closure-row index arrays, the frame lists of the hot paths,
    and the lookups of the linkage's own force elements."""

    rows: "_RowPlan"                 # closure rows of the cut joints (constraints.py)
    cut_frames: FramePlan            # frame1, frame2 of every cut joint
    pair_frames: FramePlan           # frame1, frame2 of every higher pair
    joint_frames: FramePlan          # frame1, frame2 of every joint record
    all_pairs_planar: bool           # every higher pair is a planar-curve pair
    loads: "_LoadsPlan"              # the linkage's own elements (loads.py)
    #: what the CasADi tracer does not cover (None: covered): the joints and surfaces, and all
    #: of the model with its force elements (linkage.compiled_fns.support)
    untraced_kinematics: str | None = None
    untraced: str | None = None


@dataclass(frozen=True, slots=True)
class JointRecord:
    """How one named joint was compiled."""

    joint: Joint
    index: int                    # position in linkage.joints
    is_tree: bool
    reversed: bool                # tree edge runs body2 -> body1
    pin_joint: int                # pin joint id (tree, non-rigid), else -1
    idx_q: int
    idx_v: int
    frame1: int                   # pin frame of J1 (on body1)
    frame2: int                   # pin frame of J2 (on body2)
    var_offset: int               # offset in the stacked joint-variable vector
    row_offset: int = -1          # offset of its closure rows (cut joints)

    @property
    def name(self) -> str:
        return self.joint.name

    @property
    def type(self) -> JointType:
        return self.joint.type

    @property
    def linear_in_q(self) -> bool:
        """True when the joint variables are (a permutation of) Pinocchio coordinates."""
        return self.is_tree and self.type in LINEAR_TREE_TYPES


@dataclass(frozen=True, slots=True)
class PairRecord:
    """How one higher pair was compiled: surface frames, contact-parameter indices (the same
    offset in q and in v: they are Euclidean coordinates appended after Pinocchio's), rows."""

    pair: HigherPair
    frame1: int
    frame2: int
    iq: int
    iv: int
    row_offset: int

    @property
    def name(self) -> str:
        return self.pair.name


@dataclass(frozen=True, slots=True)
class LoopInfo:
    """One independent loop: the cut joint and the ordered joints of the fundamental cycle."""

    cut_joint: str
    joints: tuple[str, ...]
    bodies: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class Model:
    """A compiled linkage: spanning tree on Pinocchio plus closure constraints of the cut joints.

    The configuration ``q`` has shape (nq,) (Pinocchio's, with quaternions for spherical tree
    joints); velocities and tangent steps have shape (nv,). Use :meth:`integrate` /
    :meth:`difference`, never ``q + dq``.

    A Model is immutable and shareable between threads (its mappings are read-only, its arrays
    write-protected, every evaluation plan is built by :func:`compile_linkage`); the workspace
    of an evaluation is a :class:`Data` (:meth:`create_data`, one per thread). It pickles as its
    linkage and is compiled again on loading (for worker processes).
    """

    linkage: Linkage
    tree: PinTree = field(repr=False)
    records: tuple[JointRecord, ...]
    cut_records: tuple[JointRecord, ...]
    loops: tuple[LoopInfo, ...]
    body_joint: Mapping[str, int]            # body name -> pin joint carrying it
    body_placement: Mapping[str, Pose]       # body frame in its pin joint frame
    point_frames: Mapping[str, int]
    body_frames: Mapping[str, int]
    n_constraints: int
    row_is_length: NDArray[np.bool_]      # True for rows in metres, False for dimensionless rows
    col_is_length: NDArray[np.bool_]      # True for tangent directions in metres
    length_scale: float                   # characteristic length [m] for unit-free rank tests
    design_q: FloatArray
    tree_parent: Mapping[str, tuple[str, str] | None]   # body -> (parent body, joint) in the tree
    pair_records: tuple[PairRecord, ...] = ()
    #: sha256 of the pickled linkage (None if it does not pickle): keys the compiled functions
    fingerprint: str | None = field(default=None, repr=False)
    plans: ModelPlans = field(default=None, repr=False)  # type: ignore[assignment]  # set by compile_linkage

    def __reduce__(self) -> tuple[Any, ...]:
        return (compile_linkage, (self.linkage,))

    def create_data(self) -> "Data":
        """A new workspace for evaluations of this model (one per thread)."""
        return Data(self)

    @property
    def name(self) -> str:
        return self.linkage.name

    @property
    def nq(self) -> int:
        return self.tree.nq

    @property
    def nv(self) -> int:
        return self.tree.nv

    @property
    def n_variables(self) -> int:
        return sum(r.type.dof for r in self.records)

    def record(self, joint_name: str) -> JointRecord:
        for r in self.records:
            if r.name == joint_name:
                return r
        raise ModelError(f"unknown joint {joint_name!r}; known: {[r.name for r in self.records]}")

    def frame_of_point(self, point_name: str) -> int:
        try:
            return self.point_frames[point_name]
        except KeyError:
            raise ModelError(f"unknown point {point_name!r}; known: {sorted(self.point_frames)}") from None

    # manifold helpers ----------------------------------------------------------------
    def neutral(self) -> FloatArray:
        return self.tree.neutral()

    def integrate(self, q: FloatArray, dv: FloatArray) -> FloatArray:
        """q (+) dv on the configuration manifold: shapes (nq,), (nv,) -> (nq,)."""
        return self.tree.integrate(q, dv)

    def difference(self, q0: FloatArray, q1: FloatArray) -> FloatArray:
        """Tangent vector (nv,) taking q0 to q1."""
        return self.tree.difference(q0, q1)

    def check_configuration(self, q: Any, what: str = "q") -> FloatArray:
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.nq,):
            raise ModelError(f"{what} must have shape ({self.nq},) for model {self.name!r}, got {arr.shape}")
        # a finite dot product means finite entries (a sum can overflow only past 1e154 per
        # entry; then the full check decides): one reduction instead of an isfinite pass
        if not (math.isfinite(arr.dot(arr)) or np.isfinite(arr).all()):
            raise ModelError(f"{what} has non-finite entries")
        return arr

    def check_velocity(self, v: Any, what: str = "v") -> FloatArray:
        arr = np.asarray(v, dtype=float)
        if arr.shape != (self.nv,):
            raise ModelError(f"{what} must have shape ({self.nv},) for model {self.name!r}, got {arr.shape}")
        if not np.isfinite(arr).all():
            raise ModelError(f"{what} has non-finite entries")
        return arr

    def configuration_from_joints(self, values: dict[str, Any], q0: FloatArray | None = None) -> FloatArray:
        """A configuration with the named *tree* joints set to ``values`` (SI, one entry per
        variable); other coordinates from ``q0`` (default: design configuration)."""
        q = np.array(self.design_q if q0 is None else q0, dtype=float)
        for name, val in values.items():
            rec = self.record(name)
            if not rec.is_tree or rec.pin_joint < 0:
                raise ModelError(f"joint {name!r} is not a tree joint; hold it with close_loops inputs")
            x = np.atleast_1d(np.asarray(val, dtype=float))
            if x.shape != (rec.type.dof,):
                raise ModelError(f"joint {name!r} has {rec.type.dof} variables, got {x.shape[0]}")
            if rec.type is JointType.UNIVERSAL:
                qj = x[::-1].copy() if rec.reversed else x.copy()
            elif rec.type in LINEAR_TREE_TYPES:
                qj = x.copy()
            else:
                X_12 = joint_motion(rec.type, x, rec.joint.pitch)
                qj = pin_coordinates(rec.type, rec.reversed, X_12, rec.joint.pitch)
            q[rec.idx_q:rec.idx_q + len(qj)] = qj
        return q


class Data:
    """Workspace of one :class:`Model` (Pinocchio's ``model.createData()``, MuJoCo's
    ``MjData(model)``): the Pinocchio workspace ``pin`` and the bound buffers of the compiled
    model functions. Cheap to make, one per thread; no result is ever read from it (every
    analysis returns its own frozen result), so reusing a Data never changes an answer."""

    __slots__ = ("model", "_pin", "buffers")

    def __init__(self, model: Model) -> None:
        self.model = model
        self._pin: PinData | None = None
        #: compiled-function buffers bound to this workspace, by function key (linkage.compiled_fns)
        self.buffers: dict[Any, Any] = {}

    @property
    def pin(self) -> PinData:
        """The Pinocchio workspace (made on first use: an analysis that runs on compiled
        functions alone never needs it, and it is most of a Data's making)."""
        pin = self._pin
        if pin is None:
            pin = self._pin = self.model.tree.create_data()
        return pin

    def __repr__(self) -> str:
        return f"Data(model={self.model.name!r})"


def workspace(model: Model, data: Data | None) -> Data:
    """``data`` after checking that it was made for ``model``, or a new workspace if None.

    Raises
    ------
    ModelError
        If ``data`` belongs to another model."""
    if data is None:
        return Data(model)
    if data.model is not model:
        raise ModelError(f"data was made for model {data.model.name!r} (another Model object), not for "
                         f"{model.name!r}: make it with model.create_data()")
    return data


def _spanning_tree(linkage: Linkage) -> tuple[list[tuple[Joint, str, str, bool]], list[Joint], dict[str, tuple[str, str] | None]]:
    """Breadth-first spanning tree from ground. Returns tree edges (joint, parent, child,
    reversed) in BFS order, cut joints, and each body's (parent, joint)."""
    ground = linkage.ground.name
    preferred = set(linkage.inputs)
    incident: dict[str, list[Joint]] = {b.name: [] for b in linkage.bodies}
    for j in linkage.joints:
        incident[j.body1].append(j)
        incident[j.body2].append(j)
    parent: dict[str, tuple[str, str] | None] = {ground: None}
    edges: list[tuple[Joint, str, str, bool]] = []
    used: set[str] = set()
    queue = deque([ground])
    # Within one BFS level, driven joints are taken first so that inputs stay tree joints.
    while queue:
        body = queue.popleft()
        for j in sorted(incident[body], key=lambda jj: (jj.name not in preferred,)):
            other = j.body2 if j.body1 == body else j.body1
            if other in parent:
                continue
            parent[other] = (body, j.name)
            used.add(j.name)
            edges.append((j, body, other, j.body1 != body))
            queue.append(other)
    cuts = [j for j in linkage.joints if j.name not in used]
    # Pinocchio's CRBA / ABA assume every sub-tree occupies a contiguous range of velocity
    # indices, i.e. joints added depth first: keep the breadth-first tree, add it depth first.
    children: dict[str, list[tuple[Joint, str, str, bool]]] = {}
    for e in edges:
        children.setdefault(e[1], []).append(e)
    ordered: list[tuple[Joint, str, str, bool]] = []
    stack = list(reversed(children.get(ground, [])))
    while stack:
        e = stack.pop()
        ordered.append(e)
        stack.extend(reversed(children.get(e[2], [])))
    return ordered, cuts, parent


def _tree_path(parent: dict[str, tuple[str, str] | None], body: str) -> list[tuple[str, str]]:
    """(body, joint-to-its-parent) from ``body`` up to ground."""
    out = []
    while parent[body] is not None:
        pb, jn = parent[body]  # type: ignore[misc]
        out.append((body, jn))
        body = pb
    return out


def _loop_of_cut(parent: dict[str, tuple[str, str] | None], cut: Joint | HigherPair) -> LoopInfo:
    up1 = _tree_path(parent, cut.body1)
    up2 = _tree_path(parent, cut.body2)
    anc1 = [cut.body1] + [parent[b][0] for b, _ in up1]  # type: ignore[index]
    anc2 = [cut.body2] + [parent[b][0] for b, _ in up2]  # type: ignore[index]
    common = next(b for b in anc1 if b in set(anc2))
    i1, i2 = anc1.index(common), anc2.index(common)
    # order: from the common ancestor down to body1, the cut joint, then up from body2
    down = [jn for _, jn in up1[:i1]][::-1]
    up = [jn for _, jn in up2[:i2]]
    bodies = tuple(anc1[:i1 + 1][::-1] + anc2[:i2])
    return LoopInfo(cut.name, tuple(down + [cut.name] + up), bodies)


def compile_linkage(linkage: Linkage) -> Model:
    """Compile ``linkage`` into a :class:`Model` on Pinocchio."""
    edges, cuts, parent = _spanning_tree(linkage)
    tree = PinTree(linkage.name)
    tree.set_gravity(linkage.gravity)
    body_joint: dict[str, int] = {linkage.ground.name: 0}
    body_place: dict[str, Pose] = {linkage.ground.name: linkage.ground.design_pose}
    joint_pin: dict[str, tuple[int, bool]] = {}
    for j, pb, cb, rev in edges:
        X_PJ = body_place[pb] * (j.frame2 if rev else j.frame1)      # joint frame on parent side
        X_CJ = j.frame1 if rev else j.frame2                         # joint frame on child side
        if j.type is JointType.RIGID:
            body_joint[cb] = body_joint[pb]
            body_place[cb] = X_PJ * X_CJ.inverse()
            joint_pin[j.name] = (-1, rev)
            continue
        kind, post = pin_tree_joint(j.type, rev)
        jid = tree.add_joint(body_joint[pb], X_PJ, kind, j.name, j.pitch)
        body_joint[cb] = jid
        body_place[cb] = post * X_CJ.inverse()
        joint_pin[j.name] = (jid, rev)
    for b in linkage.bodies:
        if b.mass is not None and not b.is_ground:
            tree.add_inertia(body_joint[b.name], b.mass, b.com, b.inertia, body_place[b.name])
    frames: dict[str, tuple[int, int]] = {}
    for j in linkage.joints:
        f1 = tree.add_frame(f"{j.name}@1", body_joint[j.body1], body_place[j.body1] * j.frame1)
        f2 = tree.add_frame(f"{j.name}@2", body_joint[j.body2], body_place[j.body2] * j.frame2)
        frames[j.name] = (f1, f2)
    point_frames = {p.name: tree.add_frame(f"point:{p.name}", body_joint[p.body],
                                           body_place[p.body] * Pose(np.eye(3), p.position))
                    for p in linkage.points}
    body_frames = {b.name: tree.add_frame(f"body:{b.name}", body_joint[b.name], body_place[b.name])
                   for b in linkage.bodies}
    pair_frames = []
    for hp in linkage.higher_pairs:
        f1 = tree.add_frame(f"{hp.name}@1", body_joint[hp.body1], body_place[hp.body1] * hp.frame1)
        f2 = tree.add_frame(f"{hp.name}@2", body_joint[hp.body2], body_place[hp.body2] * hp.frame2)
        pair_frames.append((f1, f2, tree.add_extra_coordinates(hp.n_params)))
    tree.finalize()

    records: list[JointRecord] = []
    var_off = 0
    row_off = 0
    row_len: list[bool] = []
    cut_names = {c.name for c in cuts}
    for idx, j in enumerate(linkage.joints):
        f1, f2 = frames[j.name]
        if j.name in cut_names:
            rec = JointRecord(j, idx, False, False, -1, -1, -1, f1, f2, var_off, row_off)
            row_off += j.type.constraint_rows
            row_len.extend(_row_units(j.type))
        else:
            jid, rev = joint_pin[j.name]
            iq, _, iv, _ = tree.joint_index(jid) if jid >= 0 else (-1, 0, -1, 0)
            rec = JointRecord(j, idx, True, rev, jid, iq, iv, f1, f2, var_off)
        records.append(rec)
        var_off += j.type.dof
    pair_records = []
    for hp, (f1, f2, first) in zip(linkage.higher_pairs, pair_frames):
        pair_records.append(PairRecord(hp, f1, f2, tree.nq_pin + first, tree.nv_pin + first, row_off))
        row_off += hp.n_rows
        row_len.extend([True] * (hp.n_rows - (1 if hp.planar else 2)) + [False] * (1 if hp.planar else 2))
    col_len = np.zeros(tree.nv, dtype=bool)
    col_len[tree.nv_pin:] = True
    for rec in records:
        if rec.is_tree and rec.pin_joint >= 0:
            kinds = rec.type.variable_kinds
            if rec.type is JointType.PLANAR:
                kinds = ("length", "length", "angle")
            if rec.type is JointType.SCREW:
                kinds = ("angle",)
            for k, kind in enumerate(kinds):
                col_len[rec.idx_v + k] = kind == "length"
    design_q = _configuration_from_poses(tree, edges, joint_pin, {b.name: b.design_pose for b in linkage.bodies})
    for prec in pair_records:
        design_q[prec.iq:prec.iq + prec.pair.n_params] = prec.pair.params1 + prec.pair.params2
    loops = tuple(_loop_of_cut(parent, c) for c in list(cuts) + list(linkage.higher_pairs))
    row_is_length = np.array(row_len, dtype=bool)
    for arr in (row_is_length, col_len, design_q):
        arr.setflags(write=False)
    model = Model(linkage, tree, tuple(records), tuple(r for r in records if not r.is_tree), loops,
                  FrozenMapping(body_joint), FrozenMapping(body_place), FrozenMapping(point_frames),
                  FrozenMapping(body_frames), row_off, row_is_length, col_len, _length_scale(linkage), design_q,
                  FrozenMapping(parent), tuple(pair_records), _fingerprint(linkage))
    object.__setattr__(model, "plans", _build_plans(model))     # the model is not shared yet
    return model


def _fingerprint(linkage: Linkage) -> str | None:
    """sha256 of the pickled linkage, or None when it does not pickle (e.g. a lambda waveform)."""
    try:
        blob = pickle.dumps(linkage, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    return hashlib.sha256(blob).hexdigest()


def _build_plans(model: Model) -> ModelPlans:
    from .compiled_fns.support import unsupported_reason
    from .constraints import build_row_plan
    from .loads import build_loads_plan
    tree = model.tree
    rows = build_row_plan(model)
    pair_frames = tree.frame_plan([f for r in model.pair_records for f in (r.frame1, r.frame2)])
    joint_frames = tree.frame_plan([f for r in model.records for f in (r.frame1, r.frame2)])
    return ModelPlans(rows, tree.frame_plan(rows.frames), pair_frames, joint_frames,
                      all(p.pair.planar for p in model.pair_records),
                      build_loads_plan(model, model.linkage.elements),
                      unsupported_reason(model, kinematics_only=True), unsupported_reason(model))


def _configuration_from_poses(tree: PinTree, edges: list[tuple[Joint, str, str, bool]],
                              joint_pin: dict[str, tuple[int, bool]], poses: dict[str, Pose]) -> FloatArray:
    q = tree.neutral()
    for j, pb, cb, rev in edges:
        jid, _ = joint_pin[j.name]
        if jid < 0:
            continue
        X_12 = j.frame1.inverse() * poses[j.body1].inverse() * poses[j.body2] * j.frame2
        qj = pin_coordinates(j.type, rev, X_12, j.pitch)
        iq, nqj, _, _ = tree.joint_index(jid)
        q[iq:iq + nqj] = qj
    return q


def configuration_from_body_poses(model: Model, poses: Mapping[str, tuple[FloatArray, FloatArray]],
                                  contact_parameters: Mapping[str, Any] | None = None) -> FloatArray:
    """The configuration (nq,) of ``model`` whose tree joints best realise the given world poses
    of the bodies (rotation (3, 3), origin (3,)) - e.g. to carry a configuration over to a variant
    of a linkage with some bodies removed (bodies missing from ``poses`` keep their design pose);
    ``contact_parameters``: pair -> its contact parameters, one array or (s1, s2) as
    :func:`linkage.contact_parameters` returns them (default: the design values)."""
    full = {b.name: b.design_pose for b in model.linkage.bodies}
    for name, (R, p) in poses.items():
        if name in full:
            full[name] = Pose(R, p)
    edges = []
    joint_pin = {}
    for rec in model.records:
        if rec.is_tree:
            j = rec.joint
            rev = rec.reversed
            pb, cb = (j.body2, j.body1) if rev else (j.body1, j.body2)
            edges.append((j, pb, cb, rev))
            joint_pin[j.name] = (rec.pin_joint, rev)
    q = _configuration_from_poses(model.tree, edges, joint_pin, full)
    for prec in model.pair_records:
        values = (contact_parameters or {}).get(prec.name)
        if isinstance(values, tuple):            # (s1, s2) as linkage.contact_parameters gives them
            values = np.concatenate([np.atleast_1d(v) for v in values])
        q[prec.iq:prec.iq + prec.pair.n_params] = (prec.pair.params1 + prec.pair.params2) if values is None else values
    return q


def _row_units(jt: JointType) -> list[bool]:
    """Which closure rows of a cut joint of type ``jt`` are lengths (see constraints.py)."""
    return {
        JointType.SPHERIC: [True] * 3,
        JointType.UNIVERSAL: [True] * 3 + [False],
        JointType.REVOLUTE: [True] * 3 + [False] * 2,
        JointType.CYLINDRIC: [True] * 2 + [False] * 2,
        JointType.PRISMATIC: [True] * 2 + [False] * 3,
        JointType.SCREW: [True] * 2 + [False] * 2 + [True],
        JointType.PLANAR: [True] + [False] * 2,
        JointType.RIGID: [True] * 3 + [False] * 3,
    }[jt]


def _length_scale(linkage: Linkage) -> float:
    pts = []
    for j in linkage.joints:
        pts.append(linkage.body(j.body1).design_pose.act(j.frame1.translation))
    for p in linkage.points:
        pts.append(linkage.body(p.body).design_pose.act(p.position))
    if len(pts) < 2:
        return 1.0
    P = np.array(pts)
    span = float(np.max(np.linalg.norm(P - P.mean(axis=0), axis=1)))
    return span if span > 1e-12 else 1.0


__all__ = ["Model", "Data", "JointRecord", "PairRecord", "LoopInfo", "ModelPlans", "workspace",
           "compile_linkage", "configuration_from_body_poses"]
