"""The Engin-Moeinzadeh two-dimensional dynamic knee (seed 000 sections 3.3-3.4, seed 001) as data
and builders on :mod:`linkage`; the experiments live in :mod:`knee_models.pulse_2d`,
:mod:`knee_models.impact_2d`, :mod:`knee_models.calibration_2d` and the laxity bench
(:mod:`knee_models.laxity`), the figures in :mod:`knee_models.figures_2d`; findings are in
``knee_models/docs/engin_2d_findings.md``.

Frames (../shared/knee_parameters.md section 1.1). World = femoral frame F: x anterior, y proximal
(along the femoral long axis), z lateral, origin at the mid-point of the epicondyles. The femoral
profile y_F = f(x) is written with y_F measured *distally*, so its curve frame is F turned 180 deg
about x. Tibial frame T: origin at the tibial centre of mass, u anterior, v proximal along the
tibial long axis; the tibial plateau v = g(u). In the dynamic model the tibia hangs on a planar
joint ``"TF"`` whose variables are (x0, y0, theta), the pose of T in F (seed 000's x0, y0,
theta); knee flexion is ``alpha = -theta`` (flexion carries the tibial mass centre posteriorly),
full extension alpha = 0, hyperextension alpha < 0. The laxity model (:func:`laxity_knee`) hangs
the tibia on the chain x-slide, y-slide, revolute ``"TF_flexion"`` instead (the same three
variables), so that the flexion alone can be held.

Contact: the femoral profile on the tibial quadratic (seed 004 eqs 6-7 in metres, the femur's last
term x^4), a planar higher pair ``"TF_contact"`` whose conditions are seed 000 eqs 3.36-3.38; its
parameters are the femoral contact abscissa x_c (``TF_contact.s1[0]``) and the tibial u_c
(``TF_contact.s2[0]``). Posterior of its curvature extremum (x = -34.9 mm, radius 24.1 mm, reached
near 25 deg of flexion) the quartic's radius grows without bound (42 mm at -45 mm, 245 mm at
-60 mm), which no femur does, and it cannot seat the tibia beyond about 60 deg; the profile
continues there by its osculating circle (:class:`linkage.PolynomialArcCurve`, C3 at the
junction): OUR extension, after the circular posterior condyle ("flexion facet") of the
anatomical literature, which carries the contact to about 80 deg of flexion.

Ligaments: tension-only, in three named set-ups (:data:`SETUPS`). The default
:data:`SCHUTTE_PROJECTED` takes all 13 bundles of seed 004 (Tables 4-5: nine ligament bundles and
four posterior-capsule bundles) projected to the sagittal plane (knee_parameters.md section 1.4:
femur (x, y) = (X, -Z), tibia (u, v) = (X, Z)), the Wismans law (seed 000 eq 3.39, eps_b = 0.03) with
k = 90 A (the Crowninshield area law in Wismans form) and slack lengths from the Table 5
full-extension strains. :data:`ENGIN_MOEINZADEH_1983` and :data:`ENGIN_TUMER_1993` keep the four
averaged lines of section 1.4 (NOT Moeinzadeh's own numbers, which no seed prints).

Start state: each set-up starts at 55 deg in the state its :class:`LigamentSetup` names: the
least-energy (ligament-balanced) state of the unloaded tibia at that flexion, found by
:func:`knee_models.laxity.passive_state` (the middle of the range where every ligament is slack,
when there is one), or a fixed tibial contact abscissa.

Leg: m = 4 kg, centroidal I = 0.1 kg m^2 (seed 000 section 3.4, Engin & Tumer's impact study; an
ASSUMPTION for the 1983 pulse runs, whose m and I are not printed).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.surfaces import PolynomialArcCurve, PolynomialCurve

FloatArray = NDArray[np.float64]

#: Femoral profile y = f(x) [m] (femoral frame, y distal), seed 004 eq 7 with x^4 (section 1.1).
FEMUR_COEFFS: tuple[float, ...] = (0.02778, -0.17135, -4.7673, -187.1483, -5944.2399)
#: Tibial plateau v = g(u) [m] (tibial frame at the centre of mass), seed 004 eq 6.
TIBIA_COEFFS: tuple[float, ...] = (0.14765, -0.03156, 0.74282)
#: Where the femoral quartic hands over to its osculating circle [m]: the posterior condyle's
#: curvature extremum (smallest radius of the quartic, 24.08 mm, tangent 26 deg), so that the
#: junction is C3 (the radius is stationary there). Beyond it the quartic's radius grows without
#: bound (42 mm at -45 mm, 73 mm at -50 mm, 245 mm at -60 mm): the fit running away past its data.
FEMUR_ARC_JUNCTION_M = -0.0348732
_ARC = PolynomialArcCurve(FEMUR_COEFFS, FEMUR_ARC_JUNCTION_M)
#: Domain of the femoral profile [m]: from where the arc's tangent is 85 deg (about 82 deg of
#: flexion) to x = +0.04 m (the anterior end, |f'| ~ 2.5). A contact leaving it stops a run.
FEMUR_DOMAIN_M = (_ARC.arc()[0] - _ARC.arc()[2] * math.sin(math.radians(85.0)), 0.04)
#: Domain of the tibial plateau [m]: +-40 mm about the tibial axis (ASSUMED, a generous
#: antero-posterior plateau extent; the seeds print none).
TIBIA_DOMAIN_M = (-0.04, 0.04)
FEMUR_CURVE = PolynomialArcCurve(FEMUR_COEFFS, FEMUR_ARC_JUNCTION_M, domain=FEMUR_DOMAIN_M)
TIBIA_CURVE = PolynomialCurve(TIBIA_COEFFS, domain=TIBIA_DOMAIN_M)
#: Tibial contact abscissa at full extension [m] (knee_parameters.md section 1.3: puts the tibial
#: mass centre at (-29.9, -177.3) mm, the offset that reproduces Schutte's Table 5).
U_C_FULL_EXTENSION_M = 0.0079
#: The plateau's lowest point g'(u) = 0 [m].
U_C_PLATEAU_BOTTOM_M = -TIBIA_COEFFS[1] / (2.0 * TIBIA_COEFFS[2])

PAIR = "TF_contact"
JOINT = "TF"
FLEXION_JOINT = "TF_flexion"            # the laxity model's flexion revolute (variable theta)
THETA = "TF.v2"                         # tangent coordinate of theta (linkage.coordinate_names)
X_C = f"{PAIR}.s1[0]"
MDE_INDEPENDENT = (THETA, X_C)          # seed 000: generalised coordinates theta and x_c
LIGAMENT_GROUPS = ("ACL", "PCL", "MCL", "LCL", "capsule")
#: Tibial points of the laxity bench's drawer force: the mass centre and a point 10 mm anterior
#: of it on the tibial u axis (perpendicular to the tibial long axis).
DRAWER_POINTS = ("tibia_com", "tibia_anterior")


# ====================================================================== geometry
def contact_configuration(theta_rad: float, u_c_m: float) -> tuple[float, float, float]:
    """The contact configuration at joint angle ``theta_rad`` [rad] (= -flexion) with the tibial
    contact abscissa ``u_c_m`` [m]: seed 000 eqs 3.36-3.38 read in this module's frames (tangents
    parallel, points coincident). Returns (x_c, x0, y0) [m]. A scalar root in x_c (bisection on
    the femoral domain; the profile is concave, so the root is unique).

    Raises
    ------
    linkage.ModelError
        No femoral point in :data:`FEMUR_DOMAIN_M` has the required slope, or u_c is off the plateau.
    """
    g, dg = _tibia(u_c_m)
    target = theta_rad + math.atan(dg)

    def h(x: float) -> float:      # femoral tangent angle in world: (1, -f'(x))
        return math.atan(-FEMUR_CURVE.derivatives(x)[1]) - target

    lo, hi = FEMUR_DOMAIN_M
    if h(lo) * h(hi) > 0:
        raise lk.ModelError(f"no femoral contact point with tangent angle {math.degrees(target):.2f} deg "
                            f"in x in [{lo:.4f}, {hi:.4f}] m")
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if h(lo) * h(mid) <= 0:
            hi = mid
        else:
            lo = mid
    x_c = 0.5 * (lo + hi)
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    x0 = x_c - (c * u_c_m - s * g)
    y0 = -FEMUR_CURVE.derivatives(x_c)[0] - (s * u_c_m + c * g)
    return x_c, x0, y0


def _tibia(u: float) -> tuple[float, float]:
    if not TIBIA_DOMAIN_M[0] <= u <= TIBIA_DOMAIN_M[1]:
        raise lk.ModelError(f"tibial contact abscissa {u:.4g} m is off the plateau {TIBIA_DOMAIN_M} m")
    f, d1, _, _ = TIBIA_CURVE.derivatives(u)
    return f, d1


def femur_point_world(xy: tuple[float, float]) -> FloatArray:
    """World (femoral frame F) position (3,) [m] of a point given in the femoral profile frame
    (x anterior, y DISTAL) [m]."""
    return np.array([xy[0], -xy[1], 0.0])


def tibia_point_world(uv: tuple[float, float], x0: float, y0: float, theta: float) -> FloatArray:
    """World position (3,) [m] of the tibial point (u, v) [m] with the tibia at (x0, y0) [m],
    theta [rad]."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([x0 + c * uv[0] - s * uv[1], y0 + s * uv[0] + c * uv[1], 0.0])


