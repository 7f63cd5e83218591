"""Schutte's lower-limb model (seed 004) on the bundled OpenSim subject, as a ``linkage``.

Bodies and frames
-----------------
Lab and body frames follow OpenSim (X anterior, Y up / cephalic, Z right = lateral for the right
limb), which are also the axes of Brand's local frames (seed 004 Fig. 1, Table 1), so a Brand frame
differs from the body frame only by its origin (and the 7 deg turn of the tibial frame):

* ``pelvis`` (origin of the OpenSim pelvis); Brand's pelvic frame has its origin at the hip centre.
* ``femur`` (origin at the hip centre); Brand's femoral frame, the femoral ligament frame and the
  femoral surface frame have their origin at the knee centre (epicondyle midpoint) ``K``.
* ``tibia`` (origin at the knee centre at full extension); Brand's tibial frame has its origin at
  the ankle centre and its y axis through the tuberosity, 7 deg from the plateau-to-ankle
  "vertical" (seed 004, after Table 2): ``p_tibia = A + Rz(-7 deg) p_Brand``. The tibial
  ligament / surface frame has its origin at the tibial centre of mass, ``d0`` below K
  (see "Knee frames").
* ``talus`` (OpenSim talus), ``foot`` (calcaneus and toes lumped, mtp locked at 0 as in the
  bundled kinematics).
* ``patella``: a point of the femur whose position depends on flexion (seed 004 eqs before eq 1).

Coordinates (the OpenSim gait2392/2354 names are the joint names, so that the joint variables are
the OpenSim coordinates themselves): pelvis ``pelvis_tx, pelvis_ty, pelvis_tz`` (prismatic) then
``pelvis_tilt`` (Z), ``pelvis_list`` (X), ``pelvis_rotation`` (Y) through massless bodies; hip as
three revolutes ``hip_flexion_r`` (Z), ``hip_adduction_r`` (X), ``hip_rotation_r`` (Y) at the hip
centre (the gait2392 body-fixed Z-X-Y sequence, i.e. the spherical hip as a composite chain whose
variables are the OpenSim coordinates); ``knee_angle_r`` about the femoral Z axis (negative in
flexion; thesis flexion theta = -knee_angle_r); ``ankle_angle_r`` and ``subtalar_angle_r`` about
the gait2392 oblique axes.

Knee variants (seed 004, "Anatomical model"):

* ``"hinge"``: fixed centre K, the tibia turns about the femoral Z axis through K.
* ``"moving_contact"``: the tibial contact point follows a rolling-sliding path of the two
  Moeinzadeh profiles (eqs 6-7) from the full-extension contact (tibial arc = 1/4 of the
  femoral arc, :data:`ROLLING_FRACTION`); Fig. 5 (Iseki's data) is not printed, so this path
  is its replacement. The contact condition (eq 11, colinear normals) and the arc condition fix
  the femoral and tibial contact points, hence R0(theta) (eq 8). The knee is a planar joint whose translation is
  prescribed by theta.

Knee frames (what was wrong, and the fix; numbers for the bundled subject)
--------------------------------------------------------------------------
The thesis says that its femoral surface / ligament frame has its origin at the epicondyle
midpoint. Its own data say otherwise: in Table 4 the collateral ligaments (which attach at the
epicondyles) lie 23-40 mm *posterior* of that origin, and the femoral profile (eq 7) is not
centred on it (its distance from the origin grows from 29.9 mm at the extension contact to
44 mm at x = -35 mm, so any surface-guided tibia moves 7.7 mm distally at 20 deg relative to a
turn about that origin). The first version put this origin on OpenSim's knee centre K: the
tibial centre of mass of the thesis frames then sat 29.9 mm posterior of the subject's tibial
shaft, the contact point 22 mm posterior of K, and with the pure-rolling replacement of Fig. 5
the cruciates and the deep MCL were stretched by 6-31 % between 20 and 60 deg (peak ligament
moment 24.6 N m; 81 N m with the hinge about the thesis origin).

Fix: (1) the tibial surface / ligament frame is anchored where the thesis defines it, at the
subject's tibial centre of mass (``com_m`` of tibia_r); R0 at full extension (eq 8,
(-29.9, -177.3) mm) then puts the thesis femoral origin at (+29.9, -7.3) mm from K
(:attr:`KneeKinematics.femoral_origin_m`), the collaterals' femoral points within 10-16 mm
of K (46-60 mm before) and the extension contact 7.9 mm anterior of K. (2) The unprinted
Iseki contact path (Fig. 5) is replaced by a rolling-sliding path with
:data:`ROLLING_FRACTION` = 1/4 of tibial arc per femoral arc instead of pure rolling. Pure
rolling moves the tibial contact 24 mm back by 45 deg and tightens the ACL (ratio 1.19 at
45 deg), contradicting the thesis's Fig. 12 text ("greatest loading near full extension ...
most slack between 30 and 50 deg"); with 1/4 the contact moves 3.9 mm back by 30 deg, all
bundles but the anterior PCL are slack from 20 to 45 deg (|ligament moment| 0.17 N m at 20 deg,
0.13 at 30, 0.8 at 45), and the PCL re-tightens by 60 deg. 1/4 is a choice made against the
thesis's qualitative text, not a reading of Fig. 5. (3) Slack lengths by eq 5 from the model's
own full-extension lengths (the thesis's procedure): they agree with Table 5 to 0.6 mm (the
surfaces put the tibial frame 0.6 mm above the Table 4/5 fit of knee_parameters.md 1.3).

What the thesis data cannot give: small ligament moments *at* full extension. Table 5 sets
e_j = +5 % on 10 of the 13 bundles there, so at 0 deg the bundles carry 750 N together and
13.4 N m about the flexion axis (5.7 N m ab/adduction) whatever the kinematics. Table 8's
0.012 / 0.124 / 0.032 N m ("nearly fully extended", running) is reproduced only at 15-30 deg
of flexion (|M| 1.1 N m at 10 deg, 0.17 at 20). The walking stance of the bundled trial spends
most frames at 4-10 deg, where the ligament moment is 1-4 N m (largest component 4.2 N m over the stance).
The hinge (turning about K) is not a thesis ligament case; with it the PCL and the MCL
oblique / deep fibres stretch with flexion (7-23 % at 20-30 deg).

Segment parameters are those of the scaled OpenSim subject01 model (package table
``opensim_subject01.csv``), not de Leva's, so that the 3D inverse dynamics can be compared with
OpenSim's own. Brand's attachments are scaled with Table 6 multiplied per segment by the ratio of
the subject's segment length to the thesis subject's (femoral and pelvic factors by the thigh
ratio, tibial factors by the tibial-cephalic ratio) - a documented choice, since the subject's
pelvic and epicondylar widths are not measured.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from importlib import resources
from typing import Final, Literal, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

import linkage
from linkage.constraints import body_poses
from linkage.exceptions import DataError, ModelError

from .tables import (JointSurfaces, load_joint_surfaces, load_knee_ligaments, load_muscles,
                     load_pcsa, load_scale_factors, scale_attachments)

__all__ = [
    "KneeVariant", "LimbModel", "LimbPose", "KneeKinematics", "build_limb_model",
    "knee_kinematics", "patella_position", "patellar_ratio", "thesis_rotation_matrix",
    "grood_suntay_angles", "limb_pose", "muscle_lengths", "ligament_forces",
    "COORDINATES", "THETA_CRITICAL_RAD", "ROLLING_FRACTION", "joint_configuration",
]

KneeVariant = Literal["hinge", "moving_contact"]
FloatArray = NDArray[np.float64]

#: Linkage joint variables in the order of the trial's coordinate columns [rad | m].
COORDINATES: Final = ("pelvis_tx", "pelvis_ty", "pelvis_tz", "pelvis_tilt", "pelvis_list",
                      "pelvis_rotation", "hip_flexion_r", "hip_adduction_r", "hip_rotation_r",
                      "knee_angle_r", "ankle_angle_r", "subtalar_angle_r")
# seed 004, patella paragraph: radius 3.9 cm about the epicondyle midpoint, 2.2 cm minimal distance
PATELLA_RADIUS_M: Final = 0.039
PATELLA_OFFSET_M: Final = 0.022
#: theta_c with 2.2 = 3.9 cos(theta_c) (seed 004: "theta_c = 56 deg")
THETA_CRITICAL_RAD: Final = math.acos(PATELLA_OFFSET_M / PATELLA_RADIUS_M)
# Tibial contact at full extension on the tibial profile [m]: the point where the slopes of eqs 6-7
# match with the tibial centre of mass at (-29.9, -177.3) mm from the epicondyle midpoint;
# reconstructed from the Table 4/5 slack lengths (project note knee_parameters.md section 1.3).
TIBIAL_CONTACT_FULL_EXTENSION_M: Final = 0.0079
#: Tibial arc length per femoral arc length of the contact path (Fig. 5 replacement): 1/4,
#: i.e. one part rolling to three parts sliding; see the module docstring, "Knee frames".
ROLLING_FRACTION: Final = 0.25
# Flexion range over which the rolling path is tabulated [rad]
_KNEE_GRID: Final = np.deg2rad(np.arange(-5.0, 65.0 + 1e-9, 0.5))
_MUSCLE_SEGMENTS: Final = ("pelvis", "femur", "tibia", "foot", "patella")


def _freeze(a: ArrayLike) -> FloatArray:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


def _rot_z(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# --------------------------------------------------------------------------------------------
# subject table
# --------------------------------------------------------------------------------------------
def _read_subject() -> dict[tuple[str, str], FloatArray]:
    try:
        text = (resources.files("lowerlimb") / "data" / "opensim_subject01.csv").read_text("utf-8")
    except OSError as e:  # pragma: no cover - packaging error
        raise DataError("cannot read package table 'opensim_subject01.csv'") from e
    rows = list(csv.reader(text.splitlines()[1:]))
    out: dict[tuple[str, str], FloatArray] = {}
    for k, r in enumerate(rows[1:], start=3):
        if not r:
            continue
        vals = [float(v) for v in r[2:5] if v.strip()]
        if not all(math.isfinite(v) for v in vals):
            raise DataError(f"opensim_subject01.csv: line {k}: non-finite value")
        key = (r[0], r[1])
        if r[0] == "knee_spline_knot":
            key = (r[0], f"{r[1]}@{r[2]}")
        out[key] = np.array(vals)
    return out


def _lerp_knots(tab: dict[tuple[str, str], FloatArray], name: str) -> float:
    knots = sorted((float(v[0]), float(v[1])) for (q, k), v in tab.items()
                   if q == "knee_spline_knot" and k.startswith(name + "@"))
    (x0, y0), (x1, y1) = knots
    return float(y0 + (0.0 - x0) * (y1 - y0) / (x1 - x0))


# --------------------------------------------------------------------------------------------
# knee kinematics: patella, ratio S, contact path
# --------------------------------------------------------------------------------------------
def patella_position(theta_rad: float) -> FloatArray:
    """Patella point in the femoral (Brand) frame, seed 004 patella paragraph [m].

    Parameters
    ----------
    theta_rad : float
        Knee flexion theta [rad] (positive in flexion).

    Returns
    -------
    ndarray, shape (3,)
        (Xp, Yp, 0): on the 3.9 cm arc for theta <= theta_c, else on the line 2.2 cm anterior.
    """
    r, c = PATELLA_RADIUS_M, PATELLA_OFFSET_M
    th = float(theta_rad)
    if th <= THETA_CRITICAL_RAD:
        return np.array([r * math.cos(th), -r * math.sin(th), 0.0])
    return np.array([c, -r * math.sin(th) + (c - r * math.cos(th)) / math.tan(th), 0.0])


def patellar_ratio(theta_rad: float) -> float:
    """S = F_Q / F_PL of seed 004 eq 2 (Ellis, Buff): 1 below 30 deg, then 1.2 - 0.4 theta/60.

    Parameters
    ----------
    theta_rad : float
        Knee flexion [rad].

    Returns
    -------
    float [-]
    """
    deg = math.degrees(theta_rad)
    return 1.0 if deg < 30.0 else -(0.4 / 60.0) * deg + 1.2


def _cumulative_arc(poly_der: FloatArray, x: FloatArray, x_ref: float) -> FloatArray:
    """Arc length of a polynomial profile from ``x_ref`` to each ``x`` (monotone decreasing
    grid ``x``), positive for x < x_ref [m]; trapezoidal rule on the dense grid."""
    d = np.polynomial.polynomial.polyval(x, poly_der)
    ds = np.sqrt(1.0 + d * d)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (ds[1:] + ds[:-1]) * np.abs(np.diff(x)))])
    return cum - float(np.interp(x_ref, x[::-1], cum[::-1]))


@dataclass(frozen=True)
class KneeKinematics:
    """Tabulated knee motion of one variant, in the femoral knee frame (origin K, Brand axes).

    Attributes
    ----------
    variant : str
    theta_rad : ndarray, shape (m,)
        Flexion grid [rad].
    translation_m : ndarray, shape (m, 2)
        t(theta): tibia-body origin in the femoral knee frame minus its extension position [m]
        (the planar-joint translation; zero for the hinge).
    femoral_contact_m, tibial_contact_m : ndarray, shape (m, 2)
        Contact point on the femur (thesis femoral surface frame, i.e. relative to
        ``femoral_origin_m``) and on the tibia (tibia body frame) [m].
    d0_m : ndarray, shape (2,)
        Tibial surface / ligament frame origin in the tibia body frame [m]
        (``femoral_origin_m + R0(0)``).
    femoral_origin_m : ndarray, shape (2,)
        Thesis femoral surface / ligament frame origin relative to K, femoral axes [m].
    rolling_fraction : float
        Tibial arc per femoral arc of the contact path [-] (0 for the hinge: unused).
    """

    variant: str
    theta_rad: FloatArray
    translation_m: FloatArray
    femoral_contact_m: FloatArray
    tibial_contact_m: FloatArray
    d0_m: FloatArray
    femoral_origin_m: FloatArray = field(default_factory=lambda: _freeze(np.zeros(2)))
    rolling_fraction: float = 1.0
    _splines: tuple[CubicSpline, ...] = field(repr=False, compare=False, default=())

    def _check(self, theta: float) -> None:
        if not (self.theta_rad[0] <= theta <= self.theta_rad[-1]):
            raise ModelError(f"knee flexion {math.degrees(theta):.2f} deg outside the tabulated "
                             f"range [{math.degrees(self.theta_rad[0]):.0f}, "
                             f"{math.degrees(self.theta_rad[-1]):.0f}] deg")

    def translation(self, theta_rad: float, derivative: int = 0) -> FloatArray:
        """t(theta) or its derivative d^k t / d theta^k [m / rad^k], shape (2,)."""
        self._check(theta_rad)
        return np.array([s(theta_rad, derivative) for s in self._splines[:2]])

    def tibial_contact(self, theta_rad: float) -> FloatArray:
        """Tibial contact point in the tibia body frame [m], shape (3,) (z = 0)."""
        self._check(theta_rad)
        return np.array([self._splines[2](theta_rad), self._splines[3](theta_rad), 0.0])

    def contact_normal(self, theta_rad: float, surfaces: JointSurfaces) -> FloatArray:
        """Unit normal at the contact (tibia body frame), pointing from the femur into the tibia,
        shape (3,). For the hinge: the tibial long axis (-y)."""
        if self.variant == "hinge":
            return np.array([0.0, -1.0, 0.0])
        u = float(self.tibial_contact(theta_rad)[0] - self.d0_m[0])
        n = np.array([-float(surfaces.tibia(u, 1)), 1.0, 0.0])
        return np.asarray(-n / np.linalg.norm(n), dtype=float)


def knee_kinematics(variant: KneeVariant, surfaces: JointSurfaces | None = None, *,
                    tibial_contact_extension_m: float = TIBIAL_CONTACT_FULL_EXTENSION_M,
                    rolling_fraction: float = ROLLING_FRACTION,
                    femoral_origin_m: ArrayLike = (0.0, 0.0)) -> KneeKinematics:
    """Contact path of the knee (seed 004 eqs 6-11) on a flexion grid of -5..65 deg.

    Femoral profile (eq 7) in the femoral knee frame: ``(x, -f(x))`` (f is measured distally);
    tibial profile (eq 6) in the tibial surface frame: ``(u, g(u))``. The tibia is turned by
    ``Rz(-theta)``. At each theta the contact satisfies eq 11 (colinear normals) and, for
    ``"moving_contact"``, rolling without slipping from the extension contact (equal arc
    lengths on both profiles) - the replacement of the unprinted Fig. 5. Then
    ``R0 = S_F(x_c) - Rz(-theta) S_T(u_c)`` (eq 8).

    Parameters
    ----------
    variant : {"hinge", "moving_contact"}
    surfaces : JointSurfaces, optional
        Default :func:`lowerlimb.tables.load_joint_surfaces`.
    tibial_contact_extension_m : float [m]
        u_c at full extension.
    rolling_fraction : float [-]
        Arc length on the tibia per arc length on the femur (1: pure rolling, 0: the tibial
        contact stays put and the femur slides). Default :data:`ROLLING_FRACTION`.
    femoral_origin_m : array_like, shape (2,) [m]
        Origin of the thesis's femoral surface / ligament frame relative to the knee centre K
        (femoral axes x anterior, y proximal); the hinge turns about K itself. Default (0, 0):
        the two coincide, as the thesis's text says (see :func:`build_limb_model` for why the
        model does not use that).

    Returns
    -------
    KneeKinematics

    Raises
    ------
    ModelError
        Unknown variant, or the contact equations have no solution on the grid.
    """
    if variant not in ("hinge", "moving_contact"):
        raise ModelError(f"unknown knee variant {variant!r}; known: ['hinge', 'moving_contact']")
    s = load_joint_surfaces() if surfaces is None else surfaces
    f = np.asarray(s.femur_coefficients)
    g = np.asarray(s.tibia_coefficients)
    fd = np.asarray(np.polynomial.polynomial.polyder(f), dtype=float)
    gd = np.asarray(np.polynomial.polynomial.polyder(g), dtype=float)
    pv = np.polynomial.polynomial.polyval
    u0 = float(tibial_contact_extension_m)
    slope0 = -float(pv(u0, gd))          # eq 11 at theta = 0: f'(x0) = -g'(u0)
    try:
        x0 = brentq(lambda x: float(pv(x, fd)) - slope0, -0.045, 0.0)
    except ValueError as exc:
        raise ModelError("no full-extension contact on the femoral profile") from exc
    r0 = np.array([x0, -float(pv(x0, f))]) - np.array([u0, float(pv(u0, g))])   # R0(0), eq 8
    e = np.asarray(femoral_origin_m, dtype=float).reshape(2)
    d0 = e + r0               # tibial surface frame origin in the tibia body frame (origin K)
    th = _KNEE_GRID
    m = th.size
    trans = np.zeros((m, 2))
    fc = np.zeros((m, 2))
    tc = np.zeros((m, 2))
    if variant == "hinge":
        for k, t in enumerate(th):
            R = _rot_z(-t)[:2, :2]
            fc[k] = R @ (np.array([u0, float(pv(u0, g))]) + d0) - e   # turns about K
            tc[k] = d0 + np.array([u0, float(pv(u0, g))])
    else:
        # parametrise by the femoral contact x_c: rolling gives u_c (equal arc lengths), eq 11
        # gives theta = atan(g'(u_c)) - atan(-f'(x_c)); then interpolate onto the theta grid
        xs = np.linspace(x0 + 0.012, x0 - 0.045, 6001)
        s_f = _cumulative_arc(fd, xs, x0)                    # arc from x0, positive posteriorly
        ug = np.linspace(u0 + 0.1, u0 - 0.1, 20001)
        s_t = _cumulative_arc(gd, ug, u0)
        if rolling_fraction * s_f.max() > s_t.max() or rolling_fraction * s_f.min() < s_t.min():
            raise ModelError("knee contact: the rolling path leaves the tibial profile")
        if not 0.0 <= rolling_fraction <= 1.0:
            raise ModelError(f"rolling_fraction must lie in [0, 1], got {rolling_fraction}")
        us = np.interp(rolling_fraction * s_f, s_t, ug)
        thetas = np.arctan(np.polynomial.polynomial.polyval(us, gd)) \
            - np.arctan(-np.polynomial.polynomial.polyval(xs, fd))
        if np.any(np.diff(thetas) <= 0.0):
            raise ModelError("knee contact: flexion is not monotone along the rolling path")
        if thetas[0] > th[0] or thetas[-1] < th[-1]:
            raise ModelError(f"knee contact: rolling path covers only "
                             f"[{math.degrees(thetas[0]):.1f}, {math.degrees(thetas[-1]):.1f}] deg")
        sol = np.column_stack([CubicSpline(thetas, xs)(th), CubicSpline(thetas, us)(th)])
        for k, t in enumerate(th):
            R = _rot_z(-t)[:2, :2]
            xc, uc = sol[k]
            sf = np.array([xc, -float(pv(xc, f))])
            st = np.array([uc, float(pv(uc, g))])
            d = sf - R @ st                       # R0(theta), eq 8 (thesis femoral frame)
            trans[k] = e + d - R @ d0
            fc[k] = sf
            tc[k] = d0 + st
    splines = tuple(CubicSpline(th, col) for col in (trans[:, 0], trans[:, 1], tc[:, 0], tc[:, 1]))
    return KneeKinematics(variant, _freeze(th), _freeze(trans), _freeze(fc), _freeze(tc),
                          _freeze(d0), _freeze(e), float(rolling_fraction), splines)


# --------------------------------------------------------------------------------------------
# rotations and knee angles
# --------------------------------------------------------------------------------------------
def thesis_rotation_matrix(theta_rad: float, phi_rad: float, gamma_rad: float) -> FloatArray:
    """The thesis's [Q] (seed 004, before eq 13) in its lab axes (x anterior, y lateral, z up).

    The printed matrix lost its third column in the scan; the two printed columns are those of
    ``Rz(gamma) Rx(-phi) Ry(theta)`` (reconstructed from the printed entries), whose third
    column completes it.

    Parameters
    ----------
    theta_rad, phi_rad, gamma_rad : float
        Flexion, adduction, external rotation [rad].

    Returns
    -------
    ndarray, shape (3, 3)
    """
    ct, st = math.cos(theta_rad), math.sin(theta_rad)
    cp, sp = math.cos(phi_rad), math.sin(phi_rad)
    cg, sg = math.cos(gamma_rad), math.sin(gamma_rad)
    Rz = np.array([[cg, -sg, 0.0], [sg, cg, 0.0], [0.0, 0.0, 1.0]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, sp], [0.0, -sp, cp]])
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    return np.asarray(Rz @ Rx @ Ry, dtype=float)


def grood_suntay_angles(R_GF: ArrayLike, R_GT: ArrayLike) -> FloatArray:
    """Grood-Suntay joint-coordinate angles of the right knee (Grood and Suntay 1983).

    Axes: e1 = femoral medio-lateral (Z), e3 = tibial long axis (Y), floating e2 = e3 x e1.

    Parameters
    ----------
    R_GF, R_GT : array_like, shape (3, 3)
        Rotations of the femur and the tibia in the lab frame.

    Returns
    -------
    ndarray, shape (3,) [rad]
        flexion (positive when the tibia swings posteriorly), adduction (varus, positive when
        the tibia tilts medially), external rotation of the tibia.

    Raises
    ------
    DataError
        Non-finite or non-orthonormal input.
    """
    F = np.asarray(R_GF, dtype=float)
    T = np.asarray(R_GT, dtype=float)
    for nm, R in (("R_GF", F), ("R_GT", T)):
        if R.shape != (3, 3) or not np.all(np.isfinite(R)) or not np.allclose(R.T @ R, np.eye(3), atol=1e-8):
            raise DataError(f"{nm}: expected a finite 3x3 rotation matrix")
    e1 = F[:, 2]
    e3 = T[:, 1]
    e2 = np.cross(e3, e1)
    e2 /= np.linalg.norm(e2)
    flexion = math.atan2(-float(np.dot(e2, F[:, 1])), float(np.dot(e2, F[:, 0])))
    adduction = math.asin(float(np.clip(np.dot(e1, e3), -1.0, 1.0)))   # right knee: +z lateral
    rotation = math.atan2(float(np.dot(np.cross(e2, T[:, 0]), e3)), float(np.dot(T[:, 0], e2)))
    return np.array([flexion, adduction, -rotation])


# --------------------------------------------------------------------------------------------
# the model
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LimbModel:
    """Subject, muscles, ligaments and the compiled linkage of one knee variant.

    Attributes
    ----------
    variant : str
        ``"hinge"`` or ``"moving_contact"``.
    linkage_model : linkage.Model
        Compiled tree: ground, pelvis (6 coordinates), femur (3 hip revolutes), tibia (knee),
        talus, foot. Joint variables named as :data:`COORDINATES`.
    knee : KneeKinematics
    body_mass_kg : float
    hip_center_P_m, knee_center_F_m, ankle_center_T_m : ndarray, shape (3,)
        Hip centre in the pelvis frame, knee centre in the femur frame, ankle centre in the
        tibia frame [m].
    muscle_keys, muscle_names : tuple of str, length n (38: 37 muscles + patellar ligament)
    origin_segment, insertion_segment : tuple of str, length n
    p_origin_m, p_insertion_m : ndarray, shape (n, 3)
        Attachments in their segment's body frame [m] (rows on the patella are zero: the point
        is given by :func:`patella_position`, a function of flexion).
    pcsa_m2 : ndarray, shape (n,)
        PCSA of the 37 muscles (Table 3) and, for the patellar ligament, the summed quadriceps
        area (only used to scale the solver; its upper bound is removed).
    ligament_keys : tuple of str, length 13
    lig_femur_m, lig_tibia_m : ndarray, shape (13, 3)
        Ligament attachments in the femur / tibia body frames [m].
    lig_stiffness_N, lig_slack_m : ndarray, shape (13,)
        Eq 31: F = stiffness * strain^2 [N]; slack length l0 [m].
    scale_factors_m : mapping of str to float
        The subject's Table 2 factors [m].
    """

    variant: str
    linkage_model: linkage.Model
    knee: KneeKinematics
    body_mass_kg: float
    hip_center_P_m: FloatArray
    knee_center_F_m: FloatArray
    ankle_center_T_m: FloatArray
    muscle_keys: tuple[str, ...]
    muscle_names: tuple[str, ...]
    origin_segment: tuple[str, ...]
    insertion_segment: tuple[str, ...]
    p_origin_m: FloatArray
    p_insertion_m: FloatArray
    pcsa_m2: FloatArray
    ligament_keys: tuple[str, ...]
    lig_femur_m: FloatArray
    lig_tibia_m: FloatArray
    lig_stiffness_N: FloatArray
    lig_slack_m: FloatArray
    scale_factors_m: Mapping[str, float]
    surfaces: JointSurfaces

    @property
    def n_muscles(self) -> int:
        """Number of force unknowns (37 muscles + patellar ligament)."""
        return len(self.muscle_keys)


def _combine(parts: Sequence[tuple[float, FloatArray, FloatArray, FloatArray]]
             ) -> tuple[float, FloatArray, FloatArray]:
    """Lump bodies (mass, com, inertia about com, origin offset) into one (same axes)."""
    m = float(sum(p[0] for p in parts))
    c = np.asarray(sum(p[0] * (p[3] + p[1]) for p in parts) / m, dtype=float)
    Itot = np.zeros((3, 3))
    for mi, ci, Ii, oi in parts:
        r = oi + ci - c
        Itot += Ii + mi * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return m, c, Itot


def build_limb_model(variant: KneeVariant = "moving_contact") -> LimbModel:
    """Build the right lower limb of the bundled subject with knee ``variant``.

    Parameters
    ----------
    variant : {"hinge", "moving_contact"}

    Returns
    -------
    LimbModel

    Raises
    ------
    ModelError
        Unknown variant; DataError if a package table is malformed.
    """
    tab = _read_subject()
    # thesis frames on the subject (module docstring, "Knee frames"): the tibial surface /
    # ligament frame sits at the subject's tibial centre of mass, which fixes the femoral one
    r0 = knee_kinematics("hinge").d0_m                  # R0 at full extension, eq 8
    com_t = tab[("com_m", "tibia_r")]
    e_F = np.array([com_t[0], com_t[1]]) - r0
    knee = knee_kinematics(variant, femoral_origin_m=e_F)
    H = tab[("location_m", "hip_r")]
    s_f = float(tab[("scale", "femur_r")][0])
    K = np.array([_lerp_knots(tab, "translation1") * s_f, _lerp_knots(tab, "translation2") * s_f, 0.0])
    A = tab[("location_m", "ankle_r")]
    ST = tab[("location_m", "subtalar_r")]
    MTP = tab[("location_m", "mtp_r")]
    mass = float(tab[("body_mass_kg", "subject01")][0])

    def body(nm: str) -> tuple[float, FloatArray, FloatArray]:
        return (float(tab[("mass_kg", nm)][0]), tab[("com_m", nm)], np.diag(tab[("inertia_kgm2", nm)]))

    mf, cf, If = body("femur_r")
    mt, ct, It = body("tibia_r")
    ma, ca, Ia = body("talus_r")
    mc, cc, Ic = body("calcn_r")
    mo, co, Io = body("toes_r")
    m_foot, c_foot, I_foot = _combine([(mc, cc, Ic, np.zeros(3)), (mo, co, Io, MTP)])

    # Table 6 scaled to the subject (module docstring)
    factors = load_scale_factors()
    thesis_thigh = factors.value("femoral_cephalic")
    thigh = float(np.linalg.norm(K))
    shank = float(np.linalg.norm(A))                       # knee centre to ankle centre
    tib_ceph = (shank - 0.04) / math.cos(math.radians(7.0))   # inverse of schutte_shank_length
    r_f = thigh / thesis_thigh
    r_t = tib_ceph / factors.value("tibial_cephalic")
    new = {}
    for key, frame in zip(factors.keys, factors.frames):
        ratio = r_t if frame == "tibia" else r_f
        new[key] = factors.value(key) * ratio
    new["femoral_cephalic"] = thigh
    new["tibial_cephalic"] = tib_ceph
    subject = factors.with_values(new)
    muscles = load_muscles()
    att = scale_attachments(muscles, subject)
    R7 = _rot_z(-muscles.tibial_axis_rotation_rad)
    A_T = A

    def to_body(p: FloatArray, frame: str, segment: str) -> FloatArray:
        if frame == "pelvis":
            return H + p
        if frame in ("femur", "femur_gastrocnemius"):
            return K + p
        if frame == "tibia":
            q = A_T + R7 @ p
            if segment == "foot":                # gastrocnemius insertion: fixed to the foot
                return q - A_T - ST
            return q
        if frame == "patella":
            return np.zeros(3)
        raise DataError(f"unknown muscle frame {frame!r}")

    n = len(muscles.keys)
    po = np.array([to_body(att.p_origin_m[i], muscles.origin_frame[i], muscles.origin_segment[i]) for i in range(n)])
    pi = np.array([to_body(att.p_insertion_m[i], muscles.insertion_frame[i], muscles.insertion_segment[i]) for i in range(n)])
    for seg in muscles.origin_segment + muscles.insertion_segment:
        if seg not in _MUSCLE_SEGMENTS:
            raise DataError(f"unknown muscle segment {seg!r}; known: {list(_MUSCLE_SEGMENTS)}")
    pcsa = load_pcsa()
    if pcsa.keys != muscles.keys[:len(pcsa.keys)]:
        raise DataError("pcsa.csv and brand_muscles.csv list different muscles")
    quad = [pcsa.keys.index(k) for k in ("rectus_femoris", "vastus_intermedius", "vastus_lateralis", "vastus_medialis")]
    areas = np.concatenate([pcsa.area_m2, [float(np.sum(pcsa.area_m2[quad]))]])

    ligs = load_knee_ligaments()
    # ligament frames: X anterior, Y lateral, Z proximal -> body (x, y, z) = (X, Z, Y)
    perm = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    d0 = np.array([knee.d0_m[0], knee.d0_m[1], 0.0])
    lf = K + np.array([e_F[0], e_F[1], 0.0]) + ligs.p_F_m @ perm.T
    lt = d0 + ligs.p_T_m @ perm.T
    # eq 5: l0 = l_j / (1 + e_j) with l_j the model's own full-extension length (the thesis's
    # procedure); agrees with the printed Table 5 l0 to 0.6 mm (test_ligament_lengths_table5)
    slack = np.linalg.norm(lf - (K + lt), axis=1) / (1.0 + ligs.strain_full_extension)

    b = linkage.LinkageBuilder(f"schutte_right_limb_{variant}")
    b.add_body("ground", ground=True)
    g_chain = [("pelvis_tx", "prismatic", (1.0, 0.0, 0.0)), ("pelvis_ty", "prismatic", (0.0, 1.0, 0.0)),
               ("pelvis_tz", "prismatic", (0.0, 0.0, 1.0)), ("pelvis_tilt", "revolute", (0.0, 0.0, 1.0)),
               ("pelvis_list", "revolute", (1.0, 0.0, 0.0)), ("pelvis_rotation", "revolute", (0.0, 1.0, 0.0))]
    prev = "ground"
    for k, (jn, jt, ax) in enumerate(g_chain):
        child = "pelvis" if k == len(g_chain) - 1 else f"_pelvis_{k}"
        b.add_body(child)
        b.add_joint(jn, jt, prev, child, origin=(0.0, 0.0, 0.0), axis=ax)
        prev = child
    hip = [("hip_flexion_r", (0.0, 0.0, 1.0)), ("hip_adduction_r", (1.0, 0.0, 0.0)),
           ("hip_rotation_r", (0.0, 1.0, 0.0))]
    X_femur = linkage.Pose(np.eye(3), H)
    for k, (jn, ax) in enumerate(hip):
        child = "femur" if k == 2 else f"_hip_{k}"
        if child == "femur":
            b.add_body("femur", mass=mf, com=cf, inertia=If, pose=X_femur)
        else:
            b.add_body(child, pose=X_femur)
        b.add_joint(jn, "revolute", prev, child, origin=H, axis=ax)
        prev = child
    X_tibia = linkage.Pose(np.eye(3), H + K)
    b.add_body("tibia", mass=mt, com=ct, inertia=It, pose=X_tibia)
    if variant == "hinge":
        b.add_joint("knee_angle_r", "revolute", "femur", "tibia", origin=H + K, axis=(0.0, 0.0, 1.0))
    else:
        b.add_joint("knee_angle_r", "planar", "femur", "tibia", origin=H + K, axis=(0.0, 0.0, 1.0))
    X_talus = linkage.Pose(np.eye(3), H + K + A)
    b.add_body("talus", mass=ma, com=ca, inertia=Ia, pose=X_talus)
    b.add_joint("ankle_angle_r", "revolute", "tibia", "talus", origin=H + K + A,
                axis=tab[("axis", "ankle_r")])
    X_foot = linkage.Pose(np.eye(3), H + K + A + ST)
    b.add_body("foot", mass=m_foot, com=c_foot, inertia=I_foot, pose=X_foot)
    b.add_joint("subtalar_angle_r", "revolute", "talus", "foot", origin=H + K + A + ST,
                axis=tab[("axis", "subtalar_r")])
    b.set_gravity((0.0, -9.80665, 0.0))
    model = b.build().compile()
    rec = model.record("knee_angle_r")
    if not np.allclose(rec.joint.frame1.rotation, np.eye(3)):
        raise ModelError("internal: the knee joint frame must have the femoral axes")
    return LimbModel(
        variant=variant, linkage_model=model, knee=knee, body_mass_kg=mass,
        hip_center_P_m=_freeze(H), knee_center_F_m=_freeze(K), ankle_center_T_m=_freeze(A),
        muscle_keys=tuple(muscles.keys), muscle_names=tuple(muscles.names),
        origin_segment=tuple(muscles.origin_segment), insertion_segment=tuple(muscles.insertion_segment),
        p_origin_m=_freeze(po), p_insertion_m=_freeze(pi), pcsa_m2=_freeze(areas),
        ligament_keys=tuple(ligs.keys), lig_femur_m=_freeze(lf), lig_tibia_m=_freeze(lt),
        lig_stiffness_N=_freeze(ligs.stiffness_N), lig_slack_m=_freeze(slack),
        scale_factors_m={k: subject.value(k) for k in subject.keys}, surfaces=load_joint_surfaces())


# --------------------------------------------------------------------------------------------
# configurations and poses
# --------------------------------------------------------------------------------------------
def joint_configuration(model: LimbModel, coords: Mapping[str, float]) -> FloatArray:
    """Linkage configuration q for OpenSim coordinate values (SI; missing ones are 0).

    Parameters
    ----------
    model : LimbModel
    coords : mapping of str to float [rad | m]

    Returns
    -------
    ndarray, shape (model.linkage_model.nq,)

    Raises
    ------
    ModelError
        Unknown coordinate name; knee flexion outside the tabulated range.
    """
    unknown = sorted(set(coords) - set(COORDINATES))
    if unknown:
        raise ModelError(f"unknown coordinates {unknown}; known: {list(COORDINATES)}")
    vals: dict[str, object] = {c: float(coords.get(c, 0.0)) for c in COORDINATES if c != "knee_angle_r"}
    ka = float(coords.get("knee_angle_r", 0.0))
    if model.variant == "hinge":
        model.knee._check(-ka)
        vals["knee_angle_r"] = ka
    else:
        t = model.knee.translation(-ka)
        vals["knee_angle_r"] = np.array([t[0], t[1], ka])
    return model.linkage_model.configuration_from_joints(vals)


@dataclass(frozen=True)
class LimbPose:
    """World poses of the segments and of the model's points at one configuration.

    Attributes
    ----------
    R : mapping of body name to ndarray (3, 3); o : mapping of body name to ndarray (3,) [m]
    theta_rad : float
        Knee flexion.
    hip_center_m, knee_point_m : ndarray, shape (3,)
        Hip centre and the knee moment point (hinge: the knee centre K; moving contact: the
        tibio-femoral contact point) [m], world.
    contact_normal : ndarray, shape (3,)
        Unit knee contact normal, world, pointing from the femur into the tibia.
    origins_m, insertions_m : ndarray, shape (n, 3)
        Muscle attachments in world coordinates [m].
    lig_femur_m, lig_tibia_m : ndarray, shape (13, 3)
    """

    R: Mapping[str, FloatArray]
    o: Mapping[str, FloatArray]
    theta_rad: float
    hip_center_m: FloatArray
    knee_point_m: FloatArray
    contact_normal: FloatArray
    origins_m: FloatArray
    insertions_m: FloatArray
    lig_femur_m: FloatArray
    lig_tibia_m: FloatArray


def limb_pose(model: LimbModel, q: ArrayLike) -> LimbPose:
    """Segment poses and attachment points at configuration ``q`` (eqs 12-17 of seed 004,
    evaluated through the linkage's forward kinematics).

    Parameters
    ----------
    model : LimbModel
    q : array_like, shape (nq,)

    Returns
    -------
    LimbPose

    Raises
    ------
    ModelError
        Bad configuration.
    """
    lm = model.linkage_model
    qq = lm.check_configuration(q)
    poses = body_poses(lm, qq)
    R = {k: v[0] for k, v in poses.items()}
    o = {k: v[1] for k, v in poses.items()}
    ka = float(linkage.joint_values(lm, qq)["knee_angle_r"][-1])
    theta = -ka
    pat_F = model.knee_center_F_m + patella_position(theta)

    def world(seg: str, p: FloatArray) -> FloatArray:
        if seg == "patella":
            return R["femur"] @ pat_F + o["femur"]
        return R[seg] @ p + o[seg]

    n = model.n_muscles
    orig = np.array([world(model.origin_segment[i], model.p_origin_m[i]) for i in range(n)])
    ins = np.array([world(model.insertion_segment[i], model.p_insertion_m[i]) for i in range(n)])
    hip_c = R["femur"] @ np.zeros(3) + o["femur"]
    if model.variant == "hinge":
        kp = R["femur"] @ model.knee_center_F_m + o["femur"]
    else:
        kp = R["tibia"] @ model.knee.tibial_contact(theta) + o["tibia"]
    nrm = R["tibia"] @ model.knee.contact_normal(theta, model.surfaces)
    lf = model.lig_femur_m @ R["femur"].T + o["femur"]
    lt = model.lig_tibia_m @ R["tibia"].T + o["tibia"]
    return LimbPose(R, o, theta, hip_c, kp, nrm, orig, ins, lf, lt)


def muscle_lengths(model: LimbModel, q: ArrayLike) -> FloatArray:
    """Straight-line lengths origin to insertion [m], shape (n,) (via the patella point for the
    quadriceps, which insert on it)."""
    p = limb_pose(model, q)
    return np.asarray(np.linalg.norm(p.origins_m - p.insertions_m, axis=1), dtype=float)


def ligament_forces(model: LimbModel, pose: LimbPose) -> tuple[FloatArray, FloatArray]:
    """Ligament lengths [m] and tension-only forces [N] (seed 004 eq 31), shapes (13,), (13,)."""
    L = np.linalg.norm(pose.lig_femur_m - pose.lig_tibia_m, axis=1)
    strain = (L - model.lig_slack_m) / model.lig_slack_m
    F = np.where(strain > 0.0, model.lig_stiffness_N * strain ** 2, 0.0)
    return L, F
