"""The model's kinematics, constraints, loads and dynamics written once in CasADi SX, from the same
compiled model Pinocchio uses (joint kinds, placements, inertias and frames of the Pinocchio tree,
the cut-joint records, the higher pairs and the force elements of the linkage).

Local chart. Every quantity is built as a function of the configuration ``q`` (nq,) moved by a
chart displacement ``d`` (nv,): ``q (+) d`` composes each joint with Pinocchio's ``integrate``
(Euclidean joints q + d; spherical joints q * exp(d) with the local angular velocity; planar
joints q * exp_SE2(d) with the local twist). Derivatives with respect to ``d`` at d = 0 are then
exactly Pinocchio's tangent-space (velocity-convention) derivatives: the Jacobian of any quantity
is d/dd at 0, and because every joint's chart is an exponential map (ad_v v = 0), the second
derivative along v at 0 is the drift: d^2/dt^2 X(q(t)) = X_q a + D_dd X[v, v].

The dynamics terms are the body Newton-Euler sums: M = sum J_i^T I_i J_i and
b = rnea(q, v, 0) = sum J_i^T (I_i A_i + V_i x* I_i V_i - f_gravity,i), with J_i the local twist
Jacobian of joint i, V_i = J_i v and A_i = dJ_i/dt v (the local bias acceleration); tested against
pin.crba / pin.rnea.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..compiled import JointRecord, Model, PairRecord
from ..exceptions import UnsupportedModelError
from ..forces import (BlankevoortLaw, BodyTorque, CrowninshieldLaw, JointDamper, JointForce, JointSpring,
                      Ligament, LinearSpringLaw, ParabolicLinearLaw, PointDamper, PointForce, PointSpring,
                      QuadraticLaw)
from ..model import JointType
from ..surfaces import PlaneSurface, PolynomialArcCurve, PolynomialCurve, PolynomialSurface, SphereSurface
from ..timeloads import (DecayingSinePulse, HalfSinePulse, RectangularPulse, TabulatedLoad, TimeForce,
                         TimeJointForce, TimeTorque)
from .support import EUCLIDEAN_KINDS as _EUCLIDEAN_KINDS
from .support import elements_reason, unsupported_reason

SX = ca.SX
FloatArray = NDArray[np.float64]

#: below this theta^2 the exponential maps use their Taylor series (exact in double precision,
#: and smooth at 0 so that automatic differentiation at d = 0 is exact)
_SERIES_THETA2 = 1e-6


# ---------------------------------------------------------------------- SX helpers
def _dm(a: Any) -> SX:
    return SX(ca.DM(np.asarray(a, dtype=float)))


def skew(w: SX) -> SX:
    return ca.vertcat(ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0))


def vee_skew(A: SX) -> SX:
    """The axial vector of the skew part of a 3x3 matrix."""
    return 0.5 * ca.vertcat(A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1])


def _rot_z(c: SX, s: SX) -> SX:
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def _rot_y(c: SX, s: SX) -> SX:
    return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))


def _quat_matrix(x: SX, y: SX, z: SX, w: SX) -> SX:
    """Eigen's toRotationMatrix of the quaternion (x, y, z, w) (as Pinocchio uses it)."""
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


def _series_or(theta2: SX, series: Callable[[SX], SX], exact: Callable[[SX], SX]) -> SX:
    """exact(sqrt(theta2)) away from 0, its Taylor series (in theta2) near 0."""
    out: SX = ca.if_else(theta2 < _SERIES_THETA2, series(theta2), exact(ca.sqrt(theta2)))
    return out


def _quat_exp(w: SX) -> SX:
    """Unit quaternion (x, y, z, w) of exp([w]x)."""
    th2 = ca.dot(w, w)
    half_sinc = _series_or(th2, lambda t: 0.5 - t / 48.0 + t * t / 3840.0, lambda t: ca.sin(0.5 * t) / t)
    cos_half = _series_or(th2, lambda t: 1.0 - t / 8.0 + t * t / 384.0, lambda t: ca.cos(0.5 * t))
    return ca.vertcat(half_sinc * w, cos_half)


def _quat_mul(a: SX, b: SX) -> SX:
    ax, ay, az, aw = a[0], a[1], a[2], a[3]
    bx, by, bz, bw = b[0], b[1], b[2], b[3]
    return ca.vertcat(aw * bx + ax * bw + ay * bz - az * by,
                      aw * by - ax * bz + ay * bw + az * bx,
                      aw * bz + ax * by - ay * bx + az * bw,
                      aw * bw - ax * bx - ay * by - az * bz)