def ligament_lengths_at(setup: LigamentSetup, flexion_deg: float, u_c_m: float) -> dict[str, float]:
    """Straight-line lengths [m] of the set's ligaments at the contact configuration of
    ``flexion_deg`` [deg] with tibial contact abscissa ``u_c_m`` [m]."""
    th = -math.radians(flexion_deg)
    _, x0, y0 = contact_configuration(th, u_c_m)
    return {L.name: float(np.linalg.norm(tibia_point_world(L.tibia_uv, x0, y0, th) - femur_point_world(L.femur_xy)))
            for L in setup.ligaments}


def slack_lengths(setup: LigamentSetup, start_flexion_deg: float = 55.0) -> dict[str, float]:
    """Slack lengths L0 [m] by the set's rule: 'quadratic' - the length in the start configuration
    (``start_flexion_deg``, ``setup.start_tibial_contact_u_m``, which must be given); 'wismans' -
    L_ext / (1 + eps_je), L_ext at full extension with u_c = :data:`U_C_FULL_EXTENSION_M` (seed 000
    eq 3.39c)."""
    if setup.law == "quadratic":
        if setup.start_tibial_contact_u_m is None:
            raise lk.ModelError(f"set-up {setup.name!r}: the quadratic law takes its slack lengths in a "
                                "fixed start state; give start_tibial_contact_u_m")
        return ligament_lengths_at(setup, start_flexion_deg, setup.start_tibial_contact_u_m)
    if setup.law == "wismans":
        ext = ligament_lengths_at(setup, 0.0, U_C_FULL_EXTENSION_M)
        return {L.name: ext[L.name] / (1.0 + L.strain_full_extension) for L in setup.ligaments}
    raise lk.ModelError(f"unknown ligament law {setup.law!r}; known: ['quadratic', 'wismans']")


