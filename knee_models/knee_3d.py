"""The 3D dynamic knee: seed 002 (V. Mosnegutu, restating Abdel-Rahman & Hefzy 1998) on Engin's
general two-body joint model (seed 000 section 3.2).

The femur is fixed; the tibia (the leg of seed 002: m = 4 kg, principal inertias 0.0672, 0.0672,
0.005334 kg m^2) has six degrees of freedom, reached through a chain of six one-variable joints
and five massless links: the Grood-Suntay joint coordinate system (flexion about the femoral
medio-lateral axis, ab/adduction about the floating axis, tibial rotation about the tibial long
axis, with a translation along each; ``coordinates="grood_suntay"``) or Engin's form (three
translations along the femoral axes, then Euler rotations; ``coordinates="euler"``). The chain adds
no constraint: the dynamics are those of a free rigid body, whatever the chain.

Contacts: the medial and lateral femoral condyles touch the tibial plateaus at two points, each a
unilateral higher pair of :mod:`linkage` (coincident points, colinear normals: seed 002 eqs
3.3-3.9, seed 000 eqs 3.9-3.17) that opens when its normal force would pull and closes when its gap
does (two-point / one-point switching). Seed 002's spheres and planes are the default surfaces; any
explicit surfaces y = f(x, z) on the femur and y' = g(x', z') on the tibia (Engin's general form,
:class:`linkage.PolynomialSurface`) go into the same model through :class:`Knee3DGeometry`.

Ligaments: seed 004's 13 bundles (Schutte, after Crowninshield) or the 55 tibio-femoral strands of
the Lenhart 2015 OpenSim-JAM knee, both with the two-piece law of seed 002 eq 4.1 (transition
strain eps1 = 0.03, linear branch continuous; :class:`linkage.ParabolicLinearLaw`).

Frames (derivation and numbers in ``knee_models/docs/knee_3d.md``): the femoral frame F is seed
004's femoral ligament frame (X anterior, Y medio-lateral with the medial side at Y < 0, Z
proximal; with these axes a right-handed frame describes a **left** knee); the tibial frame T is
seed 002's (origin at the leg's centre of mass, principal axes), parallel to F at full extension.
Seed 002's surfaces are placed in F by making their mean full-extension contact coincide with seed
004's (:func:`seed002_geometry`); the Lenhart strands by a least-squares fit of their attachment
centroids to seed 004's (:func:`lenhart_alignment`).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.clitools import to_jsonable
from linkage.results import StatusMixin
from linkage.spatial import Pose, rot_x, rot_y, rot_z

FloatArray = NDArray[np.float64]

DATA_DIR = Path(__file__).resolve().parent / "data"
SURFACES_CSV = DATA_DIR / "anatomical_knee_surfaces.csv"
SCHUTTE_CSV = DATA_DIR / "schutte_ligaments_3d.csv"
LENHART_CSV = DATA_DIR / "lenhart2015_tibiofemoral_ligaments.csv"

MM = 1e-3
#: Leg of seed 002 section 5: mass [kg] and principal moments of inertia about the centre of mass
#: (x', y' transverse, z' along the tibia) [kg m^2], "a right cylinder".
LEG_MASS_KG = 4.0
LEG_INERTIA_KG_M2 = (0.0672, 0.0672, 0.005334)
#: Linear-range threshold of the two-piece ligament law, seed 002 eq 4.1.
TRANSITION_STRAIN = 0.03
STANDARD_GRAVITY = 9.81
#: Seed 004 (knee_parameters.md 1.3): tibial ligament-frame origin in the femoral frame at full
#: extension [mm] (least-squares fit of the 13 Table 5 slack lengths, 0.003 mm rms).
SCHUTTE_TIBIAL_OFFSET_MM = (-29.9, 0.0, -177.9)
#: Seed 004 2D femoral profile (femoral frame, y distal, metres; knee_parameters.md 1.1) and the
#: full-extension contact abscissa x_c [m] that puts the tibial centre of mass at the fitted offset.
SCHUTTE_FEMORAL_PROFILE = (0.02778, -0.17135, -4.7673, -187.1483, -5944.2399)
SCHUTTE_FULL_EXTENSION_CONTACT_X_M = -0.0220
#: Seed 004 2D tibial profile v = g(u) (tibial frame, metres).
SCHUTTE_TIBIAL_PROFILE = (0.14765, -0.03156, 0.74282)
#: Direction of the sphere cap poles in the femur (unit, F): posterior-distal at 45 degrees, so that
#: the contact stays well inside the explicit cap from hyperextension to beyond 90 degrees of flexion.
CAP_POLE_F = (-math.sqrt(0.5), 0.0, -math.sqrt(0.5))
SIDES = ("left", "right")
COORDINATES = ("grood_suntay", "euler")
CONDYLES = ("medial", "lateral")
LIGAMENT_SETS = ("schutte", "lenhart2015")
#: The six joints of the Grood-Suntay chain, femur to tibia (see :func:`build_knee_3d`).
GS_JOINTS = ("flexion", "lateral_shift", "adduction", "anterior_shift", "external_rotation", "proximal_shift")
#: Engin's form: three translations along the femoral axes, then three Euler rotations.
EULER_JOINTS = ("x0", "y0", "z0", "phi", "theta", "psi")


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _side_sign(side: str) -> int:
    if side not in SIDES:
        raise lk.ModelError(f"unknown knee side {side!r}; known: {list(SIDES)}")
    return 1 if side == "left" else -1


# ====================================================================== Grood-Suntay coordinates
@dataclass(frozen=True, slots=True)
class JcsCoordinates:
    """Grood-Suntay joint coordinates of the tibia relative to the femur (Grood & Suntay 1983; seed
    002 section 2): ``flexion`` about the femoral medio-lateral axis e1, ``adduction`` (varus,
    positive) about the floating axis e2, ``external_rotation`` about the tibial long axis e3 [rad];
    ``lateral`` along e1 toward the lateral side, ``anterior`` along the floating axis toward anterior,
    ``proximal`` along e3 [m]: the tibial origin relative to the femoral origin in that
    (non-orthogonal) basis."""

    flexion: float
    adduction: float
    external_rotation: float
    lateral: float
    anterior: float
    proximal: float

    def as_array(self) -> FloatArray:
        return np.array([self.flexion, self.adduction, self.external_rotation, self.lateral, self.anterior,
                         self.proximal])


def jcs_rotation(flexion: float, adduction: float, external_rotation: float, side: str = "left") -> FloatArray:
    """Rotation R_FT (tibial axes in femoral axes), shape (3, 3), of the Grood-Suntay angles [rad].

    Frames of both bones: x anterior, y toward the body's left, z proximal (right-handed). Flexion
    turns the tibia about e1 = y (the distal tibia goes posterior), adduction about the floating
    axis (the distal tibia goes medial), external rotation about the tibial z (the toes go lateral):
    R_FT = Ry(flexion) Rx(-s adduction) Rz(s external_rotation), s = +1 left knee, -1 right knee.
    Re-derived from the definition; seed 002 eq 2.3 in its own axes is :func:`seed002_rotation_matrix`.

    Raises
    ------
    linkage.ModelError
        Unknown side.
    """
    s = _side_sign(side)
    return rot_y(flexion) @ rot_x(-s * adduction) @ rot_z(s * external_rotation)


def _floating_axis(R_FT: FloatArray) -> FloatArray:
    """Unit floating axis pointing anteriorly: e3 x e1 direction, = Ry(flexion) x."""
    e1 = np.array([0.0, 1.0, 0.0])
    e3 = R_FT[:, 2]
    a = np.cross(e1, e3)
    n = float(np.linalg.norm(a))
    if n < 1e-9:
        raise lk.SingularConfigurationError("Grood-Suntay coordinates: the tibial axis is parallel to the "
                                            "flexion axis (adduction of 90 degrees)")
    return np.asarray(a / n, dtype=float)


def jcs_from_pose(R_FT: FloatArray, p_FT: FloatArray, side: str = "left") -> JcsCoordinates:
    """Grood-Suntay coordinates of the tibial pose (R_FT (3, 3); p_FT (3,) [m] the tibial origin in
    the femoral frame; axes as in :func:`jcs_rotation`).

    Raises
    ------
    linkage.ModelError
        Unknown side or a matrix that is not a rotation.
    linkage.SingularConfigurationError
        At 90 degrees of ab/adduction (the floating axis is undefined).
    """
    s = _side_sign(side)
    R = np.asarray(R_FT, dtype=float)
    p = np.asarray(p_FT, dtype=float)
    if R.shape != (3, 3) or np.linalg.norm(R.T @ R - np.eye(3)) > 1e-8 or np.linalg.det(R) < 0:
        raise lk.ModelError("jcs_from_pose: R_FT must be a proper rotation matrix")
    # R = Ry(a) Rx(b) Rz(c): R[1, 2] = -sin b, R[0, 2] / R[2, 2] = tan a, R[1, 0] / R[1, 1] = tan c
    b = math.asin(max(-1.0, min(1.0, -float(R[1, 2]))))
    a = math.atan2(float(R[0, 2]), float(R[2, 2]))
    c = math.atan2(float(R[1, 0]), float(R[1, 1]))
    basis = np.column_stack([[0.0, s, 0.0], _floating_axis(R), R[:, 2]])
    lat, ant, prox = np.linalg.solve(basis, p)
    return JcsCoordinates(a, -s * b, s * c, float(lat), float(ant), float(prox))


def pose_from_jcs(c: JcsCoordinates, side: str = "left") -> tuple[FloatArray, FloatArray]:
    """(R_FT (3, 3), p_FT (3,) [m]) of Grood-Suntay coordinates (the inverse of :func:`jcs_from_pose`)."""
    s = _side_sign(side)
    R = jcs_rotation(c.flexion, c.adduction, c.external_rotation, side)
    p = c.lateral * np.array([0.0, s, 0.0]) + c.anterior * _floating_axis(R) + c.proximal * R[:, 2]
    return R, p


def seed002_rotation_matrix(alpha: float, beta: float, gamma: float) -> FloatArray:
    """Seed 002 eq 2.3 re-derived: [R] (tibial components in femoral axes) in seed 002's own axes
    (x: the femoral flexion axis, pointing laterally for a right knee; z: proximal; y = z x x) from
    its rotation vector theta = -alpha i - beta e2 - gamma k' (eq 2.1): Rx(-alpha) Ry(pi/2 - beta)
    Rz(-gamma), alpha flexion, beta = pi/2 + abduction (right knee), gamma external rotation [rad].
    Equal to the printed matrix except its entry (1, 2), printed sin(beta) cos(gamma): it is
    sin(beta) sin(gamma) (knee_parameters.md section 2)."""
    return rot_x(-alpha) @ rot_y(0.5 * math.pi - beta) @ rot_z(-gamma)


# ====================================================================== surfaces and frame alignment
@dataclass(frozen=True, slots=True)
class ContactSurface:
    """One articular surface: an explicit surface of :mod:`linkage.surfaces` (y = f(x, z) in its
    frame) on the femur or the tibia, the pose of its frame in the bone (``frame``), and its contact
    parameters [m] at full extension."""

    surface: Any
    frame: Pose
    params: tuple[float, float]


@dataclass(frozen=True, slots=True)
class SurfaceAlignment:
    """How seed 002's surfaces were placed in the femoral frame F (module docstring; all [m]).

    ``femoral_origin_002_F``: seed 002's femoral origin in F; ``tibial_origin_F``: the tibial frame
    origin (leg centre of mass) in F at full extension; ``contacts_F``: the two full-extension
    contacts; ``contact_mismatch``: distance of their mean from seed 004's contact (0 by
    construction); ``profile_rms``: rms distance of seed 004's sagittal femoral profile (x from -45
    to -10 mm) from the aligned spheres' sagittal sections; ``best_fit_centre_offset``: distance
    between the mean sphere centre and the centre of the best circle of the same radius through the
    profile; ``plateau_height_mismatch``: seed 004's tibial plateau at its contact minus the mean
    contact height."""

    femoral_origin_002_F: FloatArray
    tibial_origin_F: FloatArray
    tibial_origin_002: FloatArray
    contacts_F: Mapping[str, FloatArray]
    contact_mismatch: float
    profile_rms: float
    best_fit_centre_offset: float
    plateau_height_mismatch: float


@dataclass(frozen=True, slots=True)
class Knee3DGeometry:
    """Articular geometry of the 3D knee: ``condyles`` (femur) and ``plateaus`` (tibia), keyed by
    'medial' / 'lateral'; ``tibial_origin_F`` [m]: the tibial frame origin in F at full extension
    (tibial axes parallel to F there); ``jcs_centre_F`` [m]: the point where the joint-coordinate
    axes meet at full extension (all chain variables zero there); ``alignment``: the derivation
    numbers when the geometry is seed 002's (None for a user's geometry)."""

    condyles: Mapping[str, ContactSurface]
    plateaus: Mapping[str, ContactSurface]
    tibial_origin_F: FloatArray
    jcs_centre_F: FloatArray
    alignment: SurfaceAlignment | None = None
    name: str = "seed002_spheres_planes"


SURFACE_READINGS = ("valley", "ridge")


def _seed002_surface_data(reading: str = "valley") -> tuple[dict[str, tuple[float, FloatArray]], dict[str, tuple[float, float]]]:
    """Sphere (radius, centre) and plane (m, c) of each compartment [mm], in axes parallel to F
    (X anterior, Y lateral, Z proximal), for a ``reading`` of the lost sign (see :func:`seed002_geometry`)."""
    if reading not in SURFACE_READINGS:
        raise lk.ModelError(f"unknown reading {reading!r} of seed 002's surfaces; known: {list(SURFACE_READINGS)}")
    rows = {r["surface"]: r for r in _rows(SURFACES_CSV)}
    try:
        printed = {s: (float(rows[f"{s}_condyle"]["r_mm"]), float(rows[f"{s}_condyle"]["h_mm"]),
                       float(rows[f"{s}_condyle"]["k_mm"]), float(rows[f"{s}_condyle"]["l_mm"])) for s in CONDYLES}
        slopes = {s: (float(rows[f"{s}_plateau"]["m_slope"]), float(rows[f"{s}_plateau"]["c_mm"])) for s in CONDYLES}
    except KeyError as e:
        raise lk.DataError(f"{SURFACES_CSV.name}: missing row or column {e}") from e
    if reading == "valley":
        # seed 002 frame: a right knee, y medial; the lateral k lost its sign (-16); mirrored into F (Y = -y)
        k_F = {"medial": -printed["medial"][2], "lateral": printed["lateral"][2]}
        m_F = {s: -slopes[s][0] for s in CONDYLES}
    else:
        # seed 002 frame parallel to F, y lateral; the medial k lost its sign (-18)
        k_F = {"medial": -printed["medial"][2], "lateral": printed["lateral"][2]}
        m_F = {s: slopes[s][0] for s in CONDYLES}
    spheres = {s: (printed[s][0], np.array([printed[s][1], k_F[s], printed[s][3]])) for s in CONDYLES}
    planes = {s: (m_F[s], slopes[s][1]) for s in CONDYLES}
    return spheres, planes


def _plane_normal(m: float) -> FloatArray:
    """Unit upward normal of the plane z' = m y' + c (tibial axes)."""
    return np.array([0.0, -m, 1.0]) / math.hypot(1.0, m)


def _schutte_profile_z_mm(x_mm: FloatArray) -> FloatArray:
    """Seed 004's femoral sagittal profile as Z [mm] (proximal) at X [mm] in F."""
    return -np.polyval(SCHUTTE_FEMORAL_PROFILE[::-1], np.asarray(x_mm) * MM) / MM


