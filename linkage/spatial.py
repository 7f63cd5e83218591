"""Rigid transforms in plain numpy (no Pinocchio here; ``_pin.py`` converts at the boundary).

``Pose`` X_AB holds the rotation R_AB (3, 3) and the translation p_AB [m] of frame B in frame A,
so that ``X_AB.act(p_B) = R_AB @ p_B + p_AB`` is point p expressed in A.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import ModelError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Pose:
    """Rigid transform X_AB: rotation (3, 3) and translation (3,) [m] of frame B in frame A."""

    rotation: FloatArray
    translation: FloatArray

    def __post_init__(self) -> None:
        R = np.array(self.rotation, dtype=float).reshape(3, 3)
        p = np.array(self.translation, dtype=float).reshape(3)
        if not (np.all(np.isfinite(R)) and np.all(np.isfinite(p))):
            raise ModelError("pose has non-finite entries")
        if np.linalg.norm(R.T @ R - np.eye(3)) > 1e-8 or np.linalg.det(R) < 0:
            raise ModelError(f"pose rotation is not a proper rotation matrix:\n{R}")
        R.setflags(write=False)
        p.setflags(write=False)
        object.__setattr__(self, "rotation", R)
        object.__setattr__(self, "translation", p)

    @staticmethod
    def identity() -> "Pose":
        return Pose(np.eye(3), np.zeros(3))

    def __mul__(self, other: "Pose") -> "Pose":
        return Pose(self.rotation @ other.rotation, self.rotation @ other.translation + self.translation)

    def inverse(self) -> "Pose":
        Rt = self.rotation.T
        return Pose(Rt, -Rt @ self.translation)

    def act(self, point: ArrayLike) -> FloatArray:
        """Point given in B, returned in A [m]."""
        p: FloatArray = np.asarray(point, dtype=float)
        return self.rotation @ p + self.translation

    def homogeneous(self) -> FloatArray:
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.translation
        return T

    def isclose(self, other: "Pose", atol: float = 1e-9) -> bool:
        return bool(np.allclose(self.rotation, other.rotation, atol=atol)
                    and np.allclose(self.translation, other.translation, atol=atol))


def as_pose(frame: Any, what: str = "frame") -> Pose:
    """Accept a Pose, a pin.SE3-like object (``.rotation``/``.translation``), a 4x4 matrix,
    or a 3-tuple of points (origin, point on +z, point in the x-z half-plane with x > 0)."""
    if isinstance(frame, Pose):
        return frame
    if hasattr(frame, "rotation") and hasattr(frame, "translation"):
        return Pose(np.asarray(frame.rotation), np.asarray(frame.translation))
    arr = np.asarray(frame, dtype=float)
    if arr.shape == (4, 4):
        return Pose(arr[:3, :3], arr[:3, 3])
    if arr.shape == (3, 3):
        return frame_from_three_points(arr[0], arr[1], arr[2], what=what)
    if arr.shape == (3,):
        return Pose(np.eye(3), arr)
    raise ModelError(f"{what}: cannot read a frame from {frame!r} (give a Pose, a pin.SE3, a 4x4 "
                     "matrix, an origin (3,) or three points (origin, +z point, x-z point))")


def frame_from_three_points(origin: ArrayLike, z_point: ArrayLike, x_point: ArrayLike,
                            what: str = "frame", min_distance: float = 1e-9) -> Pose:
    """IMP-style frame from three points: origin, a point on +z, a point in the half-plane
    bounded by the z axis that contains +x. Raises ModelError for degenerate data."""
    o = np.asarray(origin, dtype=float).reshape(3)
    z = np.asarray(z_point, dtype=float).reshape(3) - o
    x = np.asarray(x_point, dtype=float).reshape(3) - o
    scale = max(1.0, float(np.linalg.norm(o)))
    nz = np.linalg.norm(z)
    if nz <= min_distance * scale:
        raise ModelError(f"{what}: the +z point coincides with the origin (zero-length axis)")
    z = z / nz
    x = x - (x @ z) * z
    nx = np.linalg.norm(x)
    if nx <= min_distance * scale:
        raise ModelError(f"{what}: the x-z point lies on the z axis, so +x is undefined "
                         "(degenerate three-point frame)")
    x = x / nx
    y = np.cross(z, x)
    return Pose(np.column_stack([x, y, z]), o)


def frame_from_axis(origin: ArrayLike, axis: ArrayLike, what: str = "frame") -> Pose:
    """A frame at ``origin`` whose +z is ``axis`` (x chosen perpendicular, deterministic)."""
    a = np.asarray(axis, dtype=float).reshape(3)
    n = np.linalg.norm(a)
    if n < 1e-12:
        raise ModelError(f"{what}: zero-length axis")
    z = a / n
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = helper - (helper @ z) * z
    x /= np.linalg.norm(x)
    return Pose(np.column_stack([x, np.cross(z, x), z]), np.asarray(origin, dtype=float))


def rot_x(angle: float) -> FloatArray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> FloatArray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> FloatArray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(v: Sequence[float] | FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def wrap_angle(a: Any) -> Any:
    """Wrap angles [rad] to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a, dtype=float), 2.0 * np.pi)


__all__ = ["Pose", "as_pose", "frame_from_three_points", "frame_from_axis", "rot_x", "rot_y",
           "rot_z", "skew", "wrap_angle"]