def ligament_law(setup: LigamentSetup, ligament: LigamentData, slack_m: float) -> lk.QuadraticLaw | lk.ParabolicLinearLaw:
    """The force law of one ligament of the set with slack length ``slack_m`` [m]."""
    if setup.law == "quadratic":
        return lk.QuadraticLaw(ligament.K_N_per_m2, slack_m)
    return lk.ParabolicLinearLaw(ligament.k_N, slack_m, transition_strain=setup.transition_strain)


def ligament_energy_at(setup: LigamentSetup, slack: Mapping[str, float], flexion_deg: float, u_c_m: float) -> float:
    """Strain energy [J] of the set's ligaments at the contact configuration (``flexion_deg``
    [deg], ``u_c_m`` [m]) with slack lengths ``slack`` [m] (a quick geometric look-up: the start
    guess of :func:`laxity_knee`'s configurations)."""
    lengths = ligament_lengths_at(setup, flexion_deg, u_c_m)
    return float(sum(ligament_law(setup, L, slack[L.name]).energy(lengths[L.name]) for L in setup.ligaments))


# ====================================================================== data
@dataclass(frozen=True, slots=True)
class LigamentData:
    """One 2D ligament (bundle). ``femur_xy`` [m]: origin in the femoral profile frame (x anterior,
    y DISTAL); ``tibia_uv`` [m]: insertion in the tibial frame; ``K_N_per_m2``: the quadratic-law
    constant (Crowninshield 750 A / l0^2); ``k_N``: Wismans stiffness [N per unit strain] (90 A);
    ``strain_full_extension``: eps_je (seed 004 Table 5); ``group``: the ligament it belongs to
    (one of :data:`LIGAMENT_GROUPS`)."""

    name: str
    femur_xy: tuple[float, float]
    tibia_uv: tuple[float, float]
    K_N_per_m2: float
    k_N: float
    strain_full_extension: float
    group: str = ""

    def __post_init__(self) -> None:
        if not self.group:
            object.__setattr__(self, "group", self.name)
        if self.group not in LIGAMENT_GROUPS:
            raise lk.ModelError(f"ligament {self.name!r}: unknown group {self.group!r}; known: {list(LIGAMENT_GROUPS)}")


@dataclass(frozen=True, slots=True)
class CalibrationRecord:
    """How a set's cruciate attachments were obtained (:func:`knee_models.calibration_2d.calibrate_cruciates`):
    ``shifts_m`` maps 'ACL_femur', 'ACL_tibia', 'PCL_femur', 'PCL_tibia' to the antero-posterior
    shift [m] applied to the section 1.4 point; ``objective_before_m`` / ``objective_after_m``: rms
    distance [m] of the cruciate crossing point from the contact normal along ``path``."""

    method: str
    target: str
    path: str
    shifts_m: Mapping[str, float]
    objective_before_m: float
    objective_after_m: float


@dataclass(frozen=True, slots=True)
class LigamentSetup:
    """A named ligament set-up.

    ``law``: 'quadratic' (F = K (L - L0)^2, L0 = the length in the start configuration: every
    ligament exactly slack there, seed 000 section 3.3 on the 1983 model) or 'wismans' (seed 000
    eq 3.39, eps_b = ``transition_strain``, L0 = L_ext / (1 + eps_je) from the full-extension
    configuration with u_c = :data:`U_C_FULL_EXTENSION_M`). ``start_tibial_contact_u_m``: the
    tibial contact abscissa [m] of the start configuration (the contact conditions leave one
    freedom at a given flexion), or None: the least-energy state of the unloaded tibia at the start
    flexion (:func:`knee_models.laxity.passive_state`). ``start_rule`` says in words how the start
    is chosen and what freedom it leaves (printed by the CLI)."""

    name: str
    law: str
    ligaments: tuple[LigamentData, ...]
    description: str
    start_tibial_contact_u_m: float | None
    start_rule: str
    transition_strain: float = 0.03
    calibration: CalibrationRecord | None = None

    def ligament(self, name: str) -> LigamentData:
        for x in self.ligaments:
            if x.name == name:
                return x
        raise lk.ModelError(f"unknown ligament {name!r}; known: {[x.name for x in self.ligaments]}")

    @property
    def ligament_names(self) -> tuple[str, ...]:
        return tuple(x.name for x in self.ligaments)

    @property
    def groups(self) -> dict[str, tuple[str, ...]]:
        """Group -> names of its bundles (groups without a bundle omitted)."""
        out: dict[str, tuple[str, ...]] = {}
        for L in self.ligaments:
            out[L.group] = out.get(L.group, ()) + (L.name,)
        return out