def seed002_geometry(reading: str = "ridge") -> Knee3DGeometry:
    """Seed 002's spheres (eq 3.1) and planes (eq 3.2) placed in the femoral frame F.

    Reading of the data (``data/anatomical_knee_surfaces.csv``): sphere z = l - sqrt(r^2 - (x-h)^2 -
    (y-k)^2), plane z' = m y' + c, lengths in mm, y medio-lateral (the two h, 23.75 and 23.0 mm,
    differ by 0.75 mm, so x cannot be the medio-lateral axis; seed 002's naming of x as the flexion
    axis does not fit its own surface data). Both k are printed positive, so one sign is lost:

    * ``"ridge"`` (default, and the reading of :mod:`knee_models.imp_anatomical`): y lateral, the
      medial k is -18 mm; the plateaus rise toward the midline by 19-20 degrees and meet there, the
      two full-extension contacts lie 20.5 mm apart on the flanks of the intercondylar eminence,
      the tibial origin 0.3 mm off the midline. The normals of the two plateaus meet below them,
      so a compressive joint load steadies the knee in varus-valgus, as in real knees.
    * ``"valley"``: seed 002's frame is a right knee with y medial (its eq 2.3 is written for a
      right knee) and the lateral k is -16 mm. Mirrored into F, each plateau slopes down toward the
      midline, the contacts lie in the compartments, 47.5 mm apart (contact centres of real knees
      are 40-50 mm apart), the tibial origin 2.5 mm off the midline. The normals meet 66 mm above
      the plateaus: a compressive load pushed through the condyles then tips the tibia into varus
      or valgus (an inverted pendulum), which real knees do not do.

    Placement: axes as above, translated so that the mean of the two full-extension contacts is
    seed 004's full-extension contact (x_c = -22.0 mm on its femoral profile, in the knee's
    mid-plane Y = 0), which keeps seed 004's Table 5 strains at full extension with the tibia in
    contact; x enters only through the 0.75 mm offset between the two centres (the planes do not
    depend on x'). The tibial origin is placed on seed 004's tibial long axis (X = -29.9 mm at full
    extension), since the planes do not fix it antero-posteriorly."""
    spheres, planes = _seed002_surface_data(reading)
    # full extension, [R] = I: tangency (C_z - z0 - m (C_y - y0) - c) / sqrt(1 + m^2) = r -> y0, z0
    A = np.array([[planes[s][0], -1.0] for s in CONDYLES])
    b = np.array([spheres[s][0] * math.hypot(1.0, planes[s][0]) - spheres[s][1][2] + planes[s][0] * spheres[s][1][1]
                  + planes[s][1] for s in CONDYLES])
    y0, z0 = (float(v) for v in np.linalg.solve(A, b))
    contacts_002 = {s: spheres[s][1] - spheres[s][0] * _plane_normal(planes[s][0]) for s in CONDYLES}
    mean_002 = 0.5 * (contacts_002["medial"] + contacts_002["lateral"])
    x_c = SCHUTTE_FULL_EXTENSION_CONTACT_X_M / MM
    contact_004 = np.array([x_c, 0.0, float(_schutte_profile_z_mm(np.array([x_c]))[0])])
    d_F = contact_004 - mean_002                      # seed 002 femoral origin in F [mm]
    tib_002 = np.array([0.0, y0, z0])                 # tibial origin in seed 002's femoral frame (x free)
    tib_F = d_F + tib_002
    tib_F[0] = SCHUTTE_TIBIAL_OFFSET_MM[0]
    tib_002[0] = tib_F[0] - d_F[0]
    contacts_F = {s: contacts_002[s] + d_F for s in CONDYLES}
    # checks: seed 004's profile against the aligned sphere sections, best-fit circle, plateau height
    xs = np.linspace(-45.0, -10.0, 71)
    prof = np.column_stack([xs, _schutte_profile_z_mm(xs)])
    dev = np.concatenate([np.linalg.norm(prof - (spheres[s][1] + d_F)[[0, 2]], axis=1) - spheres[s][0] for s in CONDYLES])
    r_mean = 0.5 * (spheres["medial"][0] + spheres["lateral"][0])
    centre_mean = 0.5 * ((spheres["medial"][1] + d_F) + (spheres["lateral"][1] + d_F))[[0, 2]]
    from scipy.optimize import least_squares

    def radial_misfit(centre: FloatArray) -> FloatArray:
        return np.asarray(np.linalg.norm(prof - centre, axis=1) - r_mean, dtype=float)

    fit = least_squares(radial_misfit, x0=centre_mean)
    u_c = x_c - SCHUTTE_TIBIAL_OFFSET_MM[0]
    v_c = float(np.polyval(SCHUTTE_TIBIAL_PROFILE[::-1], u_c * MM) / MM)
    plateau_mismatch = (SCHUTTE_TIBIAL_OFFSET_MM[2] + v_c) - float(0.5 * (contacts_F["medial"][2] + contacts_F["lateral"][2]))
    condyles: dict[str, ContactSurface] = {}
    plateaus: dict[str, ContactSurface] = {}
    pole = np.asarray(CAP_POLE_F)
    y_cap = -pole                                           # SphereSurface cap -1: the pole is at -y
    x_cap = np.array([0.0, 1.0, 0.0])
    R_cap = np.column_stack([x_cap, y_cap, np.cross(x_cap, y_cap)])
    for s in CONDYLES:
        r, C = spheres[s]
        m, _ = planes[s]
        centre_F = (C + d_F) * MM
        n = _plane_normal(m)
        d_cap = R_cap.T @ (-n)                              # contact direction from the centre, cap axes
        condyles[s] = ContactSurface(lk.SphereSurface(r * MM, cap=-1), Pose(R_cap, centre_F),
                                     (float(r * MM * d_cap[0]), float(r * MM * d_cap[2])))
        x_pl = np.array([1.0, 0.0, 0.0])
        R_pl = np.column_stack([x_pl, n, np.cross(x_pl, n)])
        plateaus[s] = ContactSurface(lk.PlaneSurface(), Pose(R_pl, (contacts_F[s] - tib_F) * MM), (0.0, 0.0))
    jcs_centre = 0.5 * (condyles["medial"].frame.translation + condyles["lateral"].frame.translation)
    alignment = SurfaceAlignment(d_F * MM, tib_F * MM, tib_002 * MM, {s: v * MM for s, v in contacts_F.items()},
                                 float(np.linalg.norm(0.5 * (contacts_F["medial"] + contacts_F["lateral"]) - contact_004)) * MM,
                                 float(np.sqrt(np.mean(dev ** 2))) * MM,
                                 float(np.linalg.norm(fit.x - centre_mean)) * MM, plateau_mismatch * MM)
    return Knee3DGeometry(condyles, plateaus, tib_F * MM, np.asarray(jcs_centre, dtype=float), alignment,
                          f"seed002_spheres_planes_{reading}")


