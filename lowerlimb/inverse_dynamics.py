"""Inverse dynamics of the right limb, two ways (seed 004 eqs 1-6, and full 3D Newton-Euler).

* :func:`segment_inverse_dynamics` - the thesis's segment equations (eqs 1-6): each segment is a
  free body, distal to proximal; accelerations out of the sagittal plane (lab X-Y) and angular
  accelerations about axes other than the lab Z axis are set to zero ("planar motion
  assumption"), the remaining force and moment components obey statics.
* :func:`spatial_inverse_dynamics` - Pinocchio's RNEA through :func:`linkage.inverse_dynamics`
  with the ground reaction (force at the centre of pressure plus the free moment) as an
  external wrench on the foot.

Both return the wrench that the proximal side transmits to the distal subsystem at the knee
(about the femoral knee centre K) and at the hip (about the hip centre), in lab axes, and the
generalized forces of the OpenSim coordinates.

Comparison with OpenSim (``load_reference_inverse_dynamics``, gait2354, 6 Hz filter): RMS
differences over stance are reported by :func:`compare_with_reference`. They come from (1) the
knee: OpenSim's knee_r moves the tibia along a spline of the knee angle, ours is a hinge about K
(or the rolling path), so the generalized knee force differs by the translation terms; (2) the
foot: calcaneus and toes are lumped with the mtp locked; (3) the segment parameters are those of
the scaled subject01 model in ``opensim_subject01.csv`` (assumed to be the same scaling as the
gait2354 model of the reference); (4) filtering: a 6 Hz zero-phase Butterworth filter of the
coordinates followed by interpolating cubic splines here, OpenSim's IIR filter with GCV splines
there, and the ground reaction is not filtered in either.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline, CubicSpline

import linkage
from linkage.constraints import body_poses
from linkage.exceptions import DataError
from linkage.results import SolverStatus, StatusMixin

from .gait import GaitTrial
from .model import COORDINATES, LimbModel, _rot_z, joint_configuration

__all__ = ["LimbMotion", "JointLoadSeries", "limb_motion", "spatial_inverse_dynamics",
           "segment_inverse_dynamics", "compare_with_reference", "ReferenceComparison",
           "DEFAULT_CUTOFF_HZ"]

FloatArray = NDArray[np.float64]
#: Low-pass cut-off of the coordinates [Hz] (the value of the OpenSim reference ID)
DEFAULT_CUTOFF_HZ: Final = 6.0
_GENERALIZED: Final = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r",
                       "ankle_angle_r", "subtalar_angle_r")


def _freeze(a: ArrayLike) -> FloatArray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class LimbMotion:
    """Coordinates and ground reaction of a trial at the analysis times.

    Attributes
    ----------
    time_s : ndarray, shape (m,) [s]
    coords, rates, accels : ndarray, shape (m, 12)
        OpenSim coordinates of :data:`lowerlimb.model.COORDINATES` [rad | m] and their first and
        second time derivatives.
    grf_N, cop_m, free_moment_Nm : ndarray, shape (m, 3)
        Ground reaction on the right foot (lab axes), linearly interpolated at ``time_s``.
    spline : tuple of CubicSpline
        Per coordinate, for evaluation at other times.
    method : str
    """

    time_s: FloatArray
    coords: FloatArray
    rates: FloatArray
    accels: FloatArray
    grf_N: FloatArray
    cop_m: FloatArray
    free_moment_Nm: FloatArray
    splines: tuple[BSpline | CubicSpline, ...]
    method: str


def limb_motion(trial: GaitTrial, time_s: ArrayLike | None = None, *,
                cutoff_hz: float = DEFAULT_CUTOFF_HZ, smoothing: str = "spline") -> LimbMotion:
    """Filter and differentiate the trial's coordinates and sample the ground reaction.

    ``smoothing="spline"`` (default): a cubic smoothing spline per coordinate
    (``scipy.interpolate.make_smoothing_spline``, smoothing chosen by generalised
    cross-validation), differentiated analytically. ``smoothing="butterworth"``: a 2nd-order
    Butterworth filter at ``cutoff_hz`` run forwards and backwards, then an interpolating cubic
    spline. Never raw finite differences of the angles.

    Parameters
    ----------
    trial : GaitTrial
    time_s : array_like, shape (m,), optional
        Analysis times [s]; default the kinematic samples inside the stance window.
    cutoff_hz : float
        Cut-off of the 2nd-order Butterworth filter applied forwards and backwards [Hz].

    Returns
    -------
    LimbMotion

    Raises
    ------
    DataError
        Missing coordinate, NaN, or times outside the record.
    """
    t = np.asarray(trial.kinematics_time_s, dtype=float)
    missing = [c for c in COORDINATES if c not in trial.coordinate_names]
    if missing:
        raise DataError(f"trial {trial.name!r} lacks coordinates {missing}")
    Q = np.column_stack([trial.coordinate(c) for c in COORDINATES])
    if not np.all(np.isfinite(Q)):
        raise DataError("trial coordinates contain NaN or infinite values")
    if smoothing == "spline":
        from scipy.interpolate import make_smoothing_spline
        splines: tuple[BSpline | CubicSpline, ...] = tuple(
            make_smoothing_spline(t, Q[:, j]) for j in range(Q.shape[1]))
        how = "cubic smoothing spline per coordinate, smoothing by generalised cross-validation"
    elif smoothing == "butterworth":
        fs = 1.0 / float(np.median(np.diff(t)))
        if not (0.0 < cutoff_hz < 0.5 * fs):
            raise DataError(f"cutoff_hz must lie in (0, {0.5 * fs:.1f}) Hz, got {cutoff_hz}")
        from scipy.signal import butter, filtfilt   # (here: scipy.signal costs 0.4 s to import)
        b, a = butter(2, cutoff_hz / (0.5 * fs))
        Qf = filtfilt(b, a, Q, axis=0)
        splines = tuple(CubicSpline(t, Qf[:, j]) for j in range(Qf.shape[1]))
        how = f"Butterworth 2nd order {cutoff_hz} Hz filtfilt + interpolating cubic spline"
    else:
        raise DataError(f"unknown smoothing {smoothing!r}; known: ['spline', 'butterworth']")
    if time_s is None:
        sel = (t >= trial.stance.heel_strike_s) & (t <= trial.stance.toe_off_s)
        ts = t[sel]
    else:
        ts = np.asarray(time_s, dtype=float)
    if ts.ndim != 1 or ts.size == 0 or not np.all(np.isfinite(ts)):
        raise DataError("time_s must be a non-empty 1-D array of finite times")
    if ts.min() < t[0] or ts.max() > t[-1]:
        raise DataError(f"time_s outside the kinematic record [{t[0]}, {t[-1]}] s")
    q = np.column_stack([s(ts) for s in splines])
    qd = np.column_stack([s(ts, 1) for s in splines])
    qdd = np.column_stack([s(ts, 2) for s in splines])
    grf = np.column_stack([np.interp(ts, trial.grf_time_s, trial.grf_force_N[:, k]) for k in range(3)])
    cop = np.column_stack([np.interp(ts, trial.grf_time_s, trial.cop_m[:, k]) for k in range(3)])
    mom = np.column_stack([np.interp(ts, trial.grf_time_s, trial.free_moment_Nm[:, k]) for k in range(3)])
    return LimbMotion(_freeze(ts), _freeze(q), _freeze(qd), _freeze(qdd), _freeze(grf),
                      _freeze(cop), _freeze(mom), splines, how)


@dataclass(frozen=True)
class JointLoadSeries(StatusMixin):
    """Joint loads over the frames of a motion.

    Attributes
    ----------
    method : str
        ``"spatial_rnea"`` or ``"segment_equations"``.
    time_s : ndarray, shape (m,) [s]
    generalized_Nm : mapping of coordinate name to ndarray (m,)
        Generalized forces of the hip, knee, ankle and subtalar coordinates [N m].
    knee_force_N, knee_moment_Nm : ndarray, shape (m, 3)
        Wrench from the femur side on the tibia-and-foot subsystem, lab axes, moment about the
        femoral knee centre K.
    hip_force_N, hip_moment_Nm : ndarray, shape (m, 3)
        Wrench from the pelvis on the thigh-shank-foot subsystem, moment about the hip centre.
    knee_center_m, hip_center_m : ndarray, shape (m, 3)
        The two moment points, lab coordinates [m].
    q : ndarray, shape (m, nq)
        Linkage configurations.
    residual : float
        Largest RNEA consistency residual (spatial) or 0 (segment equations).
    status : SolverStatus
    """

    method: str
    time_s: FloatArray
    generalized_Nm: Mapping[str, FloatArray]
    knee_force_N: FloatArray
    knee_moment_Nm: FloatArray
    hip_force_N: FloatArray
    hip_moment_Nm: FloatArray
    knee_center_m: FloatArray
    hip_center_m: FloatArray
    q: FloatArray
    residual: float
    status: SolverStatus


def _velocity_vectors(model: LimbModel, q: FloatArray, c: FloatArray, cd: FloatArray,
                      cdd: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Pinocchio tangent velocity and acceleration for coordinate rates (planar knee: local
    components, v = R^T p_dot, a = R^T p_ddot - omega R^T S p_dot)."""
    lm = model.linkage_model
    v = np.zeros(lm.nv)
    a = np.zeros(lm.nv)
    for j, name in enumerate(COORDINATES):
        rec = lm.record(name)
        if name == "knee_angle_r" and model.variant != "hinge":
            th = -c[j]
            t1 = model.knee.translation(th, 1)
            t2 = model.knee.translation(th, 2)
            w, wd = cd[j], cdd[j]
            pd = -t1 * w                              # d theta/dt = -w
            pdd = t2 * w * w - t1 * wd
            ca, sa = math.cos(c[j]), math.sin(c[j])
            RT = np.array([[ca, sa], [-sa, ca]])
            S = np.array([[0.0, -1.0], [1.0, 0.0]])
            v[rec.idx_v:rec.idx_v + 3] = [*(RT @ pd), w]
            a[rec.idx_v:rec.idx_v + 3] = [*(RT @ pdd - w * (RT @ S @ pd)), wd]
        else:
            v[rec.idx_v] = cd[j]
            a[rec.idx_v] = cdd[j]
    return v, a


