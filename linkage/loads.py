"""Evaluation of the applied loads of a linkage at a state: generalised forces, potential
energy, element forces, and the wrench each load puts on each body (world axes, moments about
the world origin) for joint reactions and body balances."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ._pin import FramePlan
from .compiled import Data, Model, workspace
from .constraints import body_poses, joint_variable_rows
from .exceptions import ModelError
from .forces import (BlankevoortLaw, BodyTorque, JointDamper, JointForce, JointSpring, Ligament,
                     PointDamper, PointForce, PointSpring)
from .joints import joint_variables
from .model import Point
from .timeloads import TimeForce, TimeJointForce, TimeTorque

FloatArray = NDArray[np.float64]

#: Cached lookups of :func:`evaluate_loads` for a model's own elements: points by name, the pin
#: frames to evaluate, point name -> row in those frames, body name -> row, spring laws by name.
_LoadsPlan = tuple[dict[str, Point], FramePlan, dict[str, int], dict[str, int], "_TwoPointPlan"]


@dataclass(frozen=True, slots=True)
class _TwoPointPlan:
    """Two-point elements of an element list: (position in the list, element, kind, law | None for
    a damper) and the rows of their two points in the frame list."""

    elements: tuple[tuple[int, Any, str, Any], ...]
    ia: NDArray[np.int64]
    ib: NDArray[np.int64]

    def __bool__(self) -> bool:
        return bool(self.elements)


def build_loads_plan(model: Model, elems: Sequence[Any]) -> _LoadsPlan:
    """Point, frame and law lookups of ``elems`` (for the linkage's own elements this is built
    once by :func:`linkage.compile_linkage`).

    Raises
    ------
    ModelError
        Two elements of one name (their states would overwrite each other in every output), or
        an element on a point the model does not have (both named)."""
    seen: set[str | None] = set()
    for e in elems:
        name = getattr(e, "name", None)
        if name is not None and name in seen:
            raise ModelError(f"two elements are named {name!r}; element names must be unique")
        seen.add(name)
        for n in _points_of(e):
            if n not in model.point_frames:
                raise ModelError(f"element {name!r}: unknown point {n!r}; known: {sorted(model.point_frames)}")
    needed = sorted({n for e in elems for n in _points_of(e)})
    body_names = sorted({e.body for e in elems if isinstance(e, (BodyTorque, TimeTorque))})
    frames = model.tree.frame_plan([model.frame_of_point(n) for n in needed] + [model.body_frames[b] for b in body_names])
    idx = {n: k for k, n in enumerate(needed)}
    tp: list[tuple[int, Any, str, Any]] = []
    for k, e in enumerate(elems):
        if isinstance(e, PointSpring):
            tp.append((k, e, "spring", e.law()))
        elif isinstance(e, PointDamper):
            tp.append((k, e, "damper", None))
        elif isinstance(e, Ligament):
            tp.append((k, e, "ligament", e.law))
    two_point = _TwoPointPlan(tuple(tp), np.array([idx[t[1].point_a] for t in tp], dtype=np.int64),
                              np.array([idx[t[1].point_b] for t in tp], dtype=np.int64))
    return ({p.name: p for p in model.linkage.points}, frames, idx,
            {b: len(needed) + k for k, b in enumerate(body_names)}, two_point)


@dataclass(frozen=True, slots=True)
class ElementState:
    """One element at a state: ``force`` is the tension [N] of a two-point element, the
    magnitude of an applied load, or the joint-variable forces of a joint element; ``length``
    [m] for two-point elements (else NaN is never used: None)."""

    name: str
    kind: str
    force: float | tuple[float, ...]
    length: float | None = None
    slack: bool = False
    energy: float = 0.0


@dataclass(slots=True)
class LoadEvaluation:
    """Loads at (q, v). Q: generalised applied force (nv,); potential [J]; elements: states;
    body_wrenches: body -> (6,) [F (N, world), M about world origin (N m)], from external loads,
    two-point elements and gravity; joint_wrenches: joint -> (6,) wrench on its body 2 from the
    joint's own elements (the opposite acts on body 1)."""

    Q: FloatArray
    potential: float
    elements: list[ElementState]
    body_wrenches: dict[str, FloatArray]
    joint_wrenches: dict[str, FloatArray]
    conservative: bool          # every position-dependent load derives from ``potential``
    dissipative: bool = False   # velocity-dependent (damping) loads present