# ====================================================================== ligament sets
@dataclass(frozen=True, slots=True)
class LigamentBundle:
    """One ligament bundle (or strand): attachments ``femur_F`` [m] in F and ``tibia_T`` [m] in the
    tibial frame, two-piece law with ``stiffness_N`` [N per unit strain] and ``slack_length_m``
    [m]; ``ligament`` groups bundles for reporting (ACL, PCL, sMCL, dMCL, POL, LCL, PFL, pCAP);
    ``reference_strain``: the source's strain at its reference pose (full extension) [-]."""

    name: str
    ligament: str
    femur_F: FloatArray
    tibia_T: FloatArray
    stiffness_N: float
    slack_length_m: float
    reference_strain: float

    def law(self) -> lk.ParabolicLinearLaw:
        return lk.ParabolicLinearLaw(self.stiffness_N, self.slack_length_m, TRANSITION_STRAIN)


@dataclass(frozen=True, slots=True)
class LenhartAlignment:
    """Rigid placement of the Lenhart 2015 strands in F: p_F = M p_L + t with M the axis map
    (x anterior -> X, y superior -> Z, z lateral -> Y: the right knee mirrored into this left knee's
    frame) and t [m] the least-squares translation of the strands' attachment centroids of ACL, PCL,
    superficial and deep MCL and LCL (femoral and tibial ends, Lenhart's zero pose) onto seed 004's
    at full extension; ``residuals`` [m] per landmark and their ``rms``; ``scale``: the size ratio
    of the two landmark clouds (a similarity fit; 1 = same size)."""

    axis_map: FloatArray
    translation: FloatArray
    residuals: Mapping[str, float]
    rms: float
    scale: float


_LENHART_GROUPS = {"ACLam": "ACL", "ACLpl": "ACL", "PCLal": "PCL", "PCLpm": "PCL", "MCLs": "sMCL", "MCLd": "dMCL",
                   "MCLp": "POL", "LCL": "LCL", "PFL": "PFL", "pCAP": "pCAP"}
_LANDMARK_GROUPS = ("ACL", "PCL", "sMCL", "dMCL", "LCL")


def _lenhart_rows() -> list[dict[str, str]]:
    return _rows(LENHART_CSV)


def _schutte_rows() -> list[dict[str, str]]:
    return _rows(SCHUTTE_CSV)


def lenhart_alignment() -> LenhartAlignment:
    """Fit the Lenhart strands into F (see :class:`LenhartAlignment`)."""
    M = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    off = np.asarray(SCHUTTE_TIBIAL_OFFSET_MM) * MM
    src: list[FloatArray] = []
    dst: list[FloatArray] = []
    names: list[str] = []
    lrows, srows = _lenhart_rows(), _schutte_rows()
    for group in _LANDMARK_GROUPS:
        lg = [r for r in lrows if _LENHART_GROUPS[r["bundle"].rstrip("0123456789")] == group]
        sg = [r for r in srows if r["ligament"] == group]
        for end, (lk_, sk) in (("femur", ("1", "fem")), ("tibia", ("2", "tib"))):
            pl = np.mean([[float(r[f"{c}{lk_}_m"]) for c in "xyz"] for r in lg], axis=0)
            ps = np.mean([[float(r[f"{sk}_{a}_mm"]) * MM for a in "XYZ"] for r in sg], axis=0)
            if end == "tibia":
                ps = ps + off
            src.append(M @ pl)
            dst.append(ps)
            names.append(f"{group}:{end}")
    S, D = np.array(src), np.array(dst)
    t = np.mean(D - S, axis=0)
    res = D - (S + t)
    scale = float(np.sqrt(np.sum((D - D.mean(0)) ** 2) / np.sum((S - S.mean(0)) ** 2)))
    return LenhartAlignment(M, t, {n: float(np.linalg.norm(r)) for n, r in zip(names, res)},
                            float(np.sqrt(np.mean(np.sum(res ** 2, axis=1)))), scale)


def ligament_bundles(name: str = "schutte", geometry: Knee3DGeometry | None = None) -> tuple[LigamentBundle, ...]:
    """The bundles of ligament set ``name`` in the model frames of ``geometry`` (default seed 002's).

    'schutte': seed 004 Tables 4-5, 13 bundles, k = 90 A [N/strain] (the Crowninshield law
    750 A e^2 in the two-piece form, knee_parameters.md 1.2), slack lengths of Table 5.
    'lenhart2015': the 55 tibio-femoral Blankevoort strands of the Lenhart 2015 knee (k and slack
    length per strand as in its .osim file; straight lines, no wrapping).

    Raises
    ------
    linkage.ModelError
        Unknown set name.
    """
    g = seed002_geometry() if geometry is None else geometry
    O_T = np.asarray(g.tibial_origin_F, dtype=float)
    out: list[LigamentBundle] = []
    if name == "schutte":
        off = np.asarray(SCHUTTE_TIBIAL_OFFSET_MM) * MM
        for r in _schutte_rows():
            pf = np.array([float(r[f"fem_{a}_mm"]) for a in "XYZ"]) * MM
            pt = np.array([float(r[f"tib_{a}_mm"]) for a in "XYZ"]) * MM + off - O_T
            out.append(LigamentBundle(r["bundle"], r["ligament"], pf, pt, 90.0 * float(r["area_mm2"]),
                                      float(r["l0_mm"]) * MM, float(r["strain_at_full_ext"])))
        return tuple(out)
    if name == "lenhart2015":
        al = lenhart_alignment()
        for r in _lenhart_rows():
            pf = al.axis_map @ np.array([float(r[f"{c}1_m"]) for c in "xyz"]) + al.translation
            pt = al.axis_map @ np.array([float(r[f"{c}2_m"]) for c in "xyz"]) + al.translation - O_T
            strain = float(r["straightline_strain_at_zero_pose"]) if r["straightline_strain_at_zero_pose"] else math.nan
            out.append(LigamentBundle(r["bundle"], _LENHART_GROUPS[r["bundle"].rstrip("0123456789")], pf, pt,
                                      float(r["linear_stiffness_N_per_strain"]), float(r["slack_length_m"]), strain))
        return tuple(out)
    raise lk.ModelError(f"unknown ligament set {name!r}; known: {list(LIGAMENT_SETS)}")


# ====================================================================== the model
@dataclass(frozen=True)
class Knee3DConfig:
    """Everything that defines a 3D knee model.

    ``ligaments``: the bundles (default: :func:`ligament_bundles` of ``ligament_set``);
    ``geometry``: articular surfaces (default :func:`seed002_geometry`); ``mass_kg``,
    ``inertia_kg_m2`` (principal, tibial axes, about the centre of mass at the tibial origin);
    ``gravity_F``: gravitational acceleration in F [m/s^2] (default: femur vertical, leg hanging,
    (0, 0, -9.81)); ``coordinates``: 'grood_suntay' or 'euler' (the joint chain; same dynamics);
    ``side``: the knee's side in its frames (the seed data describe a left knee)."""

    ligament_set: str = "schutte"
    ligaments: tuple[LigamentBundle, ...] | None = None
    geometry: Knee3DGeometry | None = None
    mass_kg: float = LEG_MASS_KG
    inertia_kg_m2: tuple[float, float, float] = LEG_INERTIA_KG_M2
    gravity_F: tuple[float, float, float] = (0.0, 0.0, -STANDARD_GRAVITY)
    coordinates: str = "grood_suntay"
    side: str = "left"

    def resolved(self) -> "Knee3DConfig":
        """A copy with the defaults (geometry, ligaments) filled in."""
        g = self.geometry if self.geometry is not None else seed002_geometry()
        ligs = self.ligaments if self.ligaments is not None else ligament_bundles(self.ligament_set, g)
        return replace(self, geometry=g, ligaments=ligs)


