"""Joint motions X_J1J2(variables), their inverse (variables from a relative pose, with exact
derivatives), and the mapping of each joint type onto Pinocchio tree joints."""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .model import UNIVERSAL_OFFSET, JointType
from .spatial import Pose, rot_x, rot_y, rot_z, skew

FloatArray = NDArray[np.float64]


def joint_motion(jt: JointType, values: FloatArray, pitch: float = 0.0) -> Pose:
    """X_J1J2 for joint variables ``values`` (SI) of a joint of type ``jt``."""
    x = np.asarray(values, dtype=float)
    z3 = np.zeros(3)
    if jt is JointType.REVOLUTE:
        return Pose(rot_z(x[0]), z3)
    if jt is JointType.PRISMATIC:
        return Pose(np.eye(3), np.array([0.0, 0.0, x[0]]))
    if jt is JointType.CYLINDRIC:
        return Pose(rot_z(x[0]), np.array([0.0, 0.0, x[1]]))
    if jt is JointType.SCREW:
        return Pose(rot_z(x[0]), np.array([0.0, 0.0, pitch * x[0]]))
    if jt is JointType.SPHERIC:
        return Pose(rot_x(x[0]) @ rot_y(x[1]) @ rot_z(x[2]), z3)
    if jt is JointType.UNIVERSAL:
        return Pose(rot_z(x[0]) @ UNIVERSAL_OFFSET.rotation @ rot_z(x[1]), z3)
    if jt is JointType.PLANAR:
        return Pose(rot_z(x[2]), np.array([x[0], x[1], 0.0]))
    return Pose.identity()


def _atan2_with_derivative(y: float, x: float, dy: FloatArray, dx: FloatArray) -> tuple[float, FloatArray]:
    n = x * x + y * y
    if n == 0.0:
        return 0.0, np.zeros_like(dy)
    return float(np.arctan2(y, x)), (x * dy - y * dx) / n


def joint_variables(jt: JointType, R: FloatArray, p: FloatArray, pitch: float = 0.0
                    ) -> tuple[FloatArray, FloatArray]:
    """Variables of a joint whose relative pose is X_J1J2 = (R, p), and their derivatives with
    respect to the relative twist of J2 w.r.t. J1 expressed in J2 (v, omega): shape (k,), (k, 6).

    Angles are returned in (-pi, pi]; the screw angle takes the branch nearest to the slide / pitch.
    Off the joint's motion manifold the values are the natural projection (e.g. the atan2 of the
    rotation about z), and the derivatives are exact derivatives of that projection.
    """
    # Directional derivatives for the 6 basis twists: dR_k = R [w_k]x, dp_k = R v_k.
    dR = np.zeros((6, 3, 3))
    dp = np.zeros((6, 3))
    dp[:3] = R.T  # dp_k = R e_k -> column k of R, i.e. row k of R.T
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        dR[3 + k] = R @ skew(e)
    if jt is JointType.RIGID:
        return np.zeros(0), np.zeros((0, 6))
    if jt in (JointType.REVOLUTE, JointType.CYLINDRIC, JointType.SCREW, JointType.PLANAR):
        th, dth = _atan2_with_derivative(R[1, 0], R[0, 0], dR[:, 1, 0], dR[:, 0, 0])
        if jt is JointType.REVOLUTE:
            return np.array([th]), dth[None, :]
        if jt is JointType.CYLINDRIC:
            return np.array([th, p[2]]), np.vstack([dth, dp[:, 2]])
        if jt is JointType.SCREW:
            turns = np.round((p[2] / pitch - th) / (2.0 * np.pi))
            return np.array([th + 2.0 * np.pi * turns]), dth[None, :]
        return np.array([p[0], p[1], th]), np.vstack([dp[:, 0], dp[:, 1], dth])
    if jt is JointType.PRISMATIC:
        return np.array([p[2]]), dp[:, 2][None, :]
    if jt is JointType.SPHERIC:
        a, da = _atan2_with_derivative(-R[1, 2], R[2, 2], -dR[:, 1, 2], dR[:, 2, 2])
        c, dc = _atan2_with_derivative(-R[0, 1], R[0, 0], -dR[:, 0, 1], dR[:, 0, 0])
        s = float(np.clip(R[0, 2], -1.0, 1.0))
        cb = np.hypot(R[1, 2], R[2, 2])
        b = float(np.arctan2(s, cb))
        db = dR[:, 0, 2] / cb if cb > 1e-12 else np.zeros(6)
        return np.array([a, b, c]), np.vstack([da, db, dc])
    if jt is JointType.UNIVERSAL:
        t1, d1 = _atan2_with_derivative(R[0, 2], -R[1, 2], dR[:, 0, 2], -dR[:, 1, 2])
        t2, d2 = _atan2_with_derivative(R[2, 0], R[2, 1], dR[:, 2, 0], dR[:, 2, 1])
        return np.array([t1, t2]), np.vstack([d1, d2])
    raise AssertionError(jt)