def _world_wrench(model: LimbModel, q: FloatArray, joint: str, wrench: FloatArray
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    lm = model.linkage_model
    rec = lm.record(joint)
    R, p = lm.tree.joint_placements(q)[rec.pin_joint]
    return R @ wrench[:3], R @ wrench[3:], p


def spatial_inverse_dynamics(model: LimbModel, motion: LimbMotion) -> JointLoadSeries:
    """Full 3D Newton-Euler (RNEA) of the limb for every frame of ``motion``.

    Parameters
    ----------
    model : LimbModel
    motion : LimbMotion

    Returns
    -------
    JointLoadSeries
        ``method="spatial_rnea"``. The knee generalized force of the moving-contact variant is
        the virtual-power sum ``tau_theta - (R tau_xy) . dt/dtheta``.

    Raises
    ------
    ModelError
        Knee flexion outside the tabulated range.
    """
    lm = model.linkage_model
    m = motion.time_s.size
    gen = {k: np.zeros(m) for k in _GENERALIZED}
    kf, km, hf, hm, kc, hc = (np.zeros((m, 3)) for _ in range(6))
    qs = np.zeros((m, lm.nq))
    resid = 0.0
    for i in range(m):
        c = motion.coords[i]
        q = joint_configuration(model, dict(zip(COORDINATES, c)))
        v, a = _velocity_vectors(model, q, c, motion.rates[i], motion.accels[i])
        w = linkage.ExternalWrench("foot", motion.grf_N[i], motion.cop_m[i], motion.free_moment_Nm[i])
        res = linkage.inverse_dynamics(lm, q, v, a, [w])
        resid = max(resid, res.residual)
        for k in _GENERALIZED:
            tau = res.joint_forces[k]
            if k == "knee_angle_r" and model.variant != "hinge":
                ka = c[COORDINATES.index("knee_angle_r")]
                R2 = np.array([[math.cos(ka), -math.sin(ka)], [math.sin(ka), math.cos(ka)]])
                gen[k][i] = tau[2] - float((R2 @ tau[:2]) @ model.knee.translation(-ka, 1))
            else:
                gen[k][i] = float(tau[0])
        poses = body_poses(lm, q)
        Kw = poses["femur"][0] @ model.knee_center_F_m + poses["femur"][1]
        F, M, p = _world_wrench(model, q, "knee_angle_r", res.reactions["knee_angle_r"])
        kf[i], km[i], kc[i] = F, M + np.cross(p - Kw, F), Kw
        F, M, p = _world_wrench(model, q, "hip_rotation_r", res.reactions["hip_rotation_r"])
        hf[i], hm[i], hc[i] = F, M, p
        qs[i] = q
    return JointLoadSeries("spatial_rnea", motion.time_s, {k: _freeze(v) for k, v in gen.items()},
                           _freeze(kf), _freeze(km), _freeze(hf), _freeze(hm), _freeze(kc),
                           _freeze(hc), _freeze(qs), resid, SolverStatus.CONVERGED)


def segment_inverse_dynamics(model: LimbModel, motion: LimbMotion, *,
                             step_s: float = 1e-3) -> JointLoadSeries:
    """The thesis's segment equations (seed 004 eqs 1-6) under the planar-motion assumption.

    Foot (talus + foot), shank and thigh are free bodies solved distal to proximal, in lab axes:
    ``F_prox = m (a - g) - F_dist`` and
    ``M_prox = I_zz alpha_z e_z + (c - P) x m (a - g) - (r_d - P) x F_dist - M_dist``,
    where the centre-of-mass acceleration keeps only its sagittal (X, Y) components and the
    angular acceleration only its Z component (seed 004 "planar motion" assumption; the other
    components obey statics). Kinematics of the centres of mass by central differences of the
    linkage forward kinematics of the spline coordinates (``step_s``).

    Parameters
    ----------
    model : LimbModel
    motion : LimbMotion
    step_s : float [s]

    Returns
    -------
    JointLoadSeries
        ``method="segment_equations"``; generalized forces are the joint moments projected on
        the joint axes (hip on the pelvic Z, X, Y sequence axes, knee on the femoral Z axis).

    Raises
    ------
    ModelError
        Knee flexion outside the tabulated range.
    """
    lm = model.linkage_model
    g = np.array([0.0, -9.80665, 0.0])
    link = lm.linkage
    segs = {"foot": ("talus", "foot"), "shank": ("tibia",), "thigh": ("femur",)}
    m = motion.time_s.size
    gen = {k: np.zeros(m) for k in _GENERALIZED}
    kf, km, hf, hm, kc, hc = (np.zeros((m, 3)) for _ in range(6))
    qs = np.zeros((m, lm.nq))

    def state(t: float) -> tuple[FloatArray, dict[str, tuple[FloatArray, FloatArray]]]:
        c = np.array([s(t) for s in motion.splines])
        q = joint_configuration(model, dict(zip(COORDINATES, c)))
        return q, body_poses(lm, q)

    def seg_com(poses: dict[str, tuple[FloatArray, FloatArray]], names: Sequence[str]) -> tuple[float, FloatArray]:
        ms = [link.body(n).mass or 0.0 for n in names]
        cs = [poses[n][0] @ link.body(n).com + poses[n][1] for n in names]
        mt = float(sum(ms))
        return mt, np.asarray(sum(mi * ci for mi, ci in zip(ms, cs)) / mt, dtype=float)

    def angle(poses: dict[str, tuple[FloatArray, FloatArray]], body: str) -> float:
        R = poses[body][0]
        return math.atan2(R[1, 0], R[0, 0])

    for i, t in enumerate(motion.time_s):
        h = step_s
        q0, P0 = state(t)
        _, Pm = state(t - h)
        _, Pp = state(t + h)
        qs[i] = q0
        loads: dict[str, tuple[FloatArray, FloatArray]] = {}
        F_d = motion.grf_N[i]
        r_d = motion.cop_m[i]
        M_d = motion.free_moment_Nm[i]
        joints = {"foot": P0["talus"][1], "shank": P0["femur"][0] @ model.knee_center_F_m + P0["femur"][1],
                  "thigh": P0["femur"][1]}
        ref_body = {"foot": "foot", "shank": "tibia", "thigh": "femur"}
        for seg in ("foot", "shank", "thigh"):
            mass, c0 = seg_com(P0, segs[seg])
            _, cm = seg_com(Pm, segs[seg])
            _, cp = seg_com(Pp, segs[seg])
            acc = (cp - 2.0 * c0 + cm) / (h * h)
            acc[2] = 0.0                                         # planar motion assumption
            b = ref_body[seg]
            dphi_p = (angle(Pp, b) - angle(P0, b) + math.pi) % (2 * math.pi) - math.pi
            dphi_m = (angle(P0, b) - angle(Pm, b) + math.pi) % (2 * math.pi) - math.pi
            alpha = (dphi_p - dphi_m) / (h * h)
            Izz = sum(float((P0[n][0] @ link.body(n).inertia @ P0[n][0].T)[2, 2]) for n in segs[seg])
            # lumped segment: parallel-axis term of each part about the segment centre
            for n in segs[seg]:
                mn = link.body(n).mass or 0.0
                cn = P0[n][0] @ link.body(n).com + P0[n][1]
                Izz += mn * float((cn - c0)[0] ** 2 + (cn - c0)[1] ** 2)
            P = joints[seg]
            F_p = mass * (acc - g) - F_d
            M_p = (np.array([0.0, 0.0, Izz * alpha]) + np.cross(c0 - P, mass * (acc - g))
                   - np.cross(r_d - P, F_d) - M_d)
            loads[seg] = (F_p, M_p)
            F_d, r_d, M_d = -F_p, P, -M_p
        kf[i], km[i], kc[i] = loads["shank"][0], loads["shank"][1], joints["shank"]
        hf[i], hm[i], hc[i] = loads["thigh"][0], loads["thigh"][1], joints["thigh"]
        Rp, Rf = P0["pelvis"][0], P0["femur"][0]
        c = np.array([s(t) for s in motion.splines])
        # hip generalized forces: M . (axis of each revolute of the Z-X-Y sequence, world)
        ci = {k: c[COORDINATES.index(k)] for k in ("hip_flexion_r", "hip_adduction_r")}

        Rz = _rot_z(ci["hip_flexion_r"])
        cx, sx = math.cos(ci["hip_adduction_r"]), math.sin(ci["hip_adduction_r"])
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
        axes = (Rp[:, 2], Rp @ Rz[:, 0], Rp @ Rz @ Rx[:, 1])
        for k, ax in zip(("hip_flexion_r", "hip_adduction_r", "hip_rotation_r"), axes):
            gen[k][i] = float(hm[i] @ ax)
        gen["knee_angle_r"][i] = float(km[i] @ Rf[:, 2])
        ank = lm.record("ankle_angle_r").joint
        ax_a = P0["tibia"][0] @ ank.frame1.rotation[:, 2]
        gen["ankle_angle_r"][i] = float(loads["foot"][1] @ ax_a)
        sub = lm.record("subtalar_angle_r").joint
        ax_s = P0["talus"][0] @ sub.frame1.rotation[:, 2]
        st_pt = P0["foot"][1]
        gen["subtalar_angle_r"][i] = float((loads["foot"][1] + np.cross(joints["foot"] - st_pt,
                                                                        loads["foot"][0])) @ ax_s)
    return JointLoadSeries("segment_equations", motion.time_s,
                           {k: _freeze(v) for k, v in gen.items()}, _freeze(kf), _freeze(km),
                           _freeze(hf), _freeze(hm), _freeze(kc), _freeze(hc), _freeze(qs), 0.0,
                           SolverStatus.CONVERGED)


@dataclass(frozen=True)
class ReferenceComparison:
    """RMS differences [N m] between our generalized forces and OpenSim's, over common frames.

    Attributes
    ----------
    rms_Nm : mapping of coordinate name to float
    peak_reference_Nm : mapping of coordinate name to float
        max |reference| over the frames, for scale.
    time_s : ndarray, shape (m,)
    """

    rms_Nm: Mapping[str, float]
    peak_reference_Nm: Mapping[str, float]
    time_s: FloatArray


def compare_with_reference(series: JointLoadSeries, reference: "object",
                           names: Sequence[str] = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")
                           ) -> ReferenceComparison:
    """RMS difference between ``series`` and OpenSim's ID table (``<coordinate>_moment`` columns),
    the reference linearly interpolated at ``series.time_s``.

    Parameters
    ----------
    series : JointLoadSeries
    reference : TimeSeriesTable
        :func:`lowerlimb.gait.load_reference_inverse_dynamics`.
    names : sequence of str

    Returns
    -------
    ReferenceComparison

    Raises
    ------
    DataError
        Unknown column, or no overlap in time.
    """
    t_ref = reference.time_s  # type: ignore[attr-defined]
    sel = (series.time_s >= t_ref[0]) & (series.time_s <= t_ref[-1])
    if not np.any(sel):
        raise DataError("no common times between the series and the reference")
    t = series.time_s[sel]
    rms, peak = {}, {}
    for n in names:
        ref = np.interp(t, t_ref, reference.column(f"{n}_moment"))  # type: ignore[attr-defined]
        ours = np.asarray(series.generalized_Nm[n])[sel]
        rms[n] = float(np.sqrt(np.mean((ours - ref) ** 2)))
        peak[n] = float(np.max(np.abs(ref)))
    return ReferenceComparison(rms, peak, _freeze(t))
