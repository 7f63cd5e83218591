"""The only module that calls Pinocchio: model assembly and the few kinematic queries we need.

Pitfalls handled here (../shared/PINOCCHIO_NOTES.md section 10): Data is created only after the
model is final; joint axes are normalised before they reach pin; live views (``data.oMf``,
``data.J``) are copied before they leave this module; Python lists are converted to arrays.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, TypeAlias

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .spatial import Pose

FloatArray = NDArray[np.float64]

_Z = np.array([0.0, 0.0, 1.0])


def _se3(X: Pose) -> "pin.SE3":
    return pin.SE3(np.array(X.rotation), np.array(X.translation))


def _make_joint(kind: str, pitch: float) -> "pin.JointModel":
    """Pinocchio joint for one of our tree-joint motion kinds ('-' = about/along -z)."""
    if kind == "RZ":
        return pin.JointModelRZ()
    if kind == "RZ-":
        return pin.JointModelRevoluteUnaligned(-_Z)
    if kind == "PZ":
        return pin.JointModelPZ()
    if kind == "PZ-":
        return pin.JointModelPrismaticUnaligned(-_Z)
    if kind in ("CYL", "CYL-"):
        sign = 1.0 if kind == "CYL" else -1.0
        jc = pin.JointModelComposite(2)
        jc.addJoint(pin.JointModelRevoluteUnaligned(sign * _Z))
        jc.addJoint(pin.JointModelPrismaticUnaligned(sign * _Z))
        return jc
    if kind == "HZ":
        return pin.JointModelHelicalUnaligned(_Z, pitch)
    if kind == "HZ-":
        return pin.JointModelHelicalUnaligned(-_Z, pitch)
    if kind == "SPH":
        return pin.JointModelSpherical()
    if kind == "UNIV":
        return pin.JointModelUniversal(_Z, np.array([0.0, -1.0, 0.0]))
    if kind == "UNIV-":
        return pin.JointModelUniversal(-_Z, np.array([0.0, -1.0, 0.0]))
    if kind == "PLANAR":
        return pin.JointModelPlanar()
    raise ValueError(f"internal: unknown pin joint kind {kind!r}")


#: Pinocchio's workspace type (one per thread; made by :meth:`PinTree.create_data`).
PinData: TypeAlias = "pin.Data"


@dataclass(frozen=True, slots=True)
class FramePlan:
    """A list of Pinocchio frames split, once, into those carried by moving joints
    (``moving``: (position in the list, frame id)) and those on the universe, whose constant world
    poses are ``p0`` (n, 3) [m] and ``R0`` (n, 3, 3) (their Jacobians are zero)."""

    frames: tuple[int, ...]
    moving: tuple[tuple[int, int], ...]
    p0: FloatArray
    R0: FloatArray


class PinTree:
    """A Pinocchio tree model, assembled step by step, then finalised and read-only.

    The workspace (``pin.Data``) is not part of the tree: every evaluation takes one (``data``,
    from :meth:`create_data`; one per thread). Passing ``data=None`` makes a fresh one for the
    call (thread-safe, but 30-80 us per call)."""

    def __init__(self, name: str) -> None:
        self.model = pin.Model()
        self.model.name = name
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
        self.n_extra = 0          # Euclidean coordinates appended after Pinocchio's (contact parameters)
        #: (motion kind, pitch) of every pin joint (index 0: the universe, None); read by the tracer
        self.joint_kinds: list[tuple[str, float] | None] = [None]
        self._final = False

    # ------------------------------------------------------------------ assembly
    def _assembling(self) -> None:
        if self._final:
            raise RuntimeError("internal: PinTree is finalised (read-only)")

    def add_joint(self, parent: int, placement: Pose, kind: str, name: str, pitch: float = 0.0) -> int:
        self._assembling()
        unbounded = 1e308          # Pinocchio's own default for "no limit"
        nq_guess = {"SPH": 4, "UNIV": 2, "UNIV-": 2, "CYL": 2, "CYL-": 2, "PLANAR": 4}.get(kind, 1)
        nv_guess = {"SPH": 3, "UNIV": 2, "UNIV-": 2, "CYL": 2, "CYL-": 2, "PLANAR": 3}.get(kind, 1)
        jid = int(self.model.addJoint(parent, _make_joint(kind, pitch), _se3(placement), name,
                                      np.full(nv_guess, unbounded), np.full(nv_guess, unbounded),
                                      np.full(nq_guess, -unbounded), np.full(nq_guess, unbounded)))
        self.joint_kinds.append((kind, float(pitch)))
        return jid

    def add_axis_joint(self, parent: int, placement: Pose, kind: str, axis: FloatArray, name: str) -> int:
        """A one-degree-of-freedom joint, ``kind`` "revolute" or "prismatic", about / along the
        unit vector ``axis`` (3,) of its own frame; returns its id."""
        self._assembling()
        a = np.asarray(axis, dtype=float)
        a = a / np.linalg.norm(a)       # pin does not normalise unaligned axes (section 10.10)
        jm = pin.JointModelRevoluteUnaligned(a) if kind == "revolute" else pin.JointModelPrismaticUnaligned(a)
        unbounded = 1e308
        jid = int(self.model.addJoint(parent, jm, _se3(placement), name, np.full(1, unbounded),
                                      np.full(1, unbounded), np.full(1, -unbounded), np.full(1, unbounded)))
        self.joint_kinds.append(("R_AXIS" if kind == "revolute" else "P_AXIS", 0.0))
        return jid

    def add_inertia(self, joint: int, mass: float, com: FloatArray, inertia: FloatArray,
                    placement: Pose) -> None:
        self._assembling()
        I = pin.Inertia(float(mass), np.array(com, dtype=float), np.array(inertia, dtype=float))
        self.model.appendBodyToJoint(joint, I, _se3(placement))

    def add_frame(self, name: str, joint: int, placement: Pose) -> int:
        self._assembling()
        return int(self.model.addFrame(pin.Frame(name, joint, _se3(placement), pin.FrameType.OP_FRAME)))

    def set_gravity(self, g: Sequence[float]) -> None:
        self._assembling()
        self.model.gravity = pin.Motion(np.concatenate([np.asarray(g, dtype=float), np.zeros(3)]))

    def add_extra_coordinates(self, n: int) -> int:
        """Append n Euclidean coordinates (q and v) after Pinocchio's; returns the first index
        (the same in q and in v counted from the end of Pinocchio's part)."""
        self._assembling()
        first = self.n_extra
        self.n_extra += n
        return first

    def finalize(self) -> None:
        """End the assembly: sizes and the constant poses of frames on the universe are fixed."""
        self._final = True
        self._nqp = int(self.model.nq)
        self._nvp = int(self.model.nv)
        self._nq, self._nv = self._nqp + self.n_extra, self._nvp + self.n_extra   # sizes, fixed from here
        m = self.model
        self._frame_parent = np.array([int(f.parentJoint) for f in m.frames], dtype=np.int64)
        self._frame_p = np.array([np.array(f.placement.translation) for f in m.frames]).reshape(-1, 3)
        self._frame_R = np.array([np.array(f.placement.rotation) for f in m.frames]).reshape(-1, 3, 3)
        for a in (self._frame_parent, self._frame_p, self._frame_R):
            a.setflags(write=False)

    def create_data(self) -> "PinData":
        """A fresh Pinocchio workspace for this tree."""
        return self.model.createData()

    def frame_plan(self, frames: Sequence[int]) -> FramePlan:
        """The :class:`FramePlan` of ``frames`` (build the plans of hot paths once, at compile time)."""
        key = tuple(int(f) for f in frames)
        moving = tuple((k, f) for k, f in enumerate(key) if self._frame_parent[f] != 0)
        p0 = np.zeros((len(key), 3))
        R0 = np.zeros((len(key), 3, 3))
        for k, f in enumerate(key):
            if self._frame_parent[f] == 0:
                p0[k] = self._frame_p[f]
                R0[k] = self._frame_R[f]
        p0.setflags(write=False)
        R0.setflags(write=False)
        return FramePlan(key, moving, p0, R0)

    # ------------------------------------------------------------------ the model's numbers (for the tracer)
    @property
    def njoints(self) -> int:
        """Pinocchio joints, the universe (0) included."""
        return int(self.model.njoints)

    def joint_parent(self, joint: int) -> int:
        return int(self.model.parents[joint])

    def joint_placement(self, joint: int) -> tuple[FloatArray, FloatArray]:
        """Rotation (3, 3) and translation (3,) [m] of joint ``joint`` in its parent joint's frame."""
        X = self.model.jointPlacements[joint]
        return np.array(X.rotation), np.array(X.translation)

    def joint_inertia(self, joint: int) -> tuple[float, FloatArray, FloatArray]:
        """Mass [kg], centre of mass (3,) [m] and rotational inertia about it (3, 3) [kg m^2] of
        everything carried by joint ``joint``, in its frame."""
        Y = self.model.inertias[joint]
        return float(Y.mass), np.array(Y.lever), np.array(Y.inertia)

    def frame_placement(self, frame: int) -> tuple[int, FloatArray, FloatArray]:
        """Parent joint, rotation (3, 3) and translation (3,) [m] of pin frame ``frame`` in it."""
        return int(self._frame_parent[frame]), np.array(self._frame_R[frame]), np.array(self._frame_p[frame])

    @property
    def gravity(self) -> FloatArray:
        """Gravitational acceleration (3,) [m/s^2], world axes."""
        return np.array(self.model.gravity.linear)

    def _plan(self, frames: "Sequence[int] | FramePlan") -> FramePlan:
        return frames if type(frames) is FramePlan else self.frame_plan(frames)  # type: ignore[arg-type]

    def _data(self, data: "PinData | None") -> "PinData":
        return self.model.createData() if data is None else data

    # ------------------------------------------------------------------ sizes, manifold
    @property
    def nq(self) -> int:
        return self._nq if self._final else int(self.model.nq) + self.n_extra

    @property
    def nv(self) -> int:
        return self._nv if self._final else int(self.model.nv) + self.n_extra

    @property
    def nq_pin(self) -> int:
        return int(self.model.nq)

    @property
    def nv_pin(self) -> int:
        return int(self.model.nv)

    def joint_index(self, joint: int) -> tuple[int, int, int, int]:
        """(idx_q, nq, idx_v, nv) of pin joint ``joint``."""
        m = self.model
        return int(m.idx_qs[joint]), int(m.nqs[joint]), int(m.idx_vs[joint]), int(m.nvs[joint])

    def neutral(self) -> FloatArray:
        return np.concatenate([np.array(pin.neutral(self.model)), np.zeros(self.n_extra)])

    def integrate(self, q: FloatArray, dv: FloatArray) -> FloatArray:
        nq, nv = self._nqp, self._nvp
        out = np.array(pin.integrate(self.model, q[:nq], dv[:nv]))
        return np.concatenate([out, q[nq:] + dv[nv:]]) if self.n_extra else out

    def difference(self, q0: FloatArray, q1: FloatArray) -> FloatArray:
        nq = self._nqp
        out = np.array(pin.difference(self.model, q0[:nq], q1[:nq]))
        return np.concatenate([out, q1[nq:] - q0[nq:]]) if self.n_extra else out

    def dintegrate_dv(self, q: FloatArray, dv: FloatArray) -> FloatArray:
        """d(q (+) dv)/d(dv) (nv, nv) in tangent coordinates (identity on the extra coordinates)."""
        nq, nv = self._nqp, self._nvp
        D = np.array(pin.dIntegrate(self.model, q[:nq], dv[:nv], pin.ArgumentPosition.ARG1)).reshape(nv, nv)
        if not self.n_extra:
            return D
        full = np.eye(self.nv)
        full[:nv, :nv] = D
        return full

    def normalize(self, q: FloatArray) -> FloatArray:
        nq = self._nqp
        out = np.array(pin.normalize(self.model, np.array(q[:nq], dtype=float)))
        return np.concatenate([out, q[nq:]]) if self.n_extra else out

    # ------------------------------------------------------------------ kinematics
    def frame_poses(self, q: FloatArray, frames: "Sequence[int] | FramePlan", data: "PinData | None" = None
                    ) -> tuple[FloatArray, FloatArray]:
        """World positions (n, 3) [m] and rotations (n, 3, 3) of ``frames``."""
        plan = self._plan(frames)
        p, R = plan.p0.copy(), plan.R0.copy()
        if plan.moving:
            d = self._data(data)
            pin.framesForwardKinematics(self.model, d, q[:self._nqp])
            for k, f in plan.moving:
                M = d.oMf[f]
                p[k] = M.translation
                R[k] = M.rotation
        return p, R

    def frame_jacobians(self, q: FloatArray, frames: "Sequence[int] | FramePlan", data: "PinData | None" = None
                        ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Positions (n, 3), rotations (n, 3, 3) and world-aligned Jacobians (n, 6, nv):
        rows 0-2 the velocity of the frame origin, rows 3-5 the angular velocity (world axes)."""
        m = self.model
        plan = self._plan(frames)
        p, R = plan.p0.copy(), plan.R0.copy()
        J = np.zeros((len(p), 6, self.nv))
        if plan.moving:
            d = self._data(data)
            pin.computeJointJacobians(m, d, q[:self._nqp])
            pin.updateFramePlacements(m, d)
            lwa = pin.LOCAL_WORLD_ALIGNED
            for k, f in plan.moving:
                M = d.oMf[f]
                p[k] = M.translation
                R[k] = M.rotation
                J[k, :, :m.nv] = np.asarray(pin.getFrameJacobian(m, d, f, lwa)).reshape(6, m.nv)  # (6,) if nv = 1
        return p, R, J

    def frame_motion(self, q: FloatArray, v: FloatArray, frames: "Sequence[int] | FramePlan",
                     data: "PinData | None" = None) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """For joint accelerations a = 0: origin velocities (n, 3), angular velocities (n, 3),
        classical origin accelerations (n, 3) and angular accelerations (n, 3), world axes."""
        m = self.model
        plan = self._plan(frames)
        n = len(plan.frames)
        lin = np.zeros((n, 3))
        ang = np.zeros((n, 3))
        acc = np.zeros((n, 3))
        alpha = np.zeros((n, 3))
        if plan.moving:
            d = self._data(data)
            pin.forwardKinematics(m, d, q[:self._nqp], v[:self._nvp], np.zeros(m.nv))
            pin.updateFramePlacements(m, d)
            lwa = pin.LOCAL_WORLD_ALIGNED
            for k, f in plan.moving:
                V = pin.getFrameVelocity(m, d, f, lwa)
                A = pin.getFrameClassicalAcceleration(m, d, f, lwa)
                lin[k] = V.linear
                ang[k] = V.angular
                acc[k] = A.linear
                alpha[k] = A.angular
        return lin, ang, acc, alpha

    # ------------------------------------------------------------------ dynamics
    def rnea(self, q: FloatArray, v: FloatArray, a: FloatArray,
             wrenches: Sequence[tuple[int, FloatArray, FloatArray]], with_forces: bool = True,
             data: "PinData | None" = None) -> tuple[FloatArray, list[FloatArray]]:
        """RNEA with external wrenches given as (pin joint, force [N] in world axes, moment about
        the world origin [N m]); returns tau (nv,) and each pin joint's transmitted wrench (6,)
        (force, moment) in its local joint frame (index 0: the universe, zero)."""
        m, d = self.model, self._data(data)
        nq, nv = self._nqp, self._nvp
        q, v, a = q[:nq], v[:nv], a[:nv]
        if not wrenches:
            tau = np.array(pin.rnea(m, d, q, v, a)).reshape(nv)
            if self.n_extra:
                tau = np.concatenate([tau, np.zeros(self.n_extra)])
            forces = [np.concatenate([d.f[j].linear, d.f[j].angular]) for j in range(m.njoints)] if with_forces else []
            return tau, forces
        pin.forwardKinematics(m, d, q)
        fext = [pin.Force.Zero() for _ in range(m.njoints)]
        for jid, F_w, M_o in wrenches:
            f = d.oMi[jid].actInv(pin.Force(np.asarray(F_w, dtype=float), np.asarray(M_o, dtype=float)))
            fext[jid] = fext[jid] + f
        tau = np.concatenate([np.array(pin.rnea(m, d, q, v, a, fext)).reshape(nv), np.zeros(self.n_extra)])
        forces = [np.concatenate([d.f[j].linear, d.f[j].angular]) for j in range(m.njoints)] if with_forces else []
        return tau, forces

    def mass_matrix(self, q: FloatArray, data: "PinData | None" = None) -> FloatArray:
        """Joint-space mass matrix (nv, nv) [kg | kg m | kg m^2]."""
        nv = self._nvp
        # pin 4.1's crba returns the full symmetric matrix (PINOCCHIO_NOTES section 10.4)
        M = np.array(pin.crba(self.model, self._data(data), q[:self._nqp])).reshape(nv, nv)
        if self.n_extra:
            full = np.zeros((self.nv, self.nv))
            full[:nv, :nv] = M
            return full
        return M

    def joint_placements(self, q: FloatArray, data: "PinData | None" = None) -> list[tuple[FloatArray, FloatArray]]:
        """World rotation (3, 3) and translation (3,) of every pin joint frame (0: universe)."""
        d = self._data(data)
        pin.forwardKinematics(self.model, d, q[:self._nqp])
        return [(np.array(M.rotation), np.array(M.translation)) for M in d.oMi]

    def potential_energy(self, q: FloatArray, data: "PinData | None" = None) -> float:
        """Gravitational potential energy [J] of the tree's bodies."""
        return float(pin.computePotentialEnergy(self.model, self._data(data), q[:self._nqp]))


__all__ = ["PinTree", "PinData", "FramePlan"]