def _bundle(name: str, group: str, femur_XZ_mm: tuple[float, float], tibia_XZ_mm: tuple[float, float],
            area_mm2: float, strain: float, l0_mm: float) -> LigamentData:
    """A seed-004 bundle projected to the sagittal plane (knee_parameters.md section 1.4):
    femur (x, y) = (X, -Z), tibia (u, v) = (X, Z) [mm -> m]; K = 750 A / l0^2 with the Table 5 l0,
    k = 90 A (Crowninshield 750 A eps^2 in Wismans form, section 1.2)."""
    return LigamentData(name, (femur_XZ_mm[0] * 1e-3, -femur_XZ_mm[1] * 1e-3),
                        (tibia_XZ_mm[0] * 1e-3, tibia_XZ_mm[1] * 1e-3),
                        750.0 * area_mm2 / (l0_mm * 1e-3) ** 2, 90.0 * area_mm2, strain, group)


#: The 13 bundles of seed 004 (Schutte): Table 4 attachments (X anterior, Z proximal, mm; femoral
#: frame at the epicondyle mid-point, tibial frame at the tibial mass centre), Table 5 areas [mm^2],
#: full-extension strains and slack lengths l0 [mm]. PCL posterior fibres: tibial X = -25.0 mm, not
#: the printed +25.0 (knee_parameters.md section 1.3: only -25.0 reproduces Table 5's l0).
SCHUTTE_BUNDLES_2D: tuple[LigamentData, ...] = (
    _bundle("LCL", "LCL", (-39.9, -5.2), (-25.0, 112.7), 50, 0.05, 59.67),
    _bundle("MCL_posterior", "MCL", (-37.9, -0.2), (-8.0, 97.7), 50, 0.05, 77.52),
    _bundle("MCL_anterior", "MCL", (-22.9, -0.2), (7.0, 107.7), 100, -0.03, 73.80),
    _bundle("MCL_oblique", "MCL", (-32.9, -0.2), (-30.0, 137.7), 50, 0.05, 45.96),
    _bundle("MCL_deep", "MCL", (-29.9, -3.2), (0.0, 137.7), 50, 0.05, 35.24),
    _bundle("PCL_anterior", "PCL", (-26.9, -10.2), (-25.0, 142.7), 80, -0.01, 37.92),
    _bundle("PCL_posterior", "PCL", (-46.9, -10.2), (-25.0, 142.7), 80, -0.01, 28.37),
    _bundle("ACL_anterior", "ACL", (-37.9, -5.2), (5.0, 147.7), 50, 0.05, 29.97),
    _bundle("ACL_posterior", "ACL", (-33.9, -5.2), (2.0, 147.7), 50, 0.05, 24.94),
    _bundle("capsule_lateral", "capsule", (-54.9, -0.2), (-25.0, 117.7), 40, 0.05, 57.14),
    _bundle("capsule_medial", "capsule", (-54.9, -0.2), (-25.0, 117.7), 40, 0.05, 57.14),
    _bundle("capsule_oblique_1", "capsule", (-54.9, -0.2), (-25.0, 117.7), 10, 0.05, 74.38),
    _bundle("capsule_oblique_2", "capsule", (-54.9, -0.2), (-25.0, 117.7), 10, 0.05, 74.38),
)

#: knee_parameters.md section 1.4, "recommended default 2D data set" [derived from seed 004]: the
#: bundles of each ligament averaged into one line; femur (x, y) with y distal, tibia (u, v), K
#: [N/m^2], k [N/strain], eps at full extension.
SCHUTTE_2D_LIGAMENTS: tuple[LigamentData, ...] = (
    LigamentData("ACL", (-0.0359, 0.0052), (0.0035, 0.1477), 1.2e8, 9000.0, 0.05),
    LigamentData("PCL", (-0.0369, 0.0102), (-0.0250, 0.1427), 1.2e8, 14400.0, -0.01),
    LigamentData("MCL", (-0.0304, 0.0002), (-0.0005, 0.1027), 2.0e7, 13500.0, 0.01),
    LigamentData("LCL", (-0.0399, 0.0052), (-0.0250, 0.1127), 1.1e7, 4500.0, 0.05),
)

SCHUTTE_PROJECTED = LigamentSetup(
    name="schutte_projected",
    law="wismans",
    ligaments=SCHUTTE_BUNDLES_2D,
    description=("All 13 seed-004 bundles (Schutte Tables 4-5: ACL, PCL, MCL and LCL bundles and the "
                 "posterior capsule) projected to the sagittal plane (knee_parameters.md section 1.4), "
                 "Wismans law (seed 000 eq 3.39, eps_b = 0.03), k = 90 A, slack lengths from the Table 5 "
                 "full-extension strains. Physiological default (drawer, rollback: "
                 "knee_models/docs/engin_2d_findings.md)."),
    start_tibial_contact_u_m=None,
    start_rule=("least-energy state of the unloaded tibia at the start flexion; where every bundle is "
                "slack over a range of contact positions, the middle of that range (the tibia may "
                "slide freely by half the range each way, reported as start_free_slide_m)"),
)