def joint_dual_wrench(model: Model, q: FloatArray, joint: str, f: FloatArray, data: Data | None = None) -> FloatArray:
    """Wrench (6,) on body 2 (world axes, moment about the world origin) that does the work
    f . dx of generalised forces ``f`` on the variables x of ``joint``; body 1 gets the opposite."""
    rec = model.record(joint)
    p, R = model.tree.frame_poses(q, [rec.frame1, rec.frame2], workspace(model, data).pin)
    R12 = R[0].T @ R[1]
    p12 = R[0].T @ (p[1] - p[0])
    _, D = joint_variables(rec.type, R12, p12, rec.joint.pitch)
    w_loc = D.T @ np.asarray(f, dtype=float)          # (F, M) in J2 axes about the J2 origin
    F = R[1] @ w_loc[:3]
    M = R[1] @ w_loc[3:] + np.cross(p[1], F)
    return np.concatenate([F, M])


def _cross3(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _add(store: dict[str, FloatArray] | None, body: str, F: FloatArray, point: FloatArray,
         M: FloatArray | None = None) -> None:
    if store is None:
        return
    w = store.setdefault(body, np.zeros(6))
    w[:3] += F
    w[3:] += _cross3(point, F) + (0.0 if M is None else M)


def evaluate_loads(model: Model, q: FloatArray, v: FloatArray | None = None, *,
                   elements: Sequence[Any] | None = None, gravity: bool = True,
                   wrenches: bool = True, t: float = 0.0, data: Data | None = None) -> LoadEvaluation:
    """Generalised applied forces and potential energy of ``elements`` (default: the linkage's)
    and gravity at (q, v) (v = 0 if omitted: dampers then give nothing). ``wrenches=False``
    skips the per-body wrenches (only Q and the potential are then filled). Time-dependent
    loads (:mod:`linkage.timeloads`) are evaluated at time ``t`` [s] and make the set
    non-conservative. ``data``: a workspace (:meth:`Model.create_data`; default: a new one)."""
    q = model.check_configuration(q)
    data = workspace(model, data)
    nv = model.nv
    vv = np.zeros(nv) if v is None else model.check_velocity(v)
    elems = model.linkage.elements if elements is None else elements
    Q = np.zeros(nv)
    V = 0.0
    states: list[ElementState] = []
    bw: dict[str, FloatArray] | None = {} if wrenches else None
    jw: dict[str, FloatArray] = {}
    conservative = True
    dissipative = False
    plan = model.plans.loads if elements is None else build_loads_plan(model, elems)
    points, frames, idx, bidx, two_point = plan
    if frames.frames:
        P, R_pts, J = model.tree.frame_jacobians(q, frames, data.pin)
    # two-point elements: geometry and length rates for all of them in a few array operations
    tp_state: dict[int, ElementState] = {}
    if two_point:
        ia_all, ib_all = two_point.ia, two_point.ib
        d_all = P[ib_all] - P[ia_all]
        L_all = np.sqrt(np.einsum("ij,ij->i", d_all, d_all))
        if np.min(L_all) < 1e-12:
            bad = two_point.elements[int(np.argmin(L_all))][1].name
            raise ModelError(f"element {bad!r}: its two points coincide (zero length)")
        u_all = d_all / L_all[:, None]
        uJ_all = np.einsum("ni,nij->nj", u_all, J[ib_all, :3] - J[ia_all, :3])   # dL/dv, (n, nv)
        Ldot_all = (uJ_all @ vv).tolist()
        L_list = L_all.tolist()
        T_all = np.zeros(len(L_list))
        for i2, (k_e, e, kind, law) in enumerate(two_point.elements):
            L = L_list[i2]
            L_dot = Ldot_all[i2]
            if law is None:                                    # a damper
                T, E = e.damping_Ns_per_m * L_dot, 0.0
                dissipative = True
            else:
                T, E = law.force(L), law.energy(L)
                if type(law) is BlankevoortLaw and law.damping_Ns > 0:
                    T += law.damping_force(L, L_dot)
                    dissipative = True
            T_all[i2] = T
            V += E
            if bw is not None:
                u = u_all[i2]
                _add(bw, points[e.point_a].body, T * u, P[ia_all[i2]])
                _add(bw, points[e.point_b].body, -T * u, P[ib_all[i2]])
            tp_state[k_e] = ElementState(e.name, kind, float(T), L, kind == "ligament" and T == 0.0, float(E))
    for k_e, e in enumerate(elems):
        if k_e in tp_state:
            states.append(tp_state[k_e])
        elif isinstance(e, PointForce):
            ip = idx[e.point]
            if e.direction is not None:
                u = np.asarray(e.direction, dtype=float)
                u = u / np.linalg.norm(u)
                V -= e.magnitude_N * float(u @ P[ip])
            else:
                assert e.along is not None   # PointForce.validate: exactly one of direction / along
                d = P[idx[e.along[1]]] - P[idx[e.along[0]]]
                nrm = np.linalg.norm(d)
                if nrm < 1e-12:
                    raise ModelError(f"force {e.name!r}: the points of its line of action coincide")
                u = d / nrm
                conservative = False
            F = e.magnitude_N * u
            Q += J[ip, :3].T @ F
            _add(bw, points[e.point].body, F, P[ip])
            states.append(ElementState(e.name, "force", float(e.magnitude_N)))
        elif isinstance(e, BodyTorque):
            if e.axis is not None:
                u = np.asarray(e.axis, dtype=float)
                u = u / np.linalg.norm(u)
            else:
                assert e.along is not None   # BodyTorque.validate: exactly one of axis / along
                d = P[idx[e.along[1]]] - P[idx[e.along[0]]]
                u = d / np.linalg.norm(d)
            M = e.magnitude_Nm * u
            Q += J[bidx[e.body], 3:].T @ M
            _add(bw, e.body, np.zeros(3), np.zeros(3), M)
            conservative = False   # a constant torque on a body that turns in 3D has no potential
            states.append(ElementState(e.name, "torque", float(e.magnitude_Nm)))
        elif isinstance(e, TimeForce):
            ip = idx[e.point]
            u = np.asarray(e.direction, dtype=float)
            u = u / np.linalg.norm(u)
            if e.frame == "body":
                u = R_pts[ip] @ u
            F = float(e.waveform(t)) * u
            Q += J[ip, :3].T @ F
            _add(bw, points[e.point].body, F, P[ip])
            conservative = False
            states.append(ElementState(e.name, "time_force", float(e.waveform(t))))
        elif isinstance(e, TimeTorque):
            u = np.asarray(e.axis, dtype=float)
            u = u / np.linalg.norm(u)
            ib = bidx[e.body]
            if e.frame == "body":
                u = R_pts[ib] @ u
            M = float(e.waveform(t)) * u
            Q += J[ib, 3:].T @ M
            _add(bw, e.body, np.zeros(3), np.zeros(3), M)
            conservative = False
            states.append(ElementState(e.name, "time_torque", float(e.waveform(t))))
        elif isinstance(e, TimeJointForce):
            _, D, _ = joint_variable_rows(model, q, [e.joint], data)
            f = np.zeros(D.shape[0])
            if not 0 <= e.index < f.size:
                raise ModelError(f"time joint force {e.name!r}: joint {e.joint!r} has {f.size} variables")
            f[e.index] = float(e.waveform(t))
            Q += D.T @ f
            if wrenches:
                jw[e.joint] = jw.get(e.joint, np.zeros(6)) + joint_dual_wrench(model, q, e.joint, f, data)
            conservative = False
            states.append(ElementState(e.name, "time_joint_force", tuple(float(x) for x in f)))
        elif isinstance(e, (JointSpring, JointDamper, JointForce)):
            x, D, is_angle = joint_variable_rows(model, q, [e.joint], data)
            n = len(x)
            vals = e.stiffness if isinstance(e, JointSpring) else (e.damping if isinstance(e, JointDamper) else e.values)
            if len(vals) != n:
                raise ModelError(f"element {e.name!r}: joint {e.joint!r} has {n} variables, got {len(vals)} values")
            f = np.zeros(n)
            E = 0.0
            if isinstance(e, JointSpring):
                for k in range(n):
                    vk = vals[k]
                    if vk is not None:
                        dx = x[k] - e.free_values[k]
                        if is_angle[k]:
                            dx = float(np.angle(np.exp(1j * dx)))
                        f[k] = -vk * dx
                        E += 0.5 * vk * dx * dx
            elif isinstance(e, JointDamper):
                xd = D @ vv
                for k in range(n):
                    vk = vals[k]
                    if vk is not None:
                        f[k] = -vk * xd[k]
                dissipative = True
            else:
                for k in range(n):
                    vk = vals[k]
                    if vk is not None:
                        f[k] = vk
                if model.record(e.joint).linear_in_q:
                    # constant forces on coordinates derive from V = -f . x (x unwrapped: tree coordinates)
                    E = -float(f @ x)
                else:
                    conservative = False
            Q += D.T @ f
            V += E
            if wrenches:
                jw[e.joint] = jw.get(e.joint, np.zeros(6)) + joint_dual_wrench(model, q, e.joint, f, data)
            kind = {JointSpring: "joint_spring", JointDamper: "joint_damper", JointForce: "joint_force"}[type(e)]
            states.append(ElementState(e.name, kind, tuple(float(t) for t in f), None, False, float(E)))
        else:
            raise ModelError(f"unknown force element {e!r}")
    if two_point:
        Q -= T_all @ uJ_all
    if gravity and any(b.mass for b in model.linkage.bodies):
        g = np.asarray(model.linkage.gravity, dtype=float)
        if np.any(g != 0):
            tau_g, _ = model.tree.rnea(q, np.zeros(nv), np.zeros(nv), [], with_forces=False, data=data.pin)
            Q -= tau_g
            V += model.tree.potential_energy(q, data.pin)
            if wrenches:
                poses = body_poses(model, q, data)
                for b in model.linkage.bodies:
                    if b.mass is None or b.is_ground:
                        continue
                    R, p = poses[b.name]
                    _add(bw, b.name, b.mass * g, R @ b.com + p)
    return LoadEvaluation(Q, float(V), states, bw or {}, jw, conservative, dissipative)


def loads_are_conservative(model: Model, elements: Sequence[Any] | None = None) -> bool:
    """Whether every load of ``elements`` (default: the linkage's) derives from the potential of
    :func:`evaluate_loads` (its ``conservative`` flag, which depends on the kinds of element only,
    never on the state): False with a follower force (PointForce ``along``), a BodyTorque, a
    time-dependent load, or a JointForce on a joint whose variables are not tree coordinates."""
    elems = model.linkage.elements if elements is None else elements
    for e in elems:
        if isinstance(e, PointForce) and e.along is not None:
            return False
        if isinstance(e, (BodyTorque, TimeForce, TimeTorque, TimeJointForce)):
            return False
        if isinstance(e, JointForce) and not model.record(e.joint).linear_in_q:
            return False
    return True


def _points_of(e: Any) -> list[str]:
    if isinstance(e, (PointSpring, Ligament, PointDamper)):
        return [e.point_a, e.point_b]
    if isinstance(e, PointForce):
        return [e.point] + list(e.along or ())
    if isinstance(e, TimeForce):
        return [e.point]
    if isinstance(e, BodyTorque):
        return list(e.along or ())
    return []


__all__ = ["ElementState", "LoadEvaluation", "evaluate_loads", "joint_dual_wrench", "loads_are_conservative"]