def _se2_v(th: SX) -> tuple[SX, SX]:
    """sin(th)/th and (1 - cos(th))/th, smooth at 0."""
    th2 = th * th
    a = _series_or(th2, lambda t: 1.0 - t / 6.0 + t * t / 120.0, lambda t: ca.sin(t) / t)
    b = th * _series_or(th2, lambda t: 0.5 - t / 24.0 + t * t / 720.0, lambda t: (1.0 - ca.cos(t)) / (t * t))
    return a, b


def _pos(x: SX) -> SX:
    return ca.fmax(x, 0.0)


def _unit(direction: Sequence[float]) -> SX:
    u = np.asarray(direction, dtype=float)
    return _dm(u / np.linalg.norm(u))


# ---------------------------------------------------------------------- laws and waveforms
def law_force_energy(law: Any, L: SX) -> tuple[SX, SX]:
    """Tension [N] and stored energy [J] of a ligament / spring law at length L [m] (tension-only
    laws through fmax / if_else, smooth where the law is)."""
    if isinstance(law, LinearSpringLaw):
        dl = L - law.slack_length
        return law.stiffness_N_per_m * dl, 0.5 * law.stiffness_N_per_m * dl * dl
    if isinstance(law, QuadraticLaw):
        dl = _pos(L - law.slack_length)
        return law.K_N_per_m2 * dl * dl, law.K_N_per_m2 * dl ** 3 / 3.0
    if isinstance(law, (ParabolicLinearLaw, BlankevoortLaw)):
        e1 = law.transition_strain if isinstance(law, ParabolicLinearLaw) else law.transition_strain / 2.0
        k, L0 = law.k_N, law.slack_length
        e = _pos(L / L0 - 1.0)
        e_t = 2.0 * e1
        toe = e <= e_t
        T = ca.if_else(toe, k * e * e / (4.0 * e1), k * (e - e1))
        E = ca.if_else(toe, k * L0 * e ** 3 / (12.0 * e1),
                       k * L0 * (e_t ** 3 / (12.0 * e1) + 0.5 * (e * e - e_t ** 2) - e1 * (e - e_t)))
        return T, E
    if isinstance(law, CrowninshieldLaw):
        e = _pos(L / law.slack_length - 1.0)
        return 750.0 * law.area_mm2 * e * e, 750.0 * law.area_mm2 * law.slack_length * e ** 3 / 3.0
    raise UnsupportedModelError(f"compiled backend: ligament law {type(law).__name__}")


def waveform_sx(w: Any, t: SX) -> SX:
    """A waveform of :mod:`linkage.timeloads` as an SX expression of time t [s]."""
    if isinstance(w, RectangularPulse):
        return ca.if_else(ca.logic_and(t >= w.start, t < w.start + w.duration), w.amplitude, 0.0)
    if isinstance(w, HalfSinePulse):
        u = (t - w.start) / w.duration
        return ca.if_else(ca.logic_and(u >= 0.0, u <= 1.0), w.amplitude * ca.sin(math.pi * u), 0.0)
    if isinstance(w, DecayingSinePulse):
        u = t - w.start
        tau = w.decay_time if w.decay_time is not None else 0.5 * w.duration
        return ca.if_else(ca.logic_and(u >= 0.0, u <= w.duration),
                          w.amplitude * ca.exp(-u / tau) * ca.sin(math.pi * u / w.duration), 0.0)
    if isinstance(w, TabulatedLoad):
        ts, ys = np.asarray(w.times, dtype=float), np.asarray(w.values, dtype=float)
        slopes = np.diff(ys) / np.diff(ts)
        tc = ca.fmin(ca.fmax(t, ts[0]), ts[-1])
        out: SX = ys[0] + slopes[0] * (tc - ts[0])
        for k in range(1, slopes.size):
            out = out + (slopes[k] - slopes[k - 1]) * _pos(tc - ts[k])
        return out
    raise UnsupportedModelError(f"compiled backend: waveform {type(w).__name__}")