def cruciate_branch_interval(ligaments: Sequence[LigamentData], flexion_deg: float) -> tuple[float, float]:
    """The tibial contact abscissae [m] of the PCL's and the ACL's length minima at ``flexion_deg``
    [deg] (lines named 'PCL' and 'ACL'). Between them anterior translation of the tibia (u_c
    falling) lengthens the ACL and posterior translation lengthens the PCL: the cruciates are on
    their taut branches."""
    from scipy.optimize import minimize_scalar
    by = {L.name: L for L in ligaments}
    th = -math.radians(flexion_deg)

    def length(name: str, u: float) -> float:
        _, x0, y0 = contact_configuration(th, u)
        L = by[name]
        return float(np.linalg.norm(tibia_point_world(L.tibia_uv, x0, y0, th) - femur_point_world(L.femur_xy)))

    ends = []
    for name in ("PCL", "ACL"):
        r = minimize_scalar(lambda u: length(name, u), bounds=(TIBIA_DOMAIN_M[0] + 1e-3, TIBIA_DOMAIN_M[1] - 1e-3),
                            method="bounded", options={"xatol": 1e-7})
        ends.append(float(r.x))
    return ends[0], ends[1]


#: Start tibial contact abscissa of :data:`ENGIN_MOEINZADEH_1983` at 55 deg [m]. The seeds give
#: none, and with every slack length taken in the start state any choice leaves every ligament just
#: slack. We fix the BRANCH: the middle of :func:`cruciate_branch_interval` at 55 deg (-22.1 and
#: +10.2 mm with the section 1.4 lines), where anterior translation lengthens the ACL and posterior
#: translation the PCL, so the cruciates catch the tibia at once both ways (no free slide). (The
#: plateau bottom, +21.2 mm, used before, lies beyond the ACL minimum: there anterior translation
#: shortened every ligament and the tibia slid ~30 mm before the ACL caught it.)
MOEINZADEH_1983_START_U_M = 0.5 * sum(cruciate_branch_interval(SCHUTTE_2D_LIGAMENTS, 55.0))

ENGIN_MOEINZADEH_1983 = LigamentSetup(
    name="engin_moeinzadeh_1983",
    law="quadratic",
    ligaments=SCHUTTE_2D_LIGAMENTS,
    description=("After Engin & Moeinzadeh 1983 (seed 001; seed 000 section 3.3): quadratic law, every "
                 "ligament exactly at its slack length in the 55 deg start state. Attachments and K: "
                 "knee_parameters.md section 1.4 (four averaged lines from Schutte's seed 004 bundles, "
                 "Crowninshield K = 750 A / l0^2) - not Moeinzadeh's own numbers."),
    start_tibial_contact_u_m=MOEINZADEH_1983_START_U_M,
    start_rule=(f"fixed tibial contact abscissa u_c = {1e3 * MOEINZADEH_1983_START_U_M:.1f} mm at 55 deg, half-way "
                "between the PCL and ACL length minima (the cruciates on their taut branches: no free "
                "slide); every slack length is taken there"),
)


def shifted_ligaments(ligaments: Sequence[LigamentData], shifts: Mapping[str, float]) -> tuple[LigamentData, ...]:
    """The ligaments with antero-posterior shifts [m] of their points: ``shifts`` maps
    'NAME_femur' / 'NAME_tibia' to the shift of that ligament's femoral x / tibial u."""
    out = []
    for L in ligaments:
        fx = L.femur_xy[0] + shifts.get(f"{L.name}_femur", 0.0)
        tu = L.tibia_uv[0] + shifts.get(f"{L.name}_tibia", 0.0)
        out.append(replace(L, femur_xy=(fx, L.femur_xy[1]), tibia_uv=(tu, L.tibia_uv[1])))
    return tuple(out)


#: The cruciate calibration of :data:`ENGIN_TUMER_1993`, rerun along the set's own passive path
#: (:func:`knee_models.calibration_2d.calibrate_cruciates`, 3 rounds to its fixed point; the PCL
#: condition dropped: no shift within the grid makes the PCL shorten on extension along that path).
#: Every shift sits on the +-8 mm bound of the grid (a cruciate footprint).
TUMER_1993_CALIBRATION = CalibrationRecord(
    method="grid search over AP shifts of the 4 cruciate points (-8..8 mm)",
    target="cruciate crossing point on the common contact normal (least rms distance); ACL longer at 0 than at 55 deg",
    path="the set's own passive (least-energy) path, iterated to a fixed point",
    shifts_m={"ACL_femur": 0.008, "ACL_tibia": 0.008, "PCL_femur": 0.008, "PCL_tibia": -0.008},
    objective_before_m=0.00833, objective_after_m=0.00207)