# ---------------------------------------------------------------------- Pinocchio tree joints
#: Joint types whose Pinocchio coordinates are the joint variables themselves (both directions).
LINEAR_TREE_TYPES = (JointType.REVOLUTE, JointType.PRISMATIC, JointType.CYLINDRIC,
                     JointType.SCREW, JointType.UNIVERSAL)


def pin_tree_joint(jt: JointType, reversed_: bool) -> tuple[str, Pose]:
    """Pinocchio motion kind and the fixed transform that follows it, such that
    ``pin_motion(q) * post`` is X_J1J2 (forward) or X_J2J1 (reversed, tree goes body2 -> body1)."""
    kinds = {
        JointType.REVOLUTE: ("RZ", "RZ-"), JointType.PRISMATIC: ("PZ", "PZ-"),
        JointType.CYLINDRIC: ("CYL", "CYL-"), JointType.SCREW: ("HZ", "HZ-"),
        JointType.SPHERIC: ("SPH", "SPH"), JointType.UNIVERSAL: ("UNIV", "UNIV-"),
        JointType.PLANAR: ("PLANAR", "PLANAR"),
    }
    kind = kinds[jt][1 if reversed_ else 0]
    if jt is JointType.UNIVERSAL:
        return kind, UNIVERSAL_OFFSET.inverse() if reversed_ else UNIVERSAL_OFFSET
    return kind, Pose.identity()


def pin_coordinates(jt: JointType, reversed_: bool, X_12: Pose, pitch: float = 0.0) -> FloatArray:
    """Pinocchio configuration (nq_j,) of a tree joint that realises relative pose X_J1J2
    (projected onto the joint's motion manifold)."""
    values, _ = joint_variables(jt, X_12.rotation, X_12.translation, pitch)
    if jt in (JointType.REVOLUTE, JointType.PRISMATIC, JointType.CYLINDRIC, JointType.SCREW):
        return values
    if jt is JointType.UNIVERSAL:
        return values[::-1].copy() if reversed_ else values
    X = X_12.inverse() if reversed_ else X_12
    if jt is JointType.SPHERIC:
        return _quaternion_xyzw(X.rotation)
    if jt is JointType.PLANAR:
        th = np.arctan2(X.rotation[1, 0], X.rotation[0, 0])
        return np.array([X.translation[0], X.translation[1], np.cos(th), np.sin(th)])
    raise AssertionError(jt)


def _quaternion_xyzw(R: FloatArray) -> FloatArray:
    """Unit quaternion (x, y, z, w) of rotation matrix R (Shepperd's method)."""
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s
    q: FloatArray = np.array([x, y, z, w], dtype=float)
    return q / np.linalg.norm(q)


__all__ = ["joint_motion", "joint_variables", "pin_tree_joint", "pin_coordinates", "LINEAR_TREE_TYPES"]