# ---------------------------------------------------------------------- surfaces
def _surface_point(surf: Any, s: SX) -> tuple[SX, SX | None]:
    """Point r(s) (3,) of a surface / planar curve in its frame, and a domain margin (>= 0 inside;
    None without a domain)."""
    if isinstance(surf, (PolynomialCurve, PolynomialArcCurve)):
        x = s[0]
        f: SX = SX(0.0)
        for c in reversed(surf.coefficients):
            f = f * x + float(c)
        margin = None if surf.domain is None else ca.fmin(x - surf.domain[0], surf.domain[1] - x)
        if isinstance(surf, PolynomialArcCurve):
            # the osculating circle beyond the junction: y = y_c + sigma sqrt(R^2 - (x - x_c)^2)
            xc, yc, R = surf.arc()
            sigma = -1.0 if surf.polynomial.derivatives(float(surf.junction))[2] > 0 else 1.0
            w2 = R * R - (x - xc) ** 2
            on_polynomial = (x - surf.junction) * surf.arc_side <= 0.0
            f = ca.if_else(on_polynomial, f, yc + sigma * ca.sqrt(w2))
            arc_margin = ca.if_else(on_polynomial, 1.0, w2 - 1e-12 * R * R)
            margin = arc_margin if margin is None else ca.fmin(margin, arc_margin)
        return ca.vertcat(x, f, 0.0), margin
    x, z = s[0], s[1]
    if isinstance(surf, SphereSurface):
        R2 = surf.radius ** 2
        w2 = R2 - x * x - z * z
        return ca.vertcat(x, float(surf.cap) * ca.sqrt(w2), z), w2 - 1e-12 * R2
    if isinstance(surf, PlaneSurface):
        f = SX(0.0)
    else:
        f = SX(0.0)
        for (i, j), c in surf.coefficients.items():
            f = f + float(c) * x ** int(i) * z ** int(j)
    dom = surf.domain
    margin = None if dom is None else ca.fmin(ca.fmin(x - dom[0][0], dom[0][1] - x), ca.fmin(z - dom[1][0], dom[1][1] - z))
    return ca.vertcat(x, f, z), margin


@dataclass(frozen=True)
class _SurfaceFns:
    """r(s) (3,), tangents dr/ds (3, k), unnormalised normal nu (3,) and the domain margin of one
    surface, as a casadi Function of s (so that its derivatives are taken w.r.t. a symbol)."""

    fn: ca.Function
    k: int
    has_margin: bool


def _surface_fns(surf: Any) -> _SurfaceFns:
    k = int(surf.n_params)
    s = SX.sym("s", k)
    r, margin = _surface_point(surf, s)
    dr = ca.jacobian(r, s)
    if k == 1:
        nu = ca.cross(_dm([0.0, 0.0, 1.0]), dr[:, 0])
    else:
        nu = ca.cross(dr[:, 1], dr[:, 0])
    outs = [r, dr, nu] + ([margin] if margin is not None else [])
    return _SurfaceFns(ca.Function("surface", [s], outs), k, margin is not None)