ENGIN_TUMER_1993 = LigamentSetup(
    name="engin_tumer_1993",
    law="wismans",
    ligaments=shifted_ligaments(SCHUTTE_2D_LIGAMENTS, TUMER_1993_CALIBRATION.shifts_m),
    description=("After Engin & Tumer 1993 (seed 000 section 3.3, eq 3.39): Wismans law, eps_b = 0.03, "
                 "slack lengths from Schutte's full-extension strains (the four lines of section 1.4), "
                 "cruciate points calibrated by calibration_2d.calibrate_cruciates (our procedure, not "
                 "the 1993 numbers)."),
    start_tibial_contact_u_m=None,
    start_rule=SCHUTTE_PROJECTED.start_rule,
    calibration=TUMER_1993_CALIBRATION,
)

#: The named set-ups; the first is the default.
SETUPS: Mapping[str, LigamentSetup] = {s.name: s for s in (SCHUTTE_PROJECTED, ENGIN_MOEINZADEH_1983,
                                                           ENGIN_TUMER_1993)}
DEFAULT_SETUP = SCHUTTE_PROJECTED


def get_setup(name: str) -> LigamentSetup:
    """A named set-up. Raises linkage.ModelError listing the known names."""
    try:
        return SETUPS[name]
    except KeyError:
        raise lk.ModelError(f"unknown ligament set-up {name!r}; known: {sorted(SETUPS)}") from None


# ====================================================================== builders
@dataclass(frozen=True, slots=True)
class EnginKnee:
    """A built knee: the frozen ``linkage`` description and its compiled ``model``; ``q0`` (nq,)
    the closed start configuration at ``start_flexion_deg`` with tibial contact abscissa
    ``start_tibial_contact_u_m`` [m]; ``start_free_slide_m`` [m]: the range of contact positions
    over which every ligament is slack at the start (0: none); ``slack_lengths_m`` per ligament;
    ``closure_residual`` max |Phi(q0)|."""

    setup: LigamentSetup
    linkage: lk.Linkage
    model: lk.Model
    q0: FloatArray
    start_flexion_deg: float
    start_tibial_contact_u_m: float
    start_free_slide_m: float
    slack_lengths_m: Mapping[str, float]
    mass_kg: float
    inertia_kg_m2: float
    closure_residual: float

    def __post_init__(self) -> None:
        self.q0.setflags(write=False)


def _knee_linkage(setup: LigamentSetup, slack: Mapping[str, float], *, mass_kg: float, inertia_kg_m2: float,
                  gravity: bool, extra_elements: Sequence[object] = (), impact_offset_m: float = 0.25,
                  flexion_chain: bool = False) -> lk.Linkage:
    b = lk.LinkageBuilder(f"engin_2d_{setup.name}" + ("_laxity" if flexion_chain else ""))
    b.add_body("femur", ground=True)
    # I about z is the sagittal inertia; the out-of-plane values only keep the 3x3 regular.
    b.add_body("tibia", mass=mass_kg, com=(0.0, 0.0, 0.0), inertia=[inertia_kg_m2] * 3)
    if flexion_chain:
        b.add_body("tibia_x")                  # massless carriers of the two slides
        b.add_body("tibia_xy")
        b.add_joint("TF_x", "prismatic", "femur", "tibia_x", origin=(0.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0))
        b.add_joint("TF_y", "prismatic", "tibia_x", "tibia_xy", origin=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0))
        b.add_joint(FLEXION_JOINT, "revolute", "tibia_xy", "tibia", origin=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0))
    else:
        b.add_joint(JOINT, "planar", "femur", "tibia", frame1=lk.Pose.identity(), frame2=lk.Pose.identity())
    flip = lk.Pose(np.diag([1.0, -1.0, -1.0]), np.zeros(3))       # femoral profile frame: y distal
    b.add_higher_pair(PAIR, "femur", FEMUR_CURVE, "tibia", TIBIA_CURVE, frame1=flip,
                      params1=(-0.022,), params2=(U_C_FULL_EXTENSION_M,))
    b.add_point("tibia_com", "tibia", (0.0, 0.0, 0.0))
    b.add_point("tibia_anterior", "tibia", (0.01, 0.0, 0.0))
    b.add_point("impact_point", "tibia", (0.0, -impact_offset_m, 0.0))
    for L in setup.ligaments:
        b.add_point(f"{L.name}_femur", "femur", femur_point_world(L.femur_xy))
        b.add_point(f"{L.name}_tibia", "tibia", (L.tibia_uv[0], L.tibia_uv[1], 0.0))
        b.add_element(lk.Ligament(L.name, f"{L.name}_femur", f"{L.name}_tibia", ligament_law(setup, L, slack[L.name])))
    for e in extra_elements:
        b.add_element(e)
    if gravity:
        b.set_gravity((0.0, -9.81, 0.0))                           # femur vertical, y proximal
    return b.build()