@dataclass(frozen=True)
class Knee3D:
    """A built 3D knee: its ``config`` (resolved), ``linkage`` description and compiled ``model``;
    ``q_full_extension``: the configuration at the geometry's full extension (contacts closed);
    ``joints``: the chain's joint names, femur to tibia; ``ligament_names``: group -> bundle names."""

    config: Knee3DConfig
    linkage: lk.Linkage
    model: lk.Model
    q_full_extension: FloatArray
    joints: tuple[str, ...]
    ligament_names: Mapping[str, tuple[str, ...]]

    @property
    def side(self) -> str:
        return self.config.side

    def tibia_pose(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(R_FT (3, 3), p_FT (3,) [m]) of the tibial frame in F (the femur is the ground)."""
        return lk.body_poses(self.model, q)["tibia"]

    def jcs(self, q: FloatArray) -> JcsCoordinates:
        """Grood-Suntay coordinates at q: angles of R_FT, translations of the tibial point that
        sits at the JCS centre at full extension, relative to that centre (zero at full extension)."""
        R, p = self.tibia_pose(q)
        g = self.config.geometry
        assert g is not None
        c = np.asarray(g.jcs_centre_F)
        return jcs_from_pose(R, R @ (c - np.asarray(g.tibial_origin_F)) + p - c, self.side)


def _add_chain(b: lk.LinkageBuilder, coordinates: str, centre: FloatArray, side: str) -> tuple[str, ...]:
    """The six one-variable joints from 'femur' to 'tibia' through five massless links, all axes
    through ``centre`` [m] at full extension (every variable zero there)."""
    s = _side_sign(side)
    links = ["femur", "jcs1", "jcs2", "jcs3", "jcs4", "jcs5", "tibia"]
    for n in links[1:-1]:
        b.add_body(n)
    X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    if coordinates == "grood_suntay":
        names = GS_JOINTS
        # flexion about +Y (e1), lateral along the lateral side, adduction about -s X (the floating
        # axis sense that makes varus positive), anterior along +X, external rotation about s Z, proximal +Z
        kinds = ("revolute", "prismatic", "revolute", "prismatic", "revolute", "prismatic")
        axes = (Y, (0.0, float(s), 0.0), (-float(s), 0.0, 0.0), X, (0.0, 0.0, float(s)), Z)
    elif coordinates == "euler":
        # Engin (seed 000 eq 3.5): translations of the moving system along the fixed axes, then
        # Euler rotations phi about the fixed axis, theta about the line of nodes, psi about the
        # moving axis; here the first Euler axis is the femoral medio-lateral axis and the last the
        # tibial long axis, so that Engin's theta is 90 degrees + this joint's variable and the
        # Euler chain is regular at full extension (Engin's theta = 0 would be its singularity).
        names = EULER_JOINTS
        kinds = ("prismatic", "prismatic", "prismatic", "revolute", "revolute", "revolute")
        axes = (X, Y, Z, Y, X, Z)
    else:
        raise lk.ModelError(f"unknown coordinates {coordinates!r}; known: {list(COORDINATES)}")
    for name, kind, ax, b1, b2 in zip(names, kinds, axes, links[:-1], links[1:]):
        b.add_joint(name, kind, b1, b2, origin=centre, axis=ax)
    return names


# ====================================================================== external pulses
PULSE_KINDS = ("anterior", "posterior", "varus", "valgus", "internal", "external")
PULSE_SHAPES = ("rectangular", "exp-sine")


def pulse_waveform(shape: str, amplitude: float, duration_s: float, start_s: float = 0.0
                   ) -> lk.RectangularPulse | lk.DecayingSinePulse:
    """'rectangular' or 'exp-sine' (the seeds' exponentially decaying sinusoid; its envelope is not
    printed: :class:`linkage.DecayingSinePulse`'s ASSUMED form, decay time = duration / 2)."""
    if shape == "rectangular":
        return lk.RectangularPulse(amplitude, duration_s, start_s)
    if shape == "exp-sine":
        return lk.DecayingSinePulse(amplitude, duration_s, start=start_s)
    raise lk.ModelError(f"unknown pulse shape {shape!r}; known: {list(PULSE_SHAPES)}")


def load_axis(kind: str, side: str = "left") -> tuple[bool, FloatArray]:
    """(is a force, unit direction in tibial axes) of an external load of ``kind``: 'anterior' /
    'posterior' force along the tibial antero-posterior axis, 'varus' / 'valgus' moment about it
    (varus = adduction: the distal tibia goes medial), 'internal' / 'external' torque about the
    tibial long axis.

    Raises
    ------
    linkage.ModelError
        Unknown kind or side.
    """
    s = float(_side_sign(side))
    axes = {"anterior": (True, (1.0, 0.0, 0.0)), "posterior": (True, (-1.0, 0.0, 0.0)),
            "varus": (False, (-s, 0.0, 0.0)), "valgus": (False, (s, 0.0, 0.0)),
            "external": (False, (0.0, 0.0, s)), "internal": (False, (0.0, 0.0, -s))}
    if kind not in axes:
        raise lk.ModelError(f"unknown load kind {kind!r}; known: {list(PULSE_KINDS)}")
    is_force, axis = axes[kind]
    return is_force, np.array(axis)


@dataclass(frozen=True, slots=True)
class Pulse:
    """An external pulse on the tibia: ``kind`` (see :func:`load_axis`), ``amplitude`` [N for
    forces, N m for moments], ``duration_s`` and ``start_s`` [s], ``shape`` ('rectangular' |
    'exp-sine'); forces act at ``point_T`` [m] in tibial axes (default the tibial centre of mass)
    along a direction fixed in the tibia; moments are pure couples about a tibial axis."""

    kind: str = "anterior"
    amplitude: float = 100.0
    duration_s: float = 0.05
    shape: str = "rectangular"
    point_T: tuple[float, float, float] | None = None
    start_s: float = 0.0

    def __post_init__(self) -> None:
        load_axis(self.kind)
        pulse_waveform(self.shape, 1.0, self.duration_s)
        if not (math.isfinite(self.amplitude) and self.amplitude > 0):
            raise lk.ModelError(f"pulse amplitude must be positive and finite, got {self.amplitude!r}")
        if not (math.isfinite(self.start_s) and self.start_s >= 0):
            raise lk.ModelError(f"pulse start must be non-negative, got {self.start_s!r} s")
        if self.point_T is not None and (len(self.point_T) != 3 or not all(math.isfinite(x) for x in self.point_T)):
            raise lk.ModelError(f"pulse point must be three finite numbers [m], got {self.point_T!r}")

    @property
    def is_force(self) -> bool:
        return load_axis(self.kind)[0]

    def element(self, point: str, side: str = "left") -> lk.TimeForce | lk.TimeTorque:
        """The time load (named 'pulse') at tibial point ``point`` (forces) or on the tibia."""
        is_force, axis = load_axis(self.kind, side)
        wave = pulse_waveform(self.shape, self.amplitude, self.duration_s, self.start_s)
        ax = (float(axis[0]), float(axis[1]), float(axis[2]))
        if is_force:
            return lk.TimeForce("pulse", point, wave, ax, frame="body")
        return lk.TimeTorque("pulse", "tibia", wave, ax, frame="body")

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "amplitude": self.amplitude, "unit": "N" if self.is_force else "N m",
                "duration_s": self.duration_s, "shape": self.shape, "start_s": self.start_s,
                "point_T_m": None if self.point_T is None else list(self.point_T)}


def build_knee_3d(config: Knee3DConfig | None = None, *, pulse: Pulse | None = None,
                  loads: Sequence[Any] = (), points: Mapping[str, Sequence[float]] | None = None) -> Knee3D:
    """Build the 3D knee of ``config`` (default: seed 002 surfaces, seed 004 ligaments, gravity with
    the femur vertical), with an external ``pulse`` and extra ``loads`` (linkage force elements,
    which may use the tibial ``points`` [m, tibial axes] given by name).

    Bodies 'femur' (ground) and 'tibia'; higher pairs 'medial' and 'lateral' (condyle on plateau);
    one :class:`linkage.Ligament` per bundle between points '<bundle>@F' and '<bundle>@T'; points
    'tibia_com' (the tibial origin), 'jcs_centre' and 'pulse_point' on the tibia.

    Raises
    ------
    linkage.ModelError
        Bad configuration (unknown set, coordinates or side, non-positive mass or inertia).
    """
    cfg = (config or Knee3DConfig()).resolved()
    g = cfg.geometry
    assert g is not None and cfg.ligaments is not None
    b = lk.LinkageBuilder(f"knee_3d_{cfg.ligament_set}")
    b.add_body("femur", ground=True)
    O_T = np.asarray(g.tibial_origin_F, dtype=float)
    b.add_body("tibia", mass=cfg.mass_kg, com=(0.0, 0.0, 0.0), inertia=cfg.inertia_kg_m2, pose=Pose(np.eye(3), O_T))
    b.set_gravity(cfg.gravity_F)
    joints = _add_chain(b, cfg.coordinates, np.asarray(g.jcs_centre_F, dtype=float), cfg.side)
    for s in CONDYLES:
        c, p = g.condyles[s], g.plateaus[s]
        b.add_higher_pair(s, "femur", c.surface, "tibia", p.surface, frame1=c.frame, frame2=p.frame,
                          params1=c.params, params2=p.params)
    groups: dict[str, list[str]] = {}
    for lig in cfg.ligaments:
        b.add_point(f"{lig.name}@F", "femur", lig.femur_F)
        b.add_point(f"{lig.name}@T", "tibia", lig.tibia_T)
        b.add_element(lk.Ligament(lig.name, f"{lig.name}@F", f"{lig.name}@T", lig.law()))
        groups.setdefault(lig.ligament, []).append(lig.name)
    b.add_point("tibia_com", "tibia", (0.0, 0.0, 0.0))
    b.add_point("jcs_centre", "tibia", np.asarray(g.jcs_centre_F) - O_T)
    b.add_point("pulse_point", "tibia", (0.0, 0.0, 0.0) if pulse is None or pulse.point_T is None else pulse.point_T)
    for name, p_T in (points or {}).items():
        b.add_point(name, "tibia", p_T)
    if pulse is not None:
        b.add_element(pulse.element("pulse_point", cfg.side))
    for e in loads:
        b.add_element(e)
    lkg = b.build()
    model = lk.compile_linkage(lkg)
    return Knee3D(cfg, lkg, model, model.design_q.copy(), joints, {k: tuple(v) for k, v in groups.items()})


# ====================================================================== statics
@dataclass(frozen=True)
class Knee3DStatic(StatusMixin):
    """A static equilibrium of the 3D knee. ``q`` (of the model with every contact, open ones at
    their closest points); ``status``, ``iterations``, ``residual`` (largest reduced generalised force
    [N | N m]) and ``stability`` from :func:`linkage.equilibrium`; ``body_residual`` [N | N m]:
    force / moment balance of the tibia with the contact and ligament forces reported here;
    ``jcs``; ``contact_force_N`` per condyle (0 when open), ``open``: the compartments that opened
    (their force would have pulled), ``gap_m`` per condyle (0 when closed); ``ligament_force_N``
    per ligament group; ``held_flexion_deg`` (None: flexion free)."""

    q: FloatArray
    status: lk.SolverStatus
    iterations: int
    residual: float
    body_residual: float
    stability: str
    jcs: JcsCoordinates
    contact_force_N: Mapping[str, float]
    open: tuple[str, ...]
    gap_m: Mapping[str, float]
    ligament_force_N: Mapping[str, float]
    held_flexion_deg: float | None
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (degrees, millimetres)."""
        c = self.jcs
        out: dict[str, Any] = to_jsonable({
            "status": self.status_value, "message": self.message, "iterations": self.iterations,
            "residual": self.residual, "body_residual": self.body_residual, "stability": self.stability,
            "held_flexion_deg": self.held_flexion_deg,
            "jcs": {"flexion_deg": math.degrees(c.flexion), "adduction_deg": math.degrees(c.adduction),
                    "external_rotation_deg": math.degrees(c.external_rotation), "lateral_mm": c.lateral / MM,
                    "anterior_mm": c.anterior / MM, "proximal_mm": c.proximal / MM},
            "contact_force_N": dict(self.contact_force_N), "open": list(self.open),
            "gap_mm": {k: v / MM for k, v in self.gap_m.items()}, "ligament_force_N": dict(self.ligament_force_N)})
        return out


def _flexion_joint(knee: Knee3D) -> str:
    return "flexion" if knee.config.coordinates == "grood_suntay" else "phi"


def moment_load(knee: Knee3D, kind: str, magnitude_Nm: float, name: str | None = None) -> lk.JointForce:
    """A static moment of ``kind`` ('varus', 'valgus', 'internal', 'external') [N m] as the
    generalised force on the chain's rotation about the floating axis (varus / valgus) or about the
    tibial axis (internal / external). The first is exactly a couple about the floating axis; with
    the flexion held the second is exactly a couple about the tibial axis (the couple's component
    on the flexion axis goes to the hold). Being constant on a coordinate, the load is conservative.

    Raises
    ------
    linkage.ModelError
        Unknown kind or a force kind ('anterior', 'posterior').
    """
    is_force, _ = load_axis(kind)
    if is_force:
        raise lk.ModelError(f"{kind!r} is a force, not a moment; use linkage.PointForce")
    s = float(_side_sign(knee.side))
    if knee.config.coordinates == "grood_suntay":
        joint, sign = ("adduction", 1.0) if kind in ("varus", "valgus") else ("external_rotation", 1.0)
    else:
        joint, sign = ("theta", -s) if kind in ("varus", "valgus") else ("psi", s)
    if kind in ("valgus", "internal"):
        sign = -sign
    return lk.JointForce(name or kind, joint, (sign * float(magnitude_Nm),))


def _variant(knee: Knee3D, *, gravity: bool = True, released: Sequence[str] = ()) -> lk.Model:
    """The knee with gravity on or off and the ``released`` contacts removed (the same variant
    compiles to an identical model, whose compiled functions are then shared)."""
    b = lk.LinkageBuilder.from_linkage(knee.linkage)
    if not gravity:
        b.set_gravity((0.0, 0.0, 0.0))
    for name in released:
        b.remove_higher_pair(name)
    return lk.compile_linkage(b.build())


def _carry(q: FloatArray, src: lk.Model, dst: lk.Model) -> FloatArray:
    """Configuration of ``dst`` with the tree coordinates of ``q`` (of ``src``, same chain) and the
    contact parameters of the pairs both models have."""
    out = dst.design_q.copy()
    n = src.tree.nq_pin
    out[:n] = q[:n]
    params = lk.contact_parameters(src, q)
    for rec in dst.pair_records:
        if rec.name in params:
            a, b2 = params[rec.name]
            out[rec.iq:rec.iq + rec.pair.n_params] = np.concatenate([a, b2])
    return out


def ligament_group_forces(knee: Knee3D, elements: Sequence[Any]) -> dict[str, float]:
    """Total tension [N] of each ligament group from element states (``evaluate_loads(...).elements``)."""
    force = {e.name: float(e.force) for e in elements if getattr(e, "kind", "") == "ligament"}
    return {grp: float(sum(force.get(n, 0.0) for n in names)) for grp, names in knee.ligament_names.items()}


def _failed_static(knee: Knee3D, q: FloatArray, flexion_deg: float | None, released: Sequence[str],
                   message: str) -> Knee3DStatic:
    nan = math.nan
    return Knee3DStatic(q, lk.SolverStatus.STOPPED, 0, math.inf, math.inf, "unknown",
                        JcsCoordinates(nan, nan, nan, nan, nan, nan), {n: nan for n in CONDYLES}, tuple(released),
                        {n: nan for n in CONDYLES}, {g: nan for g in knee.ligament_names},
                        None if flexion_deg is None else float(flexion_deg), message)


def static_equilibrium(knee: Knee3D, *, flexion_deg: float | None = None, loads: Sequence[Any] = (),
                       gravity: bool = True, q0: FloatArray | None = None, unilateral: bool = True,
                       options: lk.EquilibriumOptions | None = None) -> Knee3DStatic:
    """Static equilibrium of the knee under its ligaments, gravity (if ``gravity``) and constant
    ``loads`` (:class:`linkage.PointForce` at tibial points, :class:`linkage.BodyTorque`), with the
    flexion held at ``flexion_deg`` [deg] (None: free), from ``q0`` (default full extension).

    Unilateral contacts by an active set: a compartment whose normal force comes out tensile is
    opened (its pair removed) and the equilibrium solved again; an open one whose gap closes is
    closed again. Returns the equilibrium with its status (never raises on non-convergence).

    Raises
    ------
    linkage.ModelError
        Bad loads (unknown points or bodies).
    """
    base = knee.model
    q_start = knee.q_full_extension if q0 is None else base.check_configuration(q0, "q0")
    held = None if flexion_deg is None else {_flexion_joint(knee): math.radians(float(flexion_deg))}
    released: list[str] = []
    q_full = q_start
    result = None
    forces: dict[str, float] = {}
    message = ""
    for _ in range(2 * len(CONDYLES) + 1):
        model = _variant(knee, gravity=gravity, released=released)
        # the loads join the model's own elements per call: one compiled equilibrium then serves
        # every magnitude of them (a laxity curve), where a model with the loads built in would
        # compile anew for each
        elements = (*model.linkage.elements, *loads) if loads else None
        try:
            eq = lk.equilibrium(model, _carry(q_full, base, model), held, options, elements=elements)
        except lk.SurfaceDomainError as exc:
            return _failed_static(knee, q_full, flexion_deg, released, f"a contact left its surface: {exc}")
        result = (eq, model)
        if not eq.converged:
            message = f"equilibrium with {released or 'both contacts'} closed: {eq.message}"
            break
        q_full = _carry(eq.q, model, base)
        st = lk.static_forces(model, eq.q, list(held or {}), elements=elements)
        forces = {n: float(c.normal) for n, c in st.contacts.items()}
        tol = 1e-6 * max(1.0, max((abs(v) for v in forces.values()), default=1.0))
        tensile = [n for n, f in forces.items() if f < -tol] if unilateral else []
        gaps = lk.contact_gaps(base, q_full)
        closing = [n for n in released if gaps[n] < -1e-9]
        if tensile:
            released.append(min(tensile, key=lambda n: forces[n]))
        elif closing:
            released.remove(closing[0])
        else:
            message = "converged" if not released else f"open: {', '.join(released)}"
            break
    else:
        message = "the open / closed contact set did not settle"
    assert result is not None
    eq, model = result
    elements = (*model.linkage.elements, *loads) if loads else None
    final = lk.static_forces(model, eq.q, list(held or {}), elements=elements) if eq.converged else None
    gaps = lk.contact_gaps(base, q_full)
    status = eq.status if (eq.converged and not message.startswith("the open")) else (
        eq.status if not eq.converged else lk.SolverStatus.MAX_ITER)
    contact = {n: (forces.get(n, 0.0) if n not in released else 0.0) for n in CONDYLES}
    lig = ligament_group_forces(knee, lk.evaluate_loads(model, eq.q, elements=elements, wrenches=False).elements)
    return Knee3DStatic(q_full, status, eq.iterations, float(eq.residual),
                        float(final.body_residual) if final is not None else math.inf, eq.stability, knee.jcs(q_full), contact,
                        tuple(released), {n: (max(0.0, gaps[n]) if n in released else 0.0) for n in CONDYLES}, lig,
                        None if flexion_deg is None else float(flexion_deg), message)


# ====================================================================== dynamics
#: Newmark numerical damping as in the 2D knee (:data:`knee_models.engin_2d.NEWMARK_DAMPING`):
#: gamma = 1/2 + a, beta = (1 + a)^2 / 4, which damps the period-2 oscillation of the index-3
#: multipliers after a re-contact.
NEWMARK_DAMPING = 0.01
METHOD_RUNS = (("ede", "euler"), ("ede", "semi_implicit_euler"), ("ede", "rk4"), ("mde", "euler"),
               ("mde", "semi_implicit_euler"), ("mde", "rk4"), ("newmark", "-"))
JCS_SERIES = ("flexion_deg", "adduction_deg", "external_rotation_deg", "lateral_mm", "anterior_mm", "proximal_mm")


def simulation_options_3d(method: str = "mde", integrator: str = "rk4", *, restitution: float = 0.0,
                          newton_tol: float = 1e-4, output_every: int = 1) -> lk.SimulationOptions:
    """Options of every 3D run: both compartments unilateral (two-point / one-point switching),
    a re-contact with coefficient of ``restitution``, Newmark with seed 001's 0.01 % tolerance and
    :data:`NEWMARK_DAMPING`."""
    a = NEWMARK_DAMPING
    return lk.SimulationOptions(method=method, integrator=integrator, unilateral=CONDYLES, restitution=restitution,
                                newton_tol=newton_tol, newmark_gamma=0.5 + a, newmark_beta=0.25 * (1.0 + a) ** 2,
                                output_every=int(output_every))


@dataclass(frozen=True, slots=True)
class ContactInterval:
    """A compartment open (one-point contact elsewhere) from ``t_open_s`` to ``t_close_s`` [s]
    (None: still open at the end)."""

    t_open_s: float
    t_close_s: float | None


@dataclass(frozen=True)
class Knee3DResponse(StatusMixin):
    """Response of the 3D knee to a pulse. Series have shape (n,) unless stated.

    ``jcs``: the six Grood-Suntay coordinates (:data:`JCS_SERIES`: degrees and millimetres, zero at
    full extension); ``ligament_force_N``: group -> total tension; ``contact_force_N``: condyle ->
    normal force (compressive positive, 0 while open); ``contact_point_F_m``: condyle -> femoral
    contact point (n, 3) in F (the closest point while open); ``open_intervals``: condyle ->
    :class:`ContactInterval` s; ``kinetic_J``, ``potential_J`` (ligaments + gravity),
    ``external_work_J`` (work of the pulse since t = 0, trapezoidal in the recorded samples);
    peaks (NaN when the run did not converge to its end: the peak of part of a run is not its
    peak); solver diagnostics; ``simulation``: the run itself (for the page of
    :func:`knee_models.views.pulse_3d_page`)."""

    ligament_set: str
    coordinates: str
    pulse: Pulse | None
    method: str
    integrator: str
    dt_s: float
    t_s: FloatArray
    jcs: Mapping[str, FloatArray]
    ligament_force_N: Mapping[str, FloatArray]
    contact_force_N: Mapping[str, FloatArray]
    contact_point_F_m: Mapping[str, FloatArray]
    open_intervals: Mapping[str, tuple[ContactInterval, ...]]
    events: tuple[lk.ContactEvent, ...]
    kinetic_J: FloatArray
    potential_J: FloatArray
    external_work_J: FloatArray
    peak_ligament_force_N: Mapping[str, float]
    peak_contact_force_N: Mapping[str, float]
    max_closure_residual: float
    steps: int
    function_evaluations: int
    newton_iterations: int
    wall_time_s: float
    status: lk.SolverStatus
    message: str = ""
    q: FloatArray = field(default_factory=lambda: np.zeros((0, 0)), repr=False)
    backend: str = "python"
    build_time_s: float = 0.0
    backend_message: str = ""
    simulation: lk.SimulationResult | None = field(default=None, repr=False, compare=False)

    @property
    def energy_balance_J(self) -> FloatArray:
        """(kinetic + potential - external work) - its value at t = 0 [J]: zero for a run whose only
        non-conservative load is the pulse (re-contact impacts with restitution < 1 lose energy)."""
        e = self.kinetic_J + self.potential_J - self.external_work_J
        out: FloatArray = e - e[0]
        return out

    def contact_points(self) -> dict[str, dict[str, Any]]:
        """Per condyle: its open and closed intervals [s] and the femoral contact point over time
        [mm] (the ``contact_points`` key of ``arthrolab knee3d pulse --json``)."""
        t_end = float(self.t_s[-1]) if self.t_s.size else 0.0
        out: dict[str, dict[str, Any]] = {}
        for c in CONDYLES:
            opens = self.open_intervals[c]
            closed: list[dict[str, float | None]] = []
            t0: float | None = 0.0
            for o in opens:
                if t0 is not None and o.t_open_s > t0:
                    closed.append({"t_from_s": t0, "t_to_s": o.t_open_s})
                t0 = o.t_close_s
            if t0 is not None and t0 < t_end:
                closed.append({"t_from_s": t0, "t_to_s": t_end})
            out[c] = {"open_intervals": [{"t_open_s": o.t_open_s, "t_close_s": o.t_close_s} for o in opens],
                      "closed_intervals": closed,
                      "femoral_point_mm": (self.contact_point_F_m[c] / MM).tolist(),
                      "peak_force_N": self.peak_contact_force_N[c]}
        return out

    def as_dict(self) -> Any:
        """JSON-ready mapping (the keys of ``arthrolab knee3d pulse --json``)."""
        return to_jsonable({"ligament_set": self.ligament_set, "coordinates": self.coordinates,
                "pulse": None if self.pulse is None else self.pulse.as_dict(), "method": self.method,
                "integrator": self.integrator, "dt_s": self.dt_s, "t_s": self.t_s.tolist(),
                **{k: v.tolist() for k, v in self.jcs.items()},
                "ligament_force_N": {k: v.tolist() for k, v in self.ligament_force_N.items()},
                "contact_force_N": {k: v.tolist() for k, v in self.contact_force_N.items()},
                "peak_ligament_force_N": dict(self.peak_ligament_force_N),
                "peak_contact_force_N": dict(self.peak_contact_force_N),
                "contact_points": self.contact_points(),
                "events": [{"t_s": e.t, "pair": e.pair, "kind": e.kind} for e in self.events],
                "energy_balance_J": float(np.max(np.abs(self.energy_balance_J))) if self.t_s.size else 0.0,
                "max_closure_residual": self.max_closure_residual, "steps": self.steps,
                "function_evaluations": self.function_evaluations, "newton_iterations": self.newton_iterations,
                "wall_time_s": self.wall_time_s, "backend": self.backend, "build_time_s": self.build_time_s,
                "backend_message": self.backend_message, "status": self.status_value, "message": self.message})


def _open_intervals(events: Sequence[lk.ContactEvent]) -> dict[str, tuple[ContactInterval, ...]]:
    out: dict[str, list[ContactInterval]] = {c: [] for c in CONDYLES}
    t_open: dict[str, float | None] = {c: None for c in CONDYLES}
    for e in events:
        if e.kind == "release" and t_open[e.pair] is None:
            t_open[e.pair] = e.t
        elif e.kind == "engage" and t_open[e.pair] is not None:
            out[e.pair].append(ContactInterval(float(t_open[e.pair]), e.t))   # type: ignore[arg-type]
            t_open[e.pair] = None
    for c in CONDYLES:
        if t_open[c] is not None:
            out[c].append(ContactInterval(float(t_open[c]), None))   # type: ignore[arg-type]
    return {c: tuple(v) for c, v in out.items()}


def femoral_contact_points(knee: Knee3D, q: FloatArray) -> dict[str, FloatArray]:
    """Femoral contact point (3,) [m] in F of each condyle at q (from its contact parameters)."""
    g = knee.config.geometry
    assert g is not None
    params = lk.contact_parameters(knee.model, q)
    return {c: g.condyles[c].frame.act(g.condyles[c].surface.evaluate(params[c][0]).r) for c in CONDYLES}


def response_from_result(knee: Knee3D, res: lk.SimulationResult, *, pulse: Pulse | None = None, dt_s: float = 0.0,
                         t_end_s: float | None = None) -> Knee3DResponse:
    """Post-process a :class:`linkage.SimulationResult` of a built 3D knee.

    A run that reports success but stopped before ``t_end_s`` comes back with status MAX_ITER."""
    model = res.model if res.model is not None else knee.model
    n = len(res.t)
    jcs = np.empty((n, 6))
    lig = {g: np.empty(n) for g in knee.ligament_names}
    cp = {c: np.empty((n, 3)) for c in CONDYLES}
    power = np.zeros(n)
    pulse_elems = [e for e in model.linkage.elements if getattr(e, "name", "") == "pulse"]
    scale = np.array([180.0 / math.pi] * 3 + [1.0 / MM] * 3)
    for i, (t, q, v) in enumerate(zip(res.t, res.q, res.v)):
        jcs[i] = knee.jcs(q).as_array() * scale
        for grp, f in ligament_group_forces(knee, lk.evaluate_loads(model, q, v, wrenches=False, t=float(t)).elements).items():
            lig[grp][i] = f
        for c, p in femoral_contact_points(knee, q).items():
            cp[c][i] = p
        if pulse_elems:
            power[i] = float(lk.evaluate_loads(model, q, v, elements=pulse_elems, gravity=False, wrenches=False,
                                               t=float(t)).Q @ v)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(res.t))]) if n else np.zeros(0)
    status, message = res.status, res.message
    if t_end_s is not None and status is lk.SolverStatus.CONVERGED and (n == 0 or res.t[-1] < t_end_s - 1e-9):
        status = lk.SolverStatus.MAX_ITER
        message = f"run stopped at t = {res.t[-1] if n else 0.0:.6g} s before t_end = {t_end_s:.6g} s"
    contact = {c: np.array(res.contact_forces[c], dtype=float) for c in CONDYLES}
    # the peak of a run that did not reach its end is not the run's peak: NaN (null in JSON)
    complete = n > 0 and status is lk.SolverStatus.CONVERGED
    return Knee3DResponse(
        knee.config.ligament_set, knee.config.coordinates, pulse, res.method, res.integrator, float(dt_s),
        np.array(res.t), {k: jcs[:, i].copy() for i, k in enumerate(JCS_SERIES)}, lig, contact, cp,
        _open_intervals(res.events), tuple(res.events), np.array(res.kinetic_J), np.array(res.potential_J), work,
        {g: float(np.max(v)) if complete else math.nan for g, v in lig.items()},
        {c: float(np.max(v)) if complete else math.nan for c, v in contact.items()},
        res.max_closure_residual, int(res.steps), int(res.function_evaluations), int(np.sum(res.newton_iterations)),
        float(res.wall_time_s), status, message, np.array(res.q), res.backend, float(res.build_time_s),
        res.backend_message, res if res.model is not None else replace(res, model=model))


def pulse_response_3d(config: Knee3DConfig | None = None, pulse: Pulse | None = None, *, method: str = "mde",
                      integrator: str = "rk4", dt_s: float = 1e-3, t_end_s: float | None = None,
                      start: str = "rest", restitution: float = 0.0, output_every: int = 1,
                      loads: Sequence[Any] = (), progress: Any = None, backend: str = "auto") -> Knee3DResponse:
    """Response of the knee to ``pulse`` (default: 100 N anterior, rectangular, 0.05 s, at the
    tibial centre of mass) from rest.

    Parameters
    ----------
    config : Knee3DConfig, optional
    pulse : Pulse, optional
    method, integrator : str
        'newmark' | 'ede' | 'mde' and 'euler' | 'semi_implicit_euler' | 'rk4' (:func:`linkage.simulate`).
    dt_s : float
        Time step [s] (seed 001: 1e-4).
    t_end_s : float, optional
        End of the run [s] (default: twice the pulse's end).
    start : {'rest', 'full_extension'}
        'rest': the static equilibrium under gravity with every coordinate free
        (:func:`static_equilibrium`); 'full_extension': the geometry's full extension, not in
        equilibrium.
    restitution : float
        Coefficient of restitution when an open compartment closes again.
    output_every : int
        Keep every n-th step.
    loads : sequence, optional
        Constant loads (e.g. a compressive :class:`linkage.PointForce` at 'jcs_centre') present
        from the start (the rest state includes them).
    progress : callable, optional
        ``progress(done, total)`` (e.g. :class:`linkage.clitools.Progress`).
    backend : {'auto', 'python', 'compiled', 'compiled-c'}
        Numerics of :func:`linkage.simulate` (the response carries what ran and the build time).

    Returns
    -------
    Knee3DResponse
        With the simulation's status (a failed run returns its history so far).

    Raises
    ------
    linkage.ModelError
        Bad pulse, method, integrator or step; a start equilibrium that does not converge is
        a :class:`linkage.ConvergenceError`.
    """
    p = Pulse() if pulse is None else pulse
    knee = build_knee_3d(config, pulse=p, loads=loads)
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise lk.ModelError(f"time step must be positive, got {dt_s!r} s")
    t_end = 2.0 * (p.start_s + p.duration_s) if t_end_s is None else float(t_end_s)
    q0 = start_configuration(knee, start)
    opts = simulation_options_3d(method, integrator, restitution=restitution, output_every=output_every)
    res = lk.simulate(knee.model, q0, None, t_end, dt_s, opts, progress=progress, backend=backend)
    return response_from_result(knee, res, pulse=p, dt_s=dt_s, t_end_s=t_end)


def start_configuration(knee: Knee3D, start: str = "rest") -> FloatArray:
    """The configuration a run starts from: 'rest' (static equilibrium under gravity, every
    coordinate free, time loads at their t = 0 value left out) or 'full_extension'.

    Raises
    ------
    linkage.ModelError
        Unknown start.
    linkage.ConvergenceError
        The rest equilibrium did not converge.
    """
    if start == "full_extension":
        return knee.q_full_extension.copy()
    if start != "rest":
        raise lk.ModelError(f"unknown start {start!r}; known: ['rest', 'full_extension']")
    quiet = replace(knee, linkage=_without_time_loads(knee.linkage))
    quiet = replace(quiet, model=lk.compile_linkage(quiet.linkage))
    st = static_equilibrium(quiet).raise_if_failed()
    return st.q


def _without_time_loads(lkg: lk.Linkage) -> lk.Linkage:
    return replace(lkg, elements=tuple(e for e in lkg.elements
                                       if not isinstance(e, (lk.TimeForce, lk.TimeTorque, lk.TimeJointForce))))


# ====================================================================== Table 3.1 for the 3D knee
@dataclass(frozen=True, slots=True)
class MethodRow3D(StatusMixin):
    """One method of :func:`method_comparison_3d`: peaks of the medial and lateral contact forces,
    of the ACL and of the hyperextension (least flexion from the start), their deviations [%]
    from mde + rk4, wall time [s] and steps."""

    method: str
    integrator: str
    peak_medial_N: float
    peak_lateral_N: float
    peak_acl_N: float
    max_hyperextension_deg: float
    medial_dev_pct: float
    lateral_dev_pct: float
    acl_dev_pct: float
    hyperextension_dev_pct: float
    wall_time_s: float
    steps: int
    status: lk.SolverStatus


@dataclass(frozen=True, slots=True)
class MethodComparison3D(StatusMixin):
    rows: tuple[MethodRow3D, ...]
    pulse: Pulse
    t_end_s: float
    dt_s: float
    ligament_set: str
    status: lk.SolverStatus
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_jsonable({
            "ligament_set": self.ligament_set, "pulse": self.pulse.as_dict(), "t_end_s": self.t_end_s,
            "dt_s": self.dt_s, "reference": "mde/rk4", "status": self.status_value, "message": self.message,
            "rows": [{"method": r.method, "integrator": r.integrator, "peak_medial_N": r.peak_medial_N,
                      "peak_lateral_N": r.peak_lateral_N, "peak_acl_N": r.peak_acl_N,
                      "max_hyperextension_deg": r.max_hyperextension_deg, "medial_dev_pct": r.medial_dev_pct,
                      "lateral_dev_pct": r.lateral_dev_pct, "acl_dev_pct": r.acl_dev_pct,
                      "hyperextension_dev_pct": r.hyperextension_dev_pct, "wall_time_s": r.wall_time_s,
                      "steps": r.steps, "status": r.status_value} for r in self.rows]})
        return out

    def row(self, method: str, integrator: str) -> MethodRow3D:
        for r in self.rows:
            if r.method == method and (r.integrator == integrator or method == "newmark"):
                return r
        raise lk.ModelError(f"no row {method}/{integrator}")


def method_comparison_3d(config: Knee3DConfig | None = None, pulse: Pulse | None = None, *, dt_s: float = 1e-3,
                         t_end_s: float = 0.1, runs: Sequence[tuple[str, str]] = METHOD_RUNS) -> MethodComparison3D:
    """Seed 000 Table 3.1 for the 3D knee: the same pulse by EDE / MDE with explicit Euler,
    semi-implicit Euler and RK4, and by Newmark + Newton-Raphson; peaks relative to MDE + RK4."""
    p = Pulse() if pulse is None else pulse
    resp: dict[tuple[str, str], Knee3DResponse] = {}
    for m, i in runs:
        resp[(m, i)] = pulse_response_3d(config, p, method=m, integrator="rk4" if i == "-" else i, dt_s=dt_s,
                                         t_end_s=t_end_s)
    ref = resp.get(("mde", "rk4")) or next(iter(resp.values()))

    def dev(x: float, r: float) -> float:
        return 100.0 * (x - r) / r if abs(r) > 1e-12 else 0.0

    def hyper(r: Knee3DResponse) -> float:
        f = r.jcs["flexion_deg"]
        return float(f[0] - np.min(f)) if (f.size and r.converged) else math.nan
    rows = []
    for (m, i), r in resp.items():
        acl = r.peak_ligament_force_N.get("ACL", math.nan)
        rows.append(MethodRow3D(m, i, r.peak_contact_force_N["medial"], r.peak_contact_force_N["lateral"], acl, hyper(r),
                                dev(r.peak_contact_force_N["medial"], ref.peak_contact_force_N["medial"]),
                                dev(r.peak_contact_force_N["lateral"], ref.peak_contact_force_N["lateral"]),
                                dev(acl, ref.peak_ligament_force_N.get("ACL", math.nan)), dev(hyper(r), hyper(ref)),
                                r.wall_time_s, r.steps, r.status))
    ok = all(r.status is lk.SolverStatus.CONVERGED for r in rows)
    return MethodComparison3D(tuple(rows), p, float(t_end_s), float(dt_s), (config or Knee3DConfig()).ligament_set,
                              lk.SolverStatus.CONVERGED if ok else lk.SolverStatus.MAX_ITER,
                              "converged" if ok else "a method did not complete the run")


# ====================================================================== checks against a 2D run
def symmetric_variant(config: Knee3DConfig | None = None) -> tuple[Knee3DConfig, tuple[LigamentBundle, ...]]:
    """A knee symmetric about the sagittal plane Y = 0, and the 2D (sagittal) bundles it projects to.

    The medial compartment (sphere, plane) is mirrored onto the lateral side, the tibial origin put
    on the plane Y = 0 at full extension, and every bundle of ``config`` replaced by a mirror pair
    at Y = +-(|Y_femur| + |Y_tibia|) / 2 on both ends (no medio-lateral obliquity, so that a bundle's
    length is its sagittal length) with half its stiffness each; slack lengths keep the bundle's
    full-extension strain. Returns the 3D config and the 2D bundles (Y = 0, full stiffness)."""
    cfg = (config or Knee3DConfig()).resolved()
    g = cfg.geometry
    assert g is not None and cfg.ligaments is not None
    cm, pm = g.condyles["medial"], g.plateaus["medial"]
    O_T = np.asarray(g.tibial_origin_F, dtype=float).copy()
    O_T[1] = 0.0
    mirror = np.diag([1.0, -1.0, 1.0])
    C_m = np.asarray(cm.frame.translation)
    n_m = pm.frame.rotation[:, 1]
    r = float(cm.surface.radius)
    condyles: dict[str, ContactSurface] = {}
    plateaus: dict[str, ContactSurface] = {}
    for side, M in (("medial", np.eye(3)), ("lateral", mirror)):
        C = M @ C_m
        n = M @ n_m
        R_cap = cm.frame.rotation
        d_cap = R_cap.T @ (-n)
        condyles[side] = ContactSurface(cm.surface, Pose(R_cap, C), (float(r * d_cap[0]), float(r * d_cap[2])))
        x_pl = np.array([1.0, 0.0, 0.0])
        plateaus[side] = ContactSurface(pm.surface, Pose(np.column_stack([x_pl, n, np.cross(x_pl, n)]), C - r * n - O_T),
                                        (0.0, 0.0))
    centre = 0.5 * (condyles["medial"].frame.translation + condyles["lateral"].frame.translation)
    geo = Knee3DGeometry(condyles, plateaus, O_T, centre, None, "symmetric_" + g.name)
    pairs: list[LigamentBundle] = []
    flat: list[LigamentBundle] = []
    O_old = np.asarray(g.tibial_origin_F)
    for b in cfg.ligaments:
        pf = np.asarray(b.femur_F)
        pt_F = np.asarray(b.tibia_T) + O_old                       # tibial end in F at full extension
        w = 0.5 * (abs(pf[1]) + abs(pt_F[1]))
        L_sag = float(np.hypot(pf[0] - pt_F[0], pf[2] - pt_F[2]))
        strain = float(np.linalg.norm(pf - pt_F)) / b.slack_length_m - 1.0
        L0 = L_sag / (1.0 + strain)
        for tag, y in (("+", w), ("-", -w)):
            pairs.append(LigamentBundle(b.name + tag, b.ligament, np.array([pf[0], y, pf[2]]),
                                        np.array([pt_F[0], y, pt_F[2]]) - O_T, 0.5 * b.stiffness_N, L0, strain))
        flat.append(LigamentBundle(b.name, b.ligament, np.array([pf[0], 0.0, pf[2]]),
                                   np.array([pt_F[0], 0.0, pt_F[2]]) - O_T, b.stiffness_N, L0, strain))
    return replace(cfg, geometry=geo, ligaments=tuple(pairs)), tuple(flat)


def sagittal_knee(config: Knee3DConfig, bundles: Sequence[LigamentBundle], *, pulse: Pulse | None = None) -> Knee3D:
    """The 2D (sagittal) run of a symmetric 3D knee (:func:`symmetric_variant`): the tibia on a
    planar joint in the plane Y = 0 (variables x, z, flexion), one contact: the medial sphere's
    sagittal section at Y = 0 on the line of the tibia that keeps its centre at the same distance
    from it as the 3D plane does, with the 2D ``bundles``. Its normal force is the sum of the two
    3D ones projected on the sagittal plane."""
    cfg = config.resolved()
    g = cfg.geometry
    assert g is not None
    O_T = np.asarray(g.tibial_origin_F, dtype=float)
    cm, pm = g.condyles["medial"], g.plateaus["medial"]
    n3 = pm.frame.rotation[:, 1]
    C = np.asarray(cm.frame.translation)
    r = float(cm.surface.radius)
    # 3D: n3 . (C - O_T - P0) = r with C_y fixed; 2D line z' = h: (C - O_T)_z - h = r_2d / n3_z ...
    # 3D: n3_y (C'_y - P0_y) + n3_z (C'_z - P0_z) = r in tibial coordinates (x' drops out, C'_y is
    # fixed in a sagittal motion), so the centre keeps the tibial height P0_z + (r - n3_y (C'_y - P0_y)) / n3_z:
    # the 2D line sits r below it
    P0 = np.asarray(pm.frame.translation)
    Cp = C - O_T
    h = float(P0[2] + (r - n3[1] * (Cp[1] - P0[1])) / n3[2] - r)
    b = lk.LinkageBuilder("knee_2d_projection")
    b.add_body("femur", ground=True)
    b.add_body("tibia", mass=cfg.mass_kg, com=(0.0, 0.0, 0.0), inertia=cfg.inertia_kg_m2, pose=Pose(np.eye(3), O_T))
    b.set_gravity(cfg.gravity_F)
    centre = np.array([C[0], 0.0, C[2]])
    # planar joint in the sagittal plane: joint z = +Y (its angle is the flexion), x = +X, y = -Z
    b.add_joint("sagittal", "planar", "femur", "tibia",
                frame=Pose(np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]), centre))
    x_pl = np.array([1.0, 0.0, 0.0])
    z_up = np.array([0.0, 0.0, 1.0])
    R_pl = np.column_stack([x_pl, z_up, np.cross(x_pl, z_up)])
    R_cap = cm.frame.rotation
    d_cap = R_cap.T @ (-z_up)
    b.add_higher_pair("sagittal_contact", "femur", cm.surface, "tibia", pm.surface, frame1=Pose(R_cap, centre),
                      frame2=Pose(R_pl, np.array([centre[0] - O_T[0], 0.0, h])),
                      params1=(float(r * d_cap[0]), float(r * d_cap[2])), params2=(0.0, 0.0))
    groups: dict[str, list[str]] = {}
    for lig in bundles:
        b.add_point(f"{lig.name}@F", "femur", lig.femur_F)
        b.add_point(f"{lig.name}@T", "tibia", lig.tibia_T)
        b.add_element(lk.Ligament(lig.name, f"{lig.name}@F", f"{lig.name}@T", lig.law()))
        groups.setdefault(lig.ligament, []).append(lig.name)
    b.add_point("tibia_com", "tibia", (0.0, 0.0, 0.0))
    b.add_point("pulse_point", "tibia", (0.0, 0.0, 0.0) if pulse is None or pulse.point_T is None else pulse.point_T)
    if pulse is not None:
        b.add_element(pulse.element("pulse_point", cfg.side))
    lkg = b.build()
    model = lk.compile_linkage(lkg)
    return Knee3D(cfg, lkg, model, model.design_q.copy(), ("sagittal",), {k: tuple(v) for k, v in groups.items()})


@dataclass(frozen=True, slots=True)
class PlanarCheck(StatusMixin):
    """A symmetric knee under a sagittal pulse against its 2D projection (:func:`planar_symmetry_check`):
    ``max_out_of_plane``: largest |adduction| [deg], |external rotation| [deg] and |lateral| [mm] of
    the 3D run; ``max_flexion_dev_deg``, ``max_translation_dev_mm`` (tibial origin, X and Z),
    ``max_contact_force_dev_N`` (2D force against the sum of the two 3D ones projected on the
    sagittal plane); ``peak_contact_force_N`` of the 2D run; both statuses."""

    max_out_of_plane: tuple[float, float, float]
    max_flexion_dev_deg: float
    max_translation_dev_mm: float
    max_contact_force_dev_N: float
    peak_contact_force_N: float
    samples: int
    status_3d: lk.SolverStatus
    status_2d: lk.SolverStatus
    status: lk.SolverStatus
    message: str = ""


def planar_symmetry_check(config: Knee3DConfig | None = None, pulse: Pulse | None = None, *, dt_s: float = 1e-3,
                          t_end_s: float = 0.06, method: str = "ede", integrator: str = "rk4") -> PlanarCheck:
    """Run the symmetric variant of ``config`` and its 2D projection under the same sagittal
    ``pulse`` (default 100 N anterior, 0.03 s) from full extension, contacts held bilateral (the
    2D pair's opening would not match two 3D openings at once), and compare."""
    p = Pulse("anterior", 100.0, 0.03) if pulse is None else pulse
    if not p.is_force:
        raise lk.ModelError("planar_symmetry_check needs a sagittal force pulse ('anterior' or 'posterior')")
    cfg3, flat = symmetric_variant(config)
    k3 = build_knee_3d(cfg3, pulse=p)
    k2 = sagittal_knee(cfg3, flat, pulse=p)
    opts = lk.SimulationOptions(method=method, integrator=integrator)
    r3 = lk.simulate(k3.model, k3.q_full_extension, None, t_end_s, dt_s, opts)
    r2 = lk.simulate(k2.model, k2.q_full_extension, None, t_end_s, dt_s, opts)
    n = min(len(r3.t), len(r2.t))
    out = np.zeros(3)
    dflex = dtrans = dforce = 0.0
    n3z = float(cfg3.geometry.plateaus["medial"].frame.rotation[2, 1])   # type: ignore[union-attr]
    for i in range(n):
        c = k3.jcs(r3.q[i])
        out = np.maximum(out, np.abs([math.degrees(c.adduction), math.degrees(c.external_rotation), c.lateral / MM]))
        R3, p3 = k3.tibia_pose(r3.q[i])
        R2, p2 = k2.tibia_pose(r2.q[i])
        dflex = max(dflex, abs(math.degrees(math.atan2(R3[0, 2], R3[2, 2]) - math.atan2(R2[0, 2], R2[2, 2]))))
        dtrans = max(dtrans, float(np.max(np.abs((p3 - p2)[[0, 2]]))) / MM)
        N3 = (r3.contact_forces["medial"][i] + r3.contact_forces["lateral"][i]) * n3z
        dforce = max(dforce, abs(float(r2.contact_forces["sagittal_contact"][i]) - float(N3)))
    ok = r3.converged and r2.converged
    return PlanarCheck((float(out[0]), float(out[1]), float(out[2])), dflex, dtrans, dforce,
                       float(np.max(r2.contact_forces["sagittal_contact"][:n])), n, r3.status, r2.status,
                       lk.SolverStatus.CONVERGED if ok else (r3.status if not r3.converged else r2.status),
                       "converged" if ok else f"3D: {r3.message}; 2D: {r2.message}")


__all__ = ["JcsCoordinates", "jcs_rotation", "jcs_from_pose", "pose_from_jcs", "seed002_rotation_matrix",
           "ContactSurface", "SurfaceAlignment", "Knee3DGeometry", "seed002_geometry", "LigamentBundle",
           "LenhartAlignment", "lenhart_alignment", "ligament_bundles", "Knee3DConfig", "Knee3D", "build_knee_3d",
           "LEG_MASS_KG", "LEG_INERTIA_KG_M2", "TRANSITION_STRAIN", "GS_JOINTS", "EULER_JOINTS", "LIGAMENT_SETS"]