# ---------------------------------------------------------------------- the tracer
class Tracer:
    """SX expressions of one compiled :class:`~linkage.Model`.

    Symbols: ``q`` (nq,), chart displacement ``d`` (nv,), velocity ``v`` (nv,), time ``t``.
    :meth:`pose` / :meth:`frame_pose` give world poses of Pinocchio joints / frames at q (+) d;
    :meth:`at0` substitutes d = 0. Raises :class:`~linkage.UnsupportedModelError` for a model
    whose joints or surfaces it cannot trace, and :meth:`loads` for force elements it cannot
    (see :func:`unsupported_reason`).
    """

    def __init__(self, model: Model) -> None:
        reason = unsupported_reason(model, kinematics_only=True)
        if reason is not None:
            raise UnsupportedModelError(f"compiled backend: {reason} is not supported")
        self.model = model
        self.tree = model.tree
        self.nq, self.nv = model.nq, model.nv
        self.q = SX.sym("q", self.nq)
        self.d = SX.sym("d", self.nv)
        self.v = SX.sym("v", self.nv)
        self.t = SX.sym("t")
        self.qd = self.integrate(self.q, self.d)
        self._poses: dict[int, tuple[SX, SX]] = {0: (SX.eye(3), SX.zeros(3))}
        self._frames: dict[int, tuple[SX, SX]] = {}
        self._surfaces: dict[int, _SurfaceFns] = {}

    # ------------------------------------------------------------------ configuration space
    def integrate(self, q: SX, dv: SX) -> SX:
        """q (+) dv exactly as pinocchio.integrate (contact parameters: q + dv)."""
        tree = self.tree
        out = [q[i] for i in range(self.nq)]
        for j in range(1, tree.njoints):
            kind = tree.joint_kinds[j]
            assert kind is not None
            iq, nqj, iv, nvj = tree.joint_index(j)
            if kind[0] in _EUCLIDEAN_KINDS:
                for k in range(nqj):
                    out[iq + k] = q[iq + k] + dv[iv + k]
            elif kind[0] == "SPH":
                r = _quat_mul(q[iq:iq + 4], _quat_exp(dv[iv:iv + 3]))
                r = r * (3.0 - ca.dot(r, r)) / 2.0          # Pinocchio's first-order normalisation
                for k in range(4):
                    out[iq + k] = r[k]
            else:                                           # PLANAR: (x, y, cos, sin) * exp_SE2(vx, vy, w)
                x, y, c, s = q[iq], q[iq + 1], q[iq + 2], q[iq + 3]
                vx, vy, w = dv[iv], dv[iv + 1], dv[iv + 2]
                a, b = _se2_v(w)
                lx, ly = a * vx - b * vy, b * vx + a * vy
                cw, sw = ca.cos(w), ca.sin(w)
                out[iq:iq + 4] = [x + c * lx - s * ly, y + s * lx + c * ly, c * cw - s * sw, s * cw + c * sw]
        nqp, nvp = tree.nq_pin, tree.nv_pin
        for k in range(self.nq - nqp):
            out[nqp + k] = q[nqp + k] + dv[nvp + k]
        return ca.vertcat(*out) if out else SX.zeros(0)

    def _motion(self, j: int, qj: SX) -> tuple[SX, SX]:
        kind = self.tree.joint_kinds[j]
        assert kind is not None
        name, pitch = kind
        zero = SX.zeros(3)
        sign = -1.0 if name.endswith("-") else 1.0
        base = name.rstrip("-")
        if base == "RZ":
            th = sign * qj[0]
            return _rot_z(ca.cos(th), ca.sin(th)), zero
        if base == "PZ":
            return SX.eye(3), ca.vertcat(0, 0, sign * qj[0])
        if base == "CYL":
            th = sign * qj[0]
            return _rot_z(ca.cos(th), ca.sin(th)), ca.vertcat(0, 0, sign * qj[1])
        if base == "HZ":
            th = sign * qj[0]
            return _rot_z(ca.cos(th), ca.sin(th)), ca.vertcat(0, 0, pitch * th)
        if base == "UNIV":
            a, b = sign * qj[0], qj[1]
            return ca.mtimes(_rot_z(ca.cos(a), ca.sin(a)), _rot_y(ca.cos(b), -ca.sin(b))), zero
        if base == "SPH":
            return _quat_matrix(qj[0], qj[1], qj[2], qj[3]), zero
        # PLANAR (x, y, cos, sin)
        return _rot_z(qj[2], qj[3]), ca.vertcat(qj[0], qj[1], 0)

    def pose(self, j: int) -> tuple[SX, SX]:
        """World rotation (3, 3) and position (3,) of Pinocchio joint j at q (+) d."""
        hit = self._poses.get(j)
        if hit is not None:
            return hit
        tree = self.tree
        R_par, p_par = self.pose(tree.joint_parent(j))
        R_pl, p_pl = tree.joint_placement(j)
        iq, nqj, _, _ = tree.joint_index(j)
        Rm, pm = self._motion(j, self.qd[iq:iq + nqj])
        R_loc = ca.mtimes(_dm(R_pl), Rm)
        p_loc = _dm(p_pl) + ca.mtimes(_dm(R_pl), pm)
        out = (ca.mtimes(R_par, R_loc), p_par + ca.mtimes(R_par, p_loc))
        self._poses[j] = out
        return out

    def frame_pose(self, f: int) -> tuple[SX, SX]:
        """World rotation (3, 3) and position (3,) of Pinocchio frame f at q (+) d."""
        hit = self._frames.get(f)
        if hit is not None:
            return hit
        parent, R_pl, p_pl = self.tree.frame_placement(f)
        R_j, p_j = self.pose(parent)
        out = (ca.mtimes(R_j, _dm(R_pl)), p_j + ca.mtimes(R_j, _dm(p_pl)))
        self._frames[f] = out
        return out

    def point(self, name: str) -> SX:
        return self.frame_pose(self.model.frame_of_point(name))[1]

    def at0(self, exprs: Sequence[SX]) -> list[SX]:
        """The expressions at d = 0 (one substitution for all)."""
        if not exprs:
            return []
        sizes = [e.numel() for e in exprs]
        flat = ca.substitute(ca.vertcat(*[ca.vec(e) for e in exprs]), self.d, SX.zeros(self.nv))
        out, k = [], 0
        for e, n in zip(exprs, sizes):
            out.append(ca.reshape(flat[k:k + n], e.shape[0], e.shape[1]))
            k += n
        return out

    def jac(self, e: SX) -> SX:
        """Tangent-space Jacobian of e at d (still a function of d; take at0 of it)."""
        return ca.jacobian(e, self.d)

    def rate(self, e: SX, v: SX | None = None) -> SX:
        """Directional derivative of e along v (default the velocity symbol)."""
        return ca.jtimes(e, self.d, self.v if v is None else v)

    # ------------------------------------------------------------------ surfaces
    def _surf(self, surf: Any) -> _SurfaceFns:
        key = id(surf)
        hit = self._surfaces.get(key)
        if hit is None:
            hit = self._surfaces[key] = _surface_fns(surf)
        return hit

    def pair_geometry(self, rec: PairRecord) -> dict[str, Any]:
        """Contact geometry of a higher pair at q (+) d: points P1, P2, frame-1 axes, world
        normal of surface 1 (unnormalised), tangents T2 (3, k), the normals' outward factors, the
        local normals, and the domain margins."""
        hp = rec.pair
        k = int(hp.surface1.n_params)
        s1 = self.qd[rec.iq:rec.iq + k]
        s2 = self.qd[rec.iq + k:rec.iq + 2 * k]
        f1, f2 = self._surf(hp.surface1), self._surf(hp.surface2)
        o1 = f1.fn(s1)
        o2 = f2.fn(s2)
        R1, p1 = self.frame_pose(rec.frame1)
        R2, p2 = self.frame_pose(rec.frame2)
        margins = ([o1[3]] if f1.has_margin else []) + ([o2[3]] if f2.has_margin else [])
        return {"P1": ca.mtimes(R1, o1[0]) + p1, "P2": ca.mtimes(R2, o2[0]) + p2, "R1": R1, "R2": R2,
                "nu1": ca.mtimes(R1, o1[2]), "nu2": ca.mtimes(R2, o2[2]), "T1": ca.mtimes(R1, o1[1]),
                "T2": ca.mtimes(R2, o2[1]), "k": k, "margins": margins}

    # ------------------------------------------------------------------ closure rows
    def cut_rows(self, rec: JointRecord) -> list[SX]:
        """Closure rows of one cut joint (as :mod:`linkage.constraints`)."""
        R1, p1 = self.frame_pose(rec.frame1)
        R2, p2 = self.frame_pose(rec.frame2)
        x1, y1, z1 = R1[:, 0], R1[:, 1], R1[:, 2]
        x2, y2, z2 = R2[:, 0], R2[:, 1], R2[:, 2]
        dd = p2 - p1
        pos = [p1[i] - p2[i] for i in range(3)]
        t = rec.type
        if t is JointType.SPHERIC:
            return pos
        if t is JointType.UNIVERSAL:
            return pos + [ca.dot(z1, z2)]
        if t is JointType.REVOLUTE:
            return pos + [ca.dot(z1, x2), ca.dot(z1, y2)]
        if t is JointType.CYLINDRIC:
            return [ca.dot(dd, x1), ca.dot(dd, y1), ca.dot(z1, x2), ca.dot(z1, y2)]
        if t is JointType.PRISMATIC:
            return [ca.dot(dd, x1), ca.dot(dd, y1), ca.dot(z1, x2), ca.dot(z1, y2), ca.dot(x1, y2)]
        if t is JointType.PLANAR:
            return [ca.dot(dd, z1), ca.dot(z1, x2), ca.dot(z1, y2)]
        if t is JointType.RIGID:
            return pos + [ca.dot(y1, z2), ca.dot(z1, x2), ca.dot(x1, y2)]
        # SCREW: d.z1 - pitch * theta, theta = atan2(y1.x2, x1.x2) on the branch nearest d.z1 / pitch
        pitch = rec.joint.pitch
        s = ca.dot(dd, z1)
        th = ca.atan2(ca.dot(y1, x2), ca.dot(x1, x2))
        th = th + 2.0 * math.pi * ca.floor((s / pitch - th) / (2.0 * math.pi) + 0.5)
        return [ca.dot(dd, x1), ca.dot(dd, y1), ca.dot(z1, x2), ca.dot(z1, y2), s - pitch * th]

    def pair_rows(self, rec: PairRecord, released: bool) -> list[SX]:
        """Rows of one higher pair, engaged or open (as :mod:`linkage.constraints`)."""
        g = self.pair_geometry(rec)
        dP = g["P1"] - g["P2"]
        T2, nu1, k = g["T2"], g["nu1"], g["k"]
        coll = [ca.dot(nu1, T2[:, a]) for a in range(k)]
        if released:
            return [ca.dot(dP, T2[:, a]) for a in range(k)] + coll
        if k == 1:
            return [ca.dot(dP, g["R1"][:, 0]), ca.dot(dP, g["R1"][:, 1])] + coll
        return [dP[0], dP[1], dP[2]] + coll

    def closure_rows(self, released: frozenset[str] = frozenset()) -> SX:
        """The stacked closure residual Phi(q (+) d) with the pairs in ``released`` open."""
        rows: list[SX] = []
        for rec in self.model.cut_records:
            rows += self.cut_rows(rec)
        for prec in self.model.pair_records:
            rows += self.pair_rows(prec, prec.name in released)
        return ca.vertcat(*rows) if rows else SX.zeros(0)

    def domain_margin(self) -> SX:
        """Smallest domain margin of all contact surfaces (>= 0: every contact inside its
        surface's domain; +1 when no surface has a domain)."""
        margins: list[SX] = []
        for prec in self.model.pair_records:
            margins += self.pair_geometry(prec)["margins"]
        out: SX = SX(1.0)
        for m_ in margins:
            out = ca.fmin(out, m_)
        return out

    def gaps(self) -> SX:
        """Signed normal gap [m] of every higher pair, (P1 - P2) . n2_out."""
        out = []
        for prec in self.model.pair_records:
            g = self.pair_geometry(prec)
            n2 = prec.pair.surface2.outward * g["nu2"] / ca.norm_2(g["nu2"])
            out.append(ca.dot(g["P1"] - g["P2"], n2))
        return ca.vertcat(*out) if out else SX.zeros(0)

    def normal_forces(self, lam: SX, released: frozenset[str]) -> SX:
        """Normal force [N] (compressive positive) of every higher pair from the multipliers
        ``lam`` of the rows of mode ``released`` (0 for an open pair)."""
        out = []
        row = sum(r.type.constraint_rows for r in self.model.cut_records)
        for prec in self.model.pair_records:
            is_open = prec.name in released
            n = prec.pair.n_rows - (1 if is_open else 0)
            if is_open:
                out.append(SX(0.0))
            else:
                g = self.pair_geometry(prec)
                n_out = prec.pair.surface1.outward * g["nu1"] / ca.norm_2(g["nu1"])
                if g["k"] == 1:
                    force = lam[row] * g["R1"][:, 0] + lam[row + 1] * g["R1"][:, 1]
                else:
                    force = lam[row:row + 3]
                out.append(-ca.dot(force, n_out))
            row += n
        return ca.vertcat(*out) if out else SX.zeros(0)

    # ------------------------------------------------------------------ joint variables
    def joint_variables(self, rec: JointRecord) -> list[SX]:
        """The joint's variables (SI) at q (+) d, in its own convention (as
        :func:`linkage.joint_values`)."""
        n = rec.type.dof
        if rec.linear_in_q:
            x = [self.qd[rec.idx_q + k] for k in range(n)]
            return x[::-1] if (rec.type is JointType.UNIVERSAL and rec.reversed) else x
        R1, p1 = self.frame_pose(rec.frame1)
        R2, p2 = self.frame_pose(rec.frame2)
        R = ca.mtimes(R1.T, R2)
        p = ca.mtimes(R1.T, p2 - p1)
        t = rec.type
        if t in (JointType.REVOLUTE, JointType.CYLINDRIC, JointType.SCREW, JointType.PLANAR):
            th = ca.atan2(R[1, 0], R[0, 0])
            if t is JointType.REVOLUTE:
                return [th]
            if t is JointType.CYLINDRIC:
                return [th, p[2]]
            if t is JointType.SCREW:
                pitch = rec.joint.pitch
                return [th + 2.0 * math.pi * ca.floor((p[2] / pitch - th) / (2.0 * math.pi) + 0.5)]
            return [p[0], p[1], th]
        if t is JointType.PRISMATIC:
            return [p[2]]
        if t is JointType.SPHERIC:
            a = ca.atan2(-R[1, 2], R[2, 2])
            c = ca.atan2(-R[0, 1], R[0, 0])
            b = ca.atan2(ca.fmin(ca.fmax(R[0, 2], -1.0), 1.0), ca.sqrt(R[1, 2] ** 2 + R[2, 2] ** 2))
            return [a, b, c]
        if t is JointType.UNIVERSAL:
            return [ca.atan2(R[0, 2], -R[1, 2]), ca.atan2(R[2, 0], R[2, 1])]
        return []

    # ------------------------------------------------------------------ loads
    def loads(self, t: SX | None = None, *, gravity: bool, elements: Sequence[Any] | None = None,
              magnitudes: Mapping[int, SX] | None = None) -> dict[str, SX]:
        """Generalised applied force Q (nv,) [N | N m], potential energy V [J], and the tension T
        and length L of every two-point element (in the order of the linkage's elements), at
        q (velocity symbol v, time t). All at d = 0 (functions of q, v, t). ``magnitudes``: for the
        point forces and body torques at those positions of the element list, symbols that stand
        for the load (so that one function serves every value): a 3-vector, the force [N] or
        torque [N m] itself, for a load of fixed direction or axis; a scalar, its magnitude, for
        one along a line of points."""
        t = self.t if t is None else t
        model = self.model
        elems = model.linkage.elements if elements is None else elements
        reason = unsupported_reason(model) if elements is None else elements_reason(elements)
        if reason is not None:
            raise UnsupportedModelError(f"compiled backend: {reason} is not supported")
        # pass 1: the geometry every element needs, at q (+) d
        two_point = [e for e in elems if isinstance(e, (PointSpring, Ligament, PointDamper))]
        lengths = [ca.norm_2(self.point(e.point_b) - self.point(e.point_a)) for e in two_point]
        joint_names = sorted({e.joint for e in elems if isinstance(e, (JointSpring, JointDamper, JointForce,
                                                                          TimeJointForce))})
        jvars = {n: ca.vertcat(*self.joint_variables(model.record(n))) for n in joint_names}
        frozen_in: list[SX] = []
        for L in lengths:
            frozen_in += [L, self.rate(L)]
        for n in joint_names:
            frozen_in += [jvars[n], self.rate(jvars[n])]
        directions = []
        for e in elems:
            if isinstance(e, PointForce) and e.along is not None:
                dvec = self.point(e.along[1]) - self.point(e.along[0])
                directions.append(dvec / ca.norm_2(dvec))
            elif isinstance(e, BodyTorque) and e.along is not None:
                dvec = self.point(e.along[1]) - self.point(e.along[0])
                directions.append(dvec / ca.norm_2(dvec))
            elif isinstance(e, TimeForce) and e.frame == "body":
                R_b = self.frame_pose(model.frame_of_point(e.point))[0]
                directions.append(ca.mtimes(R_b, _unit(e.direction)))
            elif isinstance(e, TimeTorque) and e.frame == "body":
                R_b = self.frame_pose(model.body_frames[e.body])[0]
                directions.append(ca.mtimes(R_b, _unit(e.axis)))
        frozen_in += directions
        frozen = self.at0(frozen_in)
        k = 0
        L0, Ld0 = [], []
        for _ in lengths:
            L0.append(frozen[k])
            Ld0.append(frozen[k + 1])
            k += 2
        x0: dict[str, SX] = {}
        xd0: dict[str, SX] = {}
        for n in joint_names:
            x0[n], xd0[n] = frozen[k], frozen[k + 1]
            k += 2
        dirs0 = frozen[k:]
        # pass 2: forces (frozen at d = 0) times the displacements they work on
        work: SX = SX(0.0)
        V: SX = SX(0.0)
        T_out, L_out = [], []
        for e, L, Lz, Ldz in zip(two_point, lengths, L0, Ld0):
            if isinstance(e, PointDamper):
                T, E = e.damping_Ns_per_m * Ldz, SX(0.0)
            else:
                law = e.law() if isinstance(e, PointSpring) else e.law
                T, E = law_force_energy(law, Lz)
                if isinstance(law, BlankevoortLaw) and law.damping_Ns > 0:
                    strain = Lz / law.slack_length - 1.0
                    rate = Ldz / law.slack_length
                    T = T + ca.if_else(ca.logic_and(strain > 0, rate > 0), law.damping_Ns * rate, 0.0)
            work = work - T * L
            V = V + E
            T_out.append(T)
            L_out.append(Lz)
        given: Mapping[int, Any] = magnitudes or {}
        di = 0
        for k_e, e in enumerate(elems):
            if isinstance(e, PointForce):
                p = self.point(e.point)
                if e.direction is not None:
                    F = given[k_e] if k_e in given else e.magnitude_N * _unit(e.direction)
                    V = V - ca.dot(F, self.at0([p])[0])
                else:
                    F = given.get(k_e, e.magnitude_N) * dirs0[di]
                    di += 1
                work = work + ca.dot(F, p)
            elif isinstance(e, BodyTorque):
                if e.axis is not None:
                    M = given[k_e] if k_e in given else e.magnitude_Nm * _unit(e.axis)
                else:
                    M = given.get(k_e, e.magnitude_Nm) * dirs0[di]
                    di += 1
                R = self.frame_pose(model.body_frames[e.body])[0]
                R0 = self.at0([R])[0]
                work = work + ca.dot(M, vee_skew(ca.mtimes(R, R0.T)))
            elif isinstance(e, TimeForce):
                p = self.point(e.point)
                if e.frame == "body":
                    u = dirs0[di]
                    di += 1
                else:
                    u = _unit(e.direction)
                work = work + waveform_sx(e.waveform, t) * ca.dot(u, p)
            elif isinstance(e, TimeTorque):
                if e.frame == "body":
                    u = dirs0[di]
                    di += 1
                else:
                    u = _unit(e.axis)
                R = self.frame_pose(model.body_frames[e.body])[0]
                R0 = self.at0([R])[0]
                work = work + waveform_sx(e.waveform, t) * ca.dot(u, vee_skew(ca.mtimes(R, R0.T)))
            elif isinstance(e, TimeJointForce):
                x = jvars[e.joint]
                if not 0 <= e.index < x.numel():
                    raise UnsupportedModelError(f"time joint force {e.name!r}: joint {e.joint!r} has "
                                                f"{x.numel()} variables")
                work = work + waveform_sx(e.waveform, t) * x[e.index]
            elif isinstance(e, (JointSpring, JointDamper, JointForce)):
                x = jvars[e.joint]
                n_vars = x.numel()
                vals = e.stiffness if isinstance(e, JointSpring) else (e.damping if isinstance(e, JointDamper)
                                                                        else e.values)
                if len(vals) != n_vars:
                    raise UnsupportedModelError(f"element {e.name!r}: joint {e.joint!r} has {n_vars} variables, "
                                                f"got {len(vals)} values")
                kinds = model.record(e.joint).type.variable_kinds
                for kk in range(n_vars):
                    c = vals[kk]
                    if c is None:
                        continue
                    if isinstance(e, JointSpring):
                        dx = x0[e.joint][kk] - e.free_values[kk]
                        if kinds[kk] == "angle":
                            dx = ca.atan2(ca.sin(dx), ca.cos(dx))
                        f = -c * dx
                        V = V + 0.5 * c * dx * dx
                    elif isinstance(e, JointDamper):
                        f = -c * xd0[e.joint][kk]
                    else:
                        f = SX(float(c))
                        if model.record(e.joint).linear_in_q:
                            V = V - f * x0[e.joint][kk]      # conservative on a coordinate (linkage.loads)
                    work = work + f * x[kk]
        if gravity:
            work = work + self._gravity_work()
            V = V + self.gravity_potential()
        Q = ca.gradient(work, self.d) if self.nv else SX.zeros(0)
        Q, = self.at0([Q])
        return {"Q": Q, "V": V, "T": ca.vertcat(*T_out) if T_out else SX.zeros(0),
                "L": ca.vertcat(*L_out) if L_out else SX.zeros(0)}

    def _bodies(self) -> list[tuple[int, float, FloatArray, FloatArray]]:
        out = []
        for j in range(1, self.tree.njoints):
            m, c, I = self.tree.joint_inertia(j)
            if m > 0.0:
                out.append((j, m, c, I))
        return out

    def _gravity_work(self) -> SX:
        g = self.tree.gravity
        out: SX = SX(0.0)
        if not np.any(g != 0):
            return out
        for j, m, c, _ in self._bodies():
            R, p = self.pose(j)
            out = out + m * ca.dot(_dm(g), p + ca.mtimes(R, _dm(c)))
        return out

    def gravity_potential(self) -> SX:
        """-sum m g . c [J] at q (Pinocchio's computePotentialEnergy)."""
        w = self._gravity_work()
        return -self.at0([w])[0] if w.numel() else SX(0.0)

    # ------------------------------------------------------------------ dynamics
    def mass_and_bias(self) -> tuple[SX, SX]:
        """M(q) (nv, nv) and b(q, v) = rnea(q, v, 0) (nv,) (Coriolis, centrifugal, gravity), of the
        Pinocchio tree (zero rows and columns on the contact parameters)."""
        nv = self.nv
        g = _dm(self.tree.gravity)
        M = SX.zeros(nv, nv)
        b = SX.zeros(nv)
        for j, m, c, I in self._bodies():
            R, p = self.pose(j)
            V = ca.vertcat(ca.mtimes(R.T, self.rate(p)), vee_skew(ca.mtimes(R.T, self.rate(R))))   # local twist
            A = self.rate(V)                                   # dJ/dt v (local bias acceleration)
            J0, V0, A0, R0 = self.at0([ca.jacobian(V, self.v), V, A, R])
            cc = _dm(c)
            Ic = _dm(I) - m * ca.mtimes(skew(cc), skew(cc))        # rotational inertia about the joint origin
            Y = ca.vertcat(ca.horzcat(m * SX.eye(3), -m * skew(cc)), ca.horzcat(m * skew(cc), Ic))
            h = ca.mtimes(Y, V0)
            v_lin, w = V0[:3], V0[3:]
            v_cross_h = ca.vertcat(ca.cross(w, h[:3]), ca.cross(w, h[3:]) + ca.cross(v_lin, h[:3]))
            g_loc = ca.mtimes(R0.T, g)
            f_grav = ca.vertcat(m * g_loc, m * ca.cross(cc, g_loc))
            M = M + ca.mtimes(J0.T, ca.mtimes(Y, J0))
            b = b + ca.mtimes(J0.T, ca.mtimes(Y, A0) + v_cross_h - f_grav)
        return M, b


__all__ = ["Tracer", "unsupported_reason", "law_force_energy", "waveform_sx", "skew", "vee_skew"]