def _rotation_z(theta: float) -> FloatArray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def contact_guess(model: lk.Model, flexion_deg: float, u_c_m: float) -> FloatArray:
    """Configuration (nq,) of a built knee (dynamic or laxity model) at ``flexion_deg`` [deg] with
    the tibial contact at ``u_c_m`` [m], from the closed form of :func:`contact_configuration`
    (closed to round-off; :func:`start_configuration` polishes it)."""
    th = -math.radians(flexion_deg)
    x_c, x0, y0 = contact_configuration(th, u_c_m)
    poses = {"tibia": (_rotation_z(th), np.array([x0, y0, 0.0])),
             "tibia_x": (np.eye(3), np.array([x0, 0.0, 0.0])), "tibia_xy": (np.eye(3), np.array([x0, y0, 0.0]))}
    return lk.configuration_from_body_poses(model, poses, {PAIR: np.array([x_c, u_c_m])})


def start_configuration(model: lk.Model, flexion_deg: float, u_c_m: float) -> tuple[FloatArray, float]:
    """Closed configuration (nq,) of a built knee at ``flexion_deg`` [deg] with the tibial contact
    at ``u_c_m`` [m]: :func:`contact_guess` polished by :func:`linkage.close_loops`. Returns
    (q, max |Phi|).

    Raises
    ------
    linkage.ClosureError
        The closure did not converge.
    """
    res = lk.close_loops(model, contact_guess(model, flexion_deg, u_c_m)).raise_if_failed()
    return np.array(res.q), float(np.max(np.abs(res.residual))) if res.residual.size else 0.0


def _check_leg(mass_kg: float, inertia_kg_m2: float) -> None:
    for what, x in (("mass", mass_kg), ("inertia", inertia_kg_m2)):
        if not (math.isfinite(x) and x > 0.0):
            raise lk.ModelError(f"lower-leg {what} must be positive, got {x!r}")


def build_knee(setup: LigamentSetup | None = None, *, start_flexion_deg: float = 55.0, mass_kg: float = 4.0,
               inertia_kg_m2: float = 0.1, gravity: bool = False, extra_elements: Sequence[object] = (),
               impact_offset_m: float = 0.25) -> EnginKnee:
    """Build the 2D dynamic knee with a ligament set-up, started in the set-up's start state.

    Parameters
    ----------
    setup : LigamentSetup, optional
        Default :data:`DEFAULT_SETUP` (:data:`SCHUTTE_PROJECTED`).
    start_flexion_deg : float
        Start flexion [deg] (seed 000/001: 55); the quadratic set's slack lengths are taken here.
    mass_kg, inertia_kg_m2 : float
        Lower-leg mass [kg] and centroidal sagittal inertia [kg m^2] (default 4, 0.1: seed 000
        section 3.4, assumed for the pulse runs too).
    gravity : bool
        Gravity -9.81 m/s^2 along the femoral long axis (femur vertical); default off.
    extra_elements : sequence
        Further force elements (time loads on the points 'tibia_com', 'impact_point').
    impact_offset_m : float
        Distance [m] of 'impact_point' below the mass centre along the tibial axis (seed 000: 0.25).

    Returns
    -------
    EnginKnee

    Raises
    ------
    linkage.ModelError
        Bad mass / inertia / law / start flexion; linkage.ClosureError if the start does not close;
        linkage.ConvergenceError if the least-energy start state is not found.
    """
    setup = DEFAULT_SETUP if setup is None else setup
    if not (math.isfinite(start_flexion_deg) and -10.0 <= start_flexion_deg <= 80.0):
        raise lk.ModelError(f"start flexion must lie in [-10, 80] deg, got {start_flexion_deg!r}")
    _check_leg(mass_kg, inertia_kg_m2)
    slack = slack_lengths(setup, start_flexion_deg)
    free_slide = 0.0
    if setup.start_tibial_contact_u_m is None:
        from .laxity import passive_state
        ps = passive_state(_laxity_from_slack(setup, slack), start_flexion_deg).raise_if_failed()
        u_start = ps.contact_coordinates_m["tibial_contact_u"]
        free_slide = ps.free_slide_m
    else:
        u_start = setup.start_tibial_contact_u_m
    lin = _knee_linkage(setup, slack, mass_kg=mass_kg, inertia_kg_m2=inertia_kg_m2, gravity=gravity,
                        extra_elements=extra_elements, impact_offset_m=impact_offset_m)
    model = lin.compile()
    q0, r = start_configuration(model, start_flexion_deg, u_start)
    return EnginKnee(setup, lin, model, q0, float(start_flexion_deg), float(u_start), float(free_slide), dict(slack),
                     float(mass_kg), float(inertia_kg_m2), r)


def flexion_deg_of(model: lk.Model, q: FloatArray) -> float:
    """Knee flexion [deg] at q (dynamic model: -theta of the planar joint; laxity model: minus
    the flexion revolute's angle)."""
    jv = lk.joint_values(model, q)
    return -math.degrees(float(jv[JOINT][2] if JOINT in jv else jv[FLEXION_JOINT][0]))


#: Numerical damping of our Newmark runs: gamma = 1/2 + a, beta = (1 + a)^2 / 4. Seed 001 names
#: "Newmark" without its parameters; the undamped average-acceleration rule leaves the index-3
#: multipliers with an undamped period-2 oscillation after a re-contact (Cardona & Geradin 1989).
NEWMARK_DAMPING = 0.01
#: Contact-event hysteresis of every run here (:class:`linkage.SimulationOptions`): the joint opens
#: once the contact force falls below -0.5 N and closes once the tibia penetrates 2 um. Larger
#: than the first-order integrators' position error per step at dt = 1e-4 s, smaller than any
#: physical quantity reported.
RELEASE_FORCE_N = 0.5
ENGAGE_PENETRATION_M = 2e-6


def simulation_options(method: str = "mde", integrator: str = "rk4", *, restitution: float = 0.0,
                       newton_tol: float = 1e-4, newmark_damping: float = NEWMARK_DAMPING,
                       unilateral: bool = True) -> lk.SimulationOptions:
    """Options of every run here: the contact unilateral (``unilateral=False``: held bilateral) with
    the event hysteresis :data:`RELEASE_FORCE_N` / :data:`ENGAGE_PENETRATION_M`; mde on
    (theta, x_c) as in seed 000; newmark with seed 001's 0.01 % increment tolerance and the
    numerical damping :data:`NEWMARK_DAMPING` (``newmark_damping=0`` gives the
    average-acceleration rule).

    Raises
    ------
    linkage.ModelError
        Newmark damping outside [0, 0.3].
    """
    a = float(newmark_damping)
    if not (math.isfinite(a) and 0.0 <= a <= 0.3):
        raise lk.ModelError(f"newmark damping must lie in [0, 0.3], got {newmark_damping!r}")
    return lk.SimulationOptions(method=method, integrator=integrator, unilateral=(PAIR,) if unilateral else (),
                                restitution=restitution, newton_tol=newton_tol,
                                release_force=RELEASE_FORCE_N, engage_penetration=ENGAGE_PENETRATION_M,
                                newmark_gamma=0.5 + a, newmark_beta=0.25 * (1.0 + a) ** 2,
                                independent=MDE_INDEPENDENT if method == "mde" else None)


# ====================================================================== laxity model
@dataclass(frozen=True, slots=True)
class EnginLaxityKnee:
    """The 2D knee as a :class:`knee_models.laxity.LaxityKnee`: the laxity model (tibia on the
    x-slide, y-slide, flexion-revolute chain, so that the flexion alone can be held), the drawer
    points :data:`DRAWER_POINTS`, the contact ``"TF_contact"``; contact coordinates
    'tibial_contact_u' and 'femoral_contact_x' [m]. Made by :func:`laxity_knee`."""

    setup: LigamentSetup
    model: lk.Model
    slack_lengths_m: Mapping[str, float] = field(repr=False)
    drawer_points: tuple[str, str] = DRAWER_POINTS
    contact_pairs: tuple[str, ...] = (PAIR,)
    guess_grid_m: tuple[float, ...] = field(default=tuple(np.linspace(-0.035, 0.035, 71)), repr=False)

    @property
    def name(self) -> str:
        return self.setup.name

    def flexion_inputs(self, flexion_deg: float) -> dict[str, float]:
        """Hold the flexion revolute at theta = -flexion [rad]."""
        return {FLEXION_JOINT: -math.radians(flexion_deg)}

    def configuration(self, flexion_deg: float) -> FloatArray:
        """A closed configuration near the least-energy state at ``flexion_deg`` [deg]: the contact
        configuration at the grid abscissa of least ligament energy (the middle of the zero-energy
        range where there is one)."""
        energies = []
        for u in self.guess_grid_m:
            try:
                energies.append(ligament_energy_at(self.setup, self.slack_lengths_m, flexion_deg, u))
            except lk.ModelError:
                energies.append(math.inf)        # no assembly with the contact there
        e = np.array(energies)
        if not np.any(np.isfinite(e)):
            raise lk.ModelError(f"{self.name}: no contact configuration at {flexion_deg:g} deg flexion")
        u_grid = np.array(self.guess_grid_m)
        zero = u_grid[e <= 1e-12]
        u = float(0.5 * (zero.min() + zero.max())) if zero.size else float(u_grid[int(np.argmin(e))])
        return start_configuration(self.model, flexion_deg, u)[0]

    def contact_coordinates(self, q: FloatArray) -> dict[str, float]:
        cp = lk.contact_parameters(self.model, q)[PAIR]
        return {"tibial_contact_u": float(cp[1][0]), "femoral_contact_x": float(cp[0][0])}


def _laxity_from_slack(setup: LigamentSetup, slack: Mapping[str, float]) -> EnginLaxityKnee:
    lin = _knee_linkage(setup, slack, mass_kg=4.0, inertia_kg_m2=0.1, gravity=False, flexion_chain=True)
    return EnginLaxityKnee(setup, lin.compile(), dict(slack))


def laxity_knee(setup: LigamentSetup | None = None, *, start_flexion_deg: float = 55.0) -> EnginLaxityKnee:
    """The 2D knee with a set-up (default :data:`DEFAULT_SETUP`) for the laxity bench; the quadratic
    set's slack lengths are those of its start state at ``start_flexion_deg`` [deg]."""
    setup = DEFAULT_SETUP if setup is None else setup
    return _laxity_from_slack(setup, slack_lengths(setup, start_flexion_deg))
