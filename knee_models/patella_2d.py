"""The three-body knee of Tumer & Engin (seed 000 section 3.5), as data and a builder on
:mod:`linkage`; every solution comes from :func:`linkage.simulate` / :func:`linkage.close_loops`.

Bodies: femur fixed (frame F of :mod:`knee_models.engin_2d`: x anterior, y proximal, origin at the
epicondyle mid-point); tibia (m = 4 kg, I = 0.1 kg m^2, planar joint ``"TF"``) and patella (planar
joint ``"PF"``). Higher pairs: ``"TF_contact"`` (the femoral profile on the tibial quadratic,
exactly as in engin_2d) and ``"PF_contact"`` (patellar articular curve on the femoral groove). Both
contacts are unilateral (perfectly plastic re-contact, the event hysteresis of engin_2d). Forces:
patellar ligament (tension-only, patella apex to tibial tuberosity, with a damper), quadriceps
(time force on the patellar base along the femoral long axis), hamstrings and gastrocnemius (time
forces on the tibia, zero in the kicking run, as in the seed's "activation of the quadriceps
femoris muscle group"), and the tibio-femoral ligaments of an engin_2d set-up (default
:data:`knee_models.engin_2d.DEFAULT_SETUP`), started in that set-up's start state.

Geometry: the patella and groove geometry is NOT printed in any seed. Everything in
:data:`PATELLA_GEOMETRY` is OUR documented, plausible choice:

* groove: circle of radius 3.9 cm about the epicondyle mid-point (seed 004's patella description),
  written as a degree-8 polynomial (least-squares fit over +-70 deg, error < 0.04 mm) in a groove
  frame whose y axis points outward at 20 deg distal of anterior;
* patellar articular ridge: convex parabola y = -x^2 / (2 R_P), R_P = 4 cm, in the patella frame P
  (origin at the articular centre, y_P toward the femur, x_P toward the patellar BASE; the seed's
  p axis points to the apex, i.e. -x_P here); patella 4.4 cm long, 2 cm thick, m = 0.1 kg,
  I = 2e-5 kg m^2 (a 4.5 x 2 cm plate);
* quadriceps at the base (x_P, y_P) = (+0.022, -0.010) m, patellar ligament at the apex
  (-0.020, -0.010) m, tibial tuberosity (u, v) = (0.055, 0.115) m, patella seated at 60 deg distal
  of anterior on the groove;
* patellar ligament: k = 18000 N per unit strain, the patellar tendon of the Lenhart et al. 2015
  knee (6 strands x 3000 N/strain; OpenSim-JAM lenhart2015.osim, knee_parameters.md section 4.1),
  with the Blankevoort law's default transition strain 2 e1 = 0.06 (the file sets none; e1 = 0.03
  here); slack in the closed start state; damper 100 N s/m (ASSUMED, a tendon-like loss; the
  kick's sensitivity to it is in the findings).

Kicking run (seed 000): quadriceps force an exponentially decaying sinusoidal pulse of 0.1 s and
2650 N "amplitude", from rest at 55 deg flexion; the seed reports a peak tibial angular
acceleration of ~360 rad/s^2 and PF > TF. The envelope A exp(-t / (t0 / 2)) sin(pi t / t0) of
:class:`linkage.DecayingSinePulse` is an ASSUMPTION (the seed prints no formula; with it the force
peaks at 1180 N at 30 ms). What the runs show is in ``knee_models/docs/engin_2d_findings.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.results import StatusMixin
from linkage.surfaces import PolynomialCurve

from . import engin_2d as E

FloatArray = NDArray[np.float64]

TF_PAIR = E.PAIR
PF_PAIR = "PF_contact"
TF_JOINT = E.JOINT
PF_JOINT = "PF"


@dataclass(frozen=True, slots=True)
class PatellaGeometry:
    """Our documented patello-femoral geometry (module docstring); lengths [m], angles [deg]; the
    patellar ligament's k [N per unit strain] (Lenhart et al. 2015), transition strain e1 and damper
    [N s/m]."""

    groove_radius_m: float = 0.039
    groove_frame_angle_deg: float = 20.0
    groove_fit_half_angle_deg: float = 70.0
    patella_radius_m: float = 0.04
    patella_mass_kg: float = 0.1
    patella_inertia_kg_m2: float = 2e-5
    patella_com_P: tuple[float, float] = (0.0, -0.010)
    quadriceps_P: tuple[float, float] = (0.022, -0.010)
    apex_P: tuple[float, float] = (-0.020, -0.010)
    tuberosity_T: tuple[float, float] = (0.055, 0.115)
    start_contact_angle_deg: float = 60.0
    patellar_ligament_k_N: float = 18000.0
    patellar_ligament_transition_strain: float = 0.03
    patellar_ligament_damping_Ns_per_m: float = 100.0
    quadriceps_direction_F: tuple[float, float] = (0.0, 1.0)
    hamstrings_T: tuple[float, float] = (-0.030, 0.110)
    hamstrings_direction_F: tuple[float, float] = (-0.1, 1.0)
    gastrocnemius_T: tuple[float, float] = (-0.040, -0.220)


PATELLA_GEOMETRY = PatellaGeometry()


def _rot(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def groove_frame(geo: PatellaGeometry = PATELLA_GEOMETRY) -> FloatArray:
    """Rotation (3, 3) of the groove curve frame in F: y outward at ``groove_frame_angle_deg``
    distal of anterior."""
    p = math.radians(geo.groove_frame_angle_deg)
    return _rot(-(math.pi / 2 - p))        # rotates +y onto (cos p, -sin p)


def groove_coefficients(geo: PatellaGeometry = PATELLA_GEOMETRY) -> tuple[float, ...]:
    """Degree-8 least-squares polynomial y(x) [m] of the groove circle in the groove frame."""
    R, h = geo.groove_radius_m, math.radians(geo.groove_fit_half_angle_deg)
    a = np.linspace(-h, h, 401)
    fit = np.polynomial.Polynomial.fit(R * np.sin(a), R * np.cos(a), 8).convert()
    return tuple(float(c) for c in fit.coef)


def _groove_point_param(phi_deg: float, geo: PatellaGeometry) -> tuple[FloatArray, float]:
    """World point on the groove at ``phi_deg`` distal of anterior and its groove-frame abscissa."""
    phi = math.radians(phi_deg)
    C = geo.groove_radius_m * np.array([math.cos(phi), -math.sin(phi), 0.0])
    return C, float((groove_frame(geo).T @ C)[0])


def _patella_pose(phi_deg: float, geo: PatellaGeometry) -> tuple[FloatArray, FloatArray]:
    """Patella pose (R_FP, p_F) seated tangentially at groove angle ``phi_deg``."""
    C, _ = _groove_point_param(phi_deg, geo)
    return _rot(math.pi / 2 - math.radians(phi_deg)), C


@dataclass(frozen=True, slots=True)
class ThreeBodyKnee:
    """A built three-body knee: ``linkage``, compiled ``model``, closed start ``q0`` (nq,),
    ``slack_lengths_m`` [m] (each ligament bundle by its set-up's rule, and 'patellar_ligament': its
    length in the closed start configuration), ``closure_residual``, tibial ``tibia_mass_kg`` [kg]
    and centroidal ``tibia_inertia_kg_m2`` [kg m^2], the ligament ``setup``."""

    linkage: lk.Linkage
    model: lk.Model
    q0: FloatArray
    start_flexion_deg: float
    slack_lengths_m: Mapping[str, float]
    geometry: PatellaGeometry
    closure_residual: float
    tibia_mass_kg: float = 4.0
    tibia_inertia_kg_m2: float = 0.1
    setup: E.LigamentSetup = E.DEFAULT_SETUP

    def __post_init__(self) -> None:
        self.q0.setflags(write=False)


def _p3(xy: tuple[float, float]) -> tuple[float, float, float]:
    return (float(xy[0]), float(xy[1]), 0.0)


def start_tibial_contact_u(setup: E.LigamentSetup, start_flexion_deg: float = 55.0) -> tuple[float, float]:
    """The start tibial contact abscissa [m] of a set-up by its rule (its fixed value, or the
    least-energy state of the two-body knee at ``start_flexion_deg``) and the all-slack range [m]
    there (0 for a fixed start).

    Raises
    ------
    linkage.ConvergenceError
        The least-energy state is not found.
    """
    if setup.start_tibial_contact_u_m is not None:
        return float(setup.start_tibial_contact_u_m), 0.0
    from .laxity import passive_state
    ps = passive_state(E.laxity_knee(setup, start_flexion_deg=start_flexion_deg), start_flexion_deg).raise_if_failed()
    return float(ps.contact_coordinates_m["tibial_contact_u"]), float(ps.free_slide_m)


def build_three_body_knee(*, quadriceps: object = None, hamstrings: object = None, gastrocnemius: object = None,
                          start_flexion_deg: float = 55.0, geometry: PatellaGeometry = PATELLA_GEOMETRY,
                          mass_kg: float = 4.0, inertia_kg_m2: float = 0.1, gravity: bool = False,
                          ligaments: E.LigamentSetup | None = None) -> ThreeBodyKnee:
    """Build the three-body knee (module docstring) with muscle force waveforms [N] (callables of
    t [s]; None: zero). ``ligaments``: an engin_2d set-up (default :data:`knee_models.engin_2d.DEFAULT_SETUP`):
    its bundles, slack lengths and start state (:func:`start_tibial_contact_u`); the patellar
    ligament is exactly slack in the closed start configuration.

    Raises
    ------
    linkage.ModelError / linkage.ClosureError
        Bad data, or the start configuration does not close.
    """
    geo = geometry
    setup = E.DEFAULT_SETUP if ligaments is None else ligaments
    th = -math.radians(start_flexion_deg)
    u_c, _ = start_tibial_contact_u(setup, start_flexion_deg)
    x_c, x0, y0 = E.contact_configuration(th, u_c)
    R_P, p_P = _patella_pose(geo.start_contact_angle_deg, geo)
    _, s_groove = _groove_point_param(geo.start_contact_angle_deg, geo)
    slack = dict(E.slack_lengths(setup, start_flexion_deg))
    # first pass: patellar ligament slack at the closed-form start guess (only the closure uses it)
    apex = p_P + R_P @ np.array(_p3(geo.apex_P))
    tub = E.tibia_point_world(geo.tuberosity_T, x0, y0, th)
    slack["patellar_ligament"] = float(np.linalg.norm(tub - apex))
    lin, model = _assemble(slack, geo, (x_c, u_c, s_groove), quadriceps, hamstrings, gastrocnemius, mass_kg,
                           inertia_kg_m2, gravity, setup)
    q_guess = lk.configuration_from_body_poses(
        model, {"tibia": (_rot(th), np.array([x0, y0, 0.0])), "patella": (R_P, p_P)},
        {TF_PAIR: np.array([x_c, u_c]), PF_PAIR: np.array([s_groove, 0.0])})
    res = lk.close_loops(model, q_guess).raise_if_failed()
    q0 = np.array(res.q)
    # second pass: the patellar ligament's slack length is its length in the CLOSED start
    # configuration (the closure moves the patella by ~0.1 mm from the guess)
    pos = lk.point_positions(model, q0)
    slack["patellar_ligament"] = float(np.linalg.norm(pos["tuberosity"] - pos["patella_apex"]))
    lin, model = _assemble(slack, geo, (x_c, u_c, s_groove), quadriceps, hamstrings, gastrocnemius, mass_kg,
                           inertia_kg_m2, gravity, setup)
    r = float(np.max(np.abs(lk.constraint_residual(model, q0)))) if model.nv else 0.0
    return ThreeBodyKnee(lin, model, q0, float(start_flexion_deg), slack, geo, r, float(mass_kg), float(inertia_kg_m2),
                         setup)


def _assemble(slack: Mapping[str, float], geo: PatellaGeometry, params: tuple[float, float, float],
              quadriceps: object, hamstrings: object, gastrocnemius: object, mass_kg: float,
              inertia_kg_m2: float, gravity: bool, setup: E.LigamentSetup) -> tuple[lk.Linkage, lk.Model]:
    """The linkage and compiled model with the given slack lengths [m]; ``params`` = start
    contact parameters (x_c, u_c, s_groove) [m] of the closed-form guess."""
    zero = lk.TabulatedLoad((0.0, 1.0), (0.0, 0.0))
    x_c, u_c, s_groove = params
    b = lk.LinkageBuilder("tumer_engin_three_body")
    b.add_body("femur", ground=True)
    b.add_body("tibia", mass=mass_kg, com=(0.0, 0.0, 0.0), inertia=[inertia_kg_m2] * 3)
    b.add_body("patella", mass=geo.patella_mass_kg, com=_p3(geo.patella_com_P), inertia=[geo.patella_inertia_kg_m2] * 3)
    b.add_joint(TF_JOINT, "planar", "femur", "tibia", frame1=lk.Pose.identity(), frame2=lk.Pose.identity())
    b.add_joint(PF_JOINT, "planar", "femur", "patella", frame1=lk.Pose.identity(), frame2=lk.Pose.identity())
    flip = lk.Pose(np.diag([1.0, -1.0, -1.0]), np.zeros(3))
    b.add_higher_pair(TF_PAIR, "femur", E.FEMUR_CURVE, "tibia", E.TIBIA_CURVE, frame1=flip,
                      params1=(x_c,), params2=(u_c,))
    b.add_higher_pair(PF_PAIR, "femur", PolynomialCurve(groove_coefficients(geo), outward=1), "patella",
                      PolynomialCurve((0.0, 0.0, -1.0 / (2.0 * geo.patella_radius_m)), outward=1),
                      frame1=lk.Pose(groove_frame(geo), np.zeros(3)), params1=(s_groove,), params2=(0.0,))
    b.add_point("tibia_com", "tibia", (0.0, 0.0, 0.0))
    b.add_point("quadriceps", "patella", _p3(geo.quadriceps_P))
    b.add_point("patella_apex", "patella", _p3(geo.apex_P))
    b.add_point("tuberosity", "tibia", _p3(geo.tuberosity_T))
    b.add_point("hamstrings", "tibia", _p3(geo.hamstrings_T))
    b.add_point("gastrocnemius", "tibia", _p3(geo.gastrocnemius_T))
    for L in setup.ligaments:
        b.add_point(f"{L.name}_femur", "femur", E.femur_point_world(L.femur_xy))
        b.add_point(f"{L.name}_tibia", "tibia", _p3(L.tibia_uv))
        b.add_element(lk.Ligament(L.name, f"{L.name}_femur", f"{L.name}_tibia", E.ligament_law(setup, L, slack[L.name])))
    b.add_element(lk.Ligament("patellar_ligament", "patella_apex", "tuberosity",
                              lk.ParabolicLinearLaw(geo.patellar_ligament_k_N, slack["patellar_ligament"],
                                                    transition_strain=geo.patellar_ligament_transition_strain)))
    b.add_element(lk.PointDamper("patellar_ligament_damper", "patella_apex", "tuberosity",
                                 geo.patellar_ligament_damping_Ns_per_m))
    b.add_element(lk.TimeForce("quadriceps", "quadriceps", quadriceps or zero, _p3(geo.quadriceps_direction_F)))  # type: ignore[arg-type]
    b.add_element(lk.TimeForce("hamstrings", "hamstrings", hamstrings or zero, _p3(geo.hamstrings_direction_F)))  # type: ignore[arg-type]
    b.add_element(lk.TimeForce("gastrocnemius", "gastrocnemius", gastrocnemius or zero, (0.0, 1.0, 0.0),  # type: ignore[arg-type]
                               frame="body"))
    if gravity:
        b.set_gravity((0.0, -9.81, 0.0))
    lin = b.build()
    return lin, lin.compile()


# ====================================================================== kicking run
#: Seed 000 section 3.5: quadriceps pulse 0.1 s, 2650 N; peak tibial angular acceleration ~360 rad/s^2.
#: The pulse's envelope is not printed; ours (:class:`linkage.DecayingSinePulse`) is stated here.
KICK_ENVELOPE = "A exp(-t / (t0 / 2)) sin(pi t / t0) on [0, t0] (ASSUMED: seed 000 prints only '0.1 s, 2650 N amplitude')"
#: Where the patellar ligament's stiffness comes from.
PATELLAR_LIGAMENT_SOURCE = ("Lenhart et al. 2015 knee (OpenSim-JAM lenhart2015.osim): patellar tendon 6 strands x "
                            "3000 N/strain, Blankevoort law, default transition strain 0.06")
KICK_QUADRICEPS_N = 2650.0
KICK_DURATION_S = 0.1
SEED_PEAK_ANGULAR_ACCELERATION = 360.0


#: Band limit [Hz] of :attr:`KickResult.filtered_peak_tibial_angular_acceleration_rad_s2`: above the
#: drive's own content (a 0.1 s exp-sine: fundamental 5 Hz, > 99 % of its energy below 50 Hz), so
#: that what it removes is the knee's ringing (the tibia sliding on the patellar ligament), not the
#: kick.
ACCELERATION_FILTER_CUTOFF_HZ = 50.0
#: A ligament counts as engaged once its tension exceeds this [N].
ENGAGEMENT_FORCE_N = 1.0


@dataclass(frozen=True, slots=True)
class TibialBalance:
    """The tibia's rotational balance at one state (all SI, angles positive = extending).

    ``alpha_rad_s2``: I alpha = sum of moments about the tibial mass centre of every force on the
    tibia (ligaments, patellar ligament + damper, muscles, TF contact normal force) divided by I;
    ``patellar_force_N``: patellar ligament + damper tension; ``moment_arm_contact_m``: signed
    perpendicular distance of the patellar-ligament line from the TF contact point;
    ``normal_offset_m``: s = z . (r_c x n), moment arm of the contact normal about the mass centre;
    ``alpha_quadriceps_rad_s2``: the acceleration the patellar-ligament force alone gives a tibia
    that slides freely on a frictionless contact (no ligament taut, velocity terms neglected):
    alpha = (M_PL,com - s n.F_PL) / (I + m s^2);
    ``alpha_hinge_rad_s2``: the same force on a tibia hinged at the contact point (no sliding, the
    brief's back-of-envelope): F_PL d_c / (I + m |r_c|^2)."""

    alpha_rad_s2: float
    patellar_force_N: float
    moment_arm_contact_m: float
    normal_offset_m: float
    alpha_quadriceps_rad_s2: float
    alpha_hinge_rad_s2: float


def tibial_balance(knee: ThreeBodyKnee, q: FloatArray, v: FloatArray, t: float, tibiofemoral_force_N: float,
                   model: lk.Model | None = None) -> TibialBalance:
    """Moment balance of the tibia at (q, v, t) [SI] with the TF normal force [N] (compressive
    positive; the frictionless contact pushes along the tibial plateau's normal). Independent of the
    integrator: uses only positions, element forces and the contact force (see :class:`TibialBalance`)."""
    m = knee.model if model is None else model
    I, mass = knee.tibia_inertia_kg_m2, knee.tibia_mass_kg
    R, p = lk.body_poses(m, q)["tibia"]
    u_c = float(lk.contact_parameters(m, q)[TF_PAIR][1][0])
    g_u, dg_u, _, _ = E.TIBIA_CURVE.derivatives(u_c)
    r_c = R @ np.array([u_c, g_u, 0.0])                                 # mass centre -> contact [m]
    n = R @ np.array([-dg_u, 1.0, 0.0])
    n /= np.linalg.norm(n)                                              # plateau normal, toward the femur
    ev = lk.evaluate_loads(m, q, v, t=float(t))
    W = ev.body_wrenches["tibia"]
    M_com = float(W[5] - np.cross(p, W[:3])[2]) + float(np.cross(r_c, -tibiofemoral_force_N * n)[2])
    pts = lk.point_positions(m, q, ["patella_apex", "tuberosity"])
    d = pts["patella_apex"] - pts["tuberosity"]
    e = d / np.linalg.norm(d)
    F = 0.0
    for x in ev.elements:
        if x.name in ("patellar_ligament", "patellar_ligament_damper"):
            assert not isinstance(x.force, tuple)       # two-point elements carry a scalar tension
            F += float(x.force)
    arm_c = float(np.cross(pts["tuberosity"] - (p + r_c), e)[2])
    s = float(np.cross(r_c, n)[2])
    M_pl = float(np.cross(pts["tuberosity"] - p, F * e)[2])
    a_q = (M_pl - s * float(n @ (F * e))) / (I + mass * s * s)
    a_h = F * arm_c / (I + mass * float(r_c @ r_c))
    return TibialBalance(M_com / I, F, arm_c, s, a_q, a_h)


@dataclass(frozen=True, slots=True)
class KickResult(StatusMixin):
    """The kicking run. Series shape (n,) (read-only): ``t_s`` [s], ``flexion_deg`` [deg],
    ``tibiofemoral_force_N``, ``patellofemoral_force_N`` [N] (compressive positive, 0 while open),
    ``patellar_ligament_force_N`` [N] (elastic tension), ``quadriceps_force_N`` [N],
    ``ligament_forces_N`` (bundle -> (n,) [N]), and, all positive = extending [rad/s^2]:

    * ``tibial_angular_acceleration_rad_s2``: d omega / dt of the simulated angular velocity
      (central differences between output samples, event instants de-duplicated);
    * ``tibial_angular_acceleration_balance_rad_s2``: the same from the tibia's moment balance at
      each sample (:func:`tibial_balance`, no differentiation);
    * ``hinge_equivalent_acceleration_rad_s2``: patellar-ligament force x its moment arm about the
      TF contact point / (I + m r_c^2): what the quadriceps alone would give a tibia hinged at the
      contact (``patellar_moment_arm_m`` [m] is that arm).

    Scalars: ``peak_tibial_angular_acceleration_rad_s2`` (raw: max |d omega / dt|, at
    ``peak_time_s``); ``first_ligament_engagement_s`` and
    ``first_engaged_ligament`` (first tension > :data:`ENGAGEMENT_FORCE_N`; None if none engages);
    ``quadriceps_phase_peak_tibial_angular_acceleration_rad_s2``: max |d omega / dt| for t before
    that engagement (the quadriceps-driven phase; the whole run if none engages);
    ``quadriceps_phase_peak_hinge_equivalent_rad_s2``: max of the hinge-equivalent acceleration in
    that phase (the quantity of the seed's kind: quadriceps moment / inertia about the knee);
    ``filtered_peak_tibial_angular_acceleration_rad_s2``: the band-limited peak, max |alpha| after a
    zero-phase 2nd-order Butterworth low-pass at :data:`ACCELERATION_FILTER_CUTOFF_HZ`; peak forces,
    ``peak_group_forces_N`` (group -> peak summed tension [N]), ``min_flexion_deg``,
    ``patellofemoral_above_tibiofemoral_share`` (fraction of samples with PF > TF), events, status."""

    t_s: FloatArray
    flexion_deg: FloatArray
    tibiofemoral_force_N: FloatArray
    patellofemoral_force_N: FloatArray
    patellar_ligament_force_N: FloatArray
    quadriceps_force_N: FloatArray
    tibial_angular_acceleration_rad_s2: FloatArray
    peak_tibial_angular_acceleration_rad_s2: float
    peak_tibiofemoral_force_N: float
    peak_patellofemoral_force_N: float
    min_flexion_deg: float
    events: tuple[lk.ContactEvent, ...]
    dt_s: float
    wall_time_s: float
    max_closure_residual: float
    status: lk.SolverStatus
    message: str = ""
    ligament_forces_N: Mapping[str, FloatArray] = field(default_factory=dict)
    tibial_angular_acceleration_balance_rad_s2: FloatArray = field(default_factory=lambda: np.zeros(0))
    hinge_equivalent_acceleration_rad_s2: FloatArray = field(default_factory=lambda: np.zeros(0))
    patellar_moment_arm_m: FloatArray = field(default_factory=lambda: np.zeros(0))
    peak_time_s: float = float("nan")
    first_ligament_engagement_s: float | None = None
    first_engaged_ligament: str | None = None
    ligament_setup: str = ""
    quadriceps_phase_peak_tibial_angular_acceleration_rad_s2: float | None = None
    quadriceps_phase_peak_hinge_equivalent_rad_s2: float | None = None
    filtered_peak_tibial_angular_acceleration_rad_s2: float = float("nan")
    patellofemoral_above_tibiofemoral_share: float = float("nan")
    ligament_groups: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    patellar_ligament_k_N: float = float("nan")
    simulation: lk.SimulationResult | None = field(default=None, repr=False, compare=False)  # the run (linkage.view)

    def __post_init__(self) -> None:
        for a in (self.t_s, self.flexion_deg, self.tibiofemoral_force_N, self.patellofemoral_force_N,
                  self.patellar_ligament_force_N, self.quadriceps_force_N, self.tibial_angular_acceleration_rad_s2,
                  self.tibial_angular_acceleration_balance_rad_s2, self.hinge_equivalent_acceleration_rad_s2,
                  self.patellar_moment_arm_m, *self.ligament_forces_N.values()):
            a.setflags(write=False)
        object.__setattr__(self, "ligament_forces_N", MappingProxyType(dict(self.ligament_forces_N)))

    @property
    def peak_group_forces_N(self) -> dict[str, float]:
        """Peak summed tension [N] of each ligament group."""
        return {g: float(np.max(np.sum([self.ligament_forces_N[b] for b in bs], axis=0))) if self.t_s.size else 0.0
                for g, bs in self.ligament_groups.items()}

    def summary(self) -> dict[str, object]:
        """JSON-ready peaks (the keys of ``arthrolab knee kick --json``): the raw and the
        band-limited peak tibial angular acceleration (with the band limit), the quadriceps envelope
        assumed and the patellar ligament's stiffness with its source."""
        return {"peak_tibial_angular_acceleration_rad_s2": self.peak_tibial_angular_acceleration_rad_s2,
                "raw_peak_tibial_angular_acceleration_rad_s2": self.peak_tibial_angular_acceleration_rad_s2,
                "band_limited_peak_tibial_angular_acceleration_rad_s2":
                    self.filtered_peak_tibial_angular_acceleration_rad_s2
                    if np.isfinite(self.filtered_peak_tibial_angular_acceleration_rad_s2) else None,
                "band_limit_Hz": ACCELERATION_FILTER_CUTOFF_HZ,
                "quadriceps_envelope": KICK_ENVELOPE,
                "patellar_ligament_k_N": self.patellar_ligament_k_N,
                "patellar_ligament_k_source": PATELLAR_LIGAMENT_SOURCE,
                "peak_group_forces_N": self.peak_group_forces_N,
                "peak_tibiofemoral_force_N": self.peak_tibiofemoral_force_N,
                "peak_patellofemoral_force_N": self.peak_patellofemoral_force_N,
                "min_flexion_deg": self.min_flexion_deg,
                "ligament_setup": self.ligament_setup,
                "seed_peak_tibial_angular_acceleration_rad_s2": SEED_PEAK_ANGULAR_ACCELERATION,
                "peak_time_s": self.peak_time_s,
                "first_ligament_engagement_s": self.first_ligament_engagement_s,
                "first_engaged_ligament": self.first_engaged_ligament,
                "quadriceps_phase_peak_tibial_angular_acceleration_rad_s2":
                    self.quadriceps_phase_peak_tibial_angular_acceleration_rad_s2,
                "quadriceps_phase_peak_hinge_equivalent_rad_s2": self.quadriceps_phase_peak_hinge_equivalent_rad_s2,
                "filtered_peak_tibial_angular_acceleration_rad_s2":   # None: run too short to filter
                    self.filtered_peak_tibial_angular_acceleration_rad_s2
                    if np.isfinite(self.filtered_peak_tibial_angular_acceleration_rad_s2) else None,
                "acceleration_filter_cutoff_Hz": ACCELERATION_FILTER_CUTOFF_HZ,
                "peak_ligament_forces_N": {k: float(np.max(v)) if v.size else 0.0
                                           for k, v in self.ligament_forces_N.items()},
                "patellofemoral_above_tibiofemoral_share": self.patellofemoral_above_tibiofemoral_share,
                "events": [{"t_s": e.t, "pair": e.pair, "kind": e.kind} for e in self.events],
                "dt_s": self.dt_s, "wall_time_s": self.wall_time_s,
                "max_closure_residual": self.max_closure_residual,
                "status": self.status.value, "message": self.message}


def _lowpass_peak(t: FloatArray, y: FloatArray, cutoff_hz: float) -> float:
    """max |y| after a zero-phase 2nd-order Butterworth low-pass at ``cutoff_hz`` [Hz] (resampled
    on a uniform grid of the median step; NaN if too short or the cut-off is above Nyquist)."""
    from scipy.signal import butter, filtfilt
    keep = np.concatenate(([True], np.diff(t) > 0))
    t, y = t[keep], y[keep]
    if t.size < 16:
        return float("nan")
    h = float(np.median(np.diff(t)))
    if cutoff_hz >= 0.5 / h:
        return float("nan")
    tu = np.arange(t[0], t[-1] + 0.5 * h, h)
    b, a = butter(2, cutoff_hz * 2.0 * h)
    return float(np.max(np.abs(filtfilt(b, a, np.interp(tu, t, y)))))


def kick(*, amplitude_N: float = KICK_QUADRICEPS_N, duration_s: float = KICK_DURATION_S, t_end_s: float | None = None,
         dt_s: float = 1e-4, method: str = "mde", integrator: str = "rk4", start_flexion_deg: float = 55.0,
         geometry: PatellaGeometry = PATELLA_GEOMETRY, gravity: bool = False,
         ligaments: E.LigamentSetup | None = None, backend: str = "auto") -> KickResult:
    """Seed 000 section 3.5 kicking run: quadriceps exp-sine pulse ``amplitude_N`` [N] of
    ``duration_s`` [s] from rest at ``start_flexion_deg`` [deg]; run ``t_end_s`` (default the
    pulse). Both contacts unilateral. ``ligaments``: see :func:`build_three_body_knee`; ``backend``:
    see :func:`linkage.simulate`. See
    :class:`KickResult` for what is reported.

    Raises
    ------
    linkage.ModelError
        Non-positive amplitude / duration / step.
    """
    if not (amplitude_N > 0 and duration_s > 0 and dt_s > 0):
        raise lk.ModelError("kick: amplitude, duration and dt must be positive")
    wave = lk.DecayingSinePulse(float(amplitude_N), float(duration_s))
    knee = build_three_body_knee(quadriceps=wave, start_flexion_deg=start_flexion_deg, geometry=geometry,
                                 gravity=gravity, ligaments=ligaments)
    opts = lk.SimulationOptions(method=method, integrator=integrator, unilateral=(TF_PAIR, PF_PAIR), restitution=0.0,
                                release_force=E.RELEASE_FORCE_N, engage_penetration=E.ENGAGE_PENETRATION_M)
    t_end = duration_s if t_end_s is None else t_end_s
    res = lk.simulate(knee.model, knee.q0, None, t_end, dt_s, opts, backend=backend)
    model = res.model if res.model is not None else knee.model
    names = lk.coordinate_names(model)
    i_th = names.index(E.THETA)
    t = np.array(res.t)
    n = t.size
    flex = np.array([-math.degrees(float(lk.joint_values(model, q)[TF_JOINT][2])) for q in res.q])
    w = np.array([float(v[i_th]) for v in res.v])
    keep = np.concatenate(([True], np.diff(t) > 0))          # event instants repeat a time
    acc = np.interp(t, t[keep], np.gradient(w[keep], t[keep])) if keep.sum() > 2 else np.zeros(n)
    N_tf = np.array(res.contact_forces[TF_PAIR], dtype=float)
    N_pf = np.array(res.contact_forces[PF_PAIR], dtype=float)
    pl = np.array(res.element_forces["patellar_ligament"], dtype=float)       # as recorded by the run
    ligs = {name: np.array(res.element_forces[name], dtype=float) for name in knee.setup.ligament_names}
    bal = np.empty(n)
    hinge = np.empty(n)
    arm = np.empty(n)
    for k, (tk, q, v) in enumerate(zip(t, res.q, res.v)):
        tb = tibial_balance(knee, q, v, float(tk), float(N_tf[k]), model)
        bal[k], hinge[k], arm[k] = tb.alpha_rad_s2, tb.alpha_hinge_rad_s2, tb.moment_arm_contact_m
    quad = np.array([wave(float(x)) for x in t])
    k_peak = int(np.argmax(np.abs(acc)))
    engaged = {name: int(np.argmax(f > ENGAGEMENT_FORCE_N)) for name, f in ligs.items() if np.any(f > ENGAGEMENT_FORCE_N)}
    first = min(engaged, key=lambda x: engaged[x]) if engaged else None
    t_eng = float(t[engaged[first]]) if first is not None else None
    phase = t < t_eng if t_eng is not None else np.ones(n, dtype=bool)
    # no quadriceps-only phase when a ligament is taut from the start (the 1993 set's cruciates)
    q_peak = float(np.max(np.abs(acc[phase]))) if np.count_nonzero(phase) >= 2 else None
    q_hinge = float(np.max(hinge[phase])) if np.count_nonzero(phase) >= 2 else None
    status, message = res.status, res.message
    if status is lk.SolverStatus.CONVERGED and t[-1] < t_end - 1e-9:
        status, message = lk.SolverStatus.MAX_ITER, f"run stopped at t = {t[-1]:.6g} s before {t_end:.6g} s"
    return KickResult(t, flex, N_tf, N_pf, pl, quad, acc, float(np.abs(acc[k_peak])), float(np.max(N_tf)),
                      float(np.max(N_pf)), float(np.min(flex)), tuple(res.events), float(dt_s), float(res.wall_time_s),
                      float(res.max_closure_residual), status, message,
                      ligament_forces_N=ligs, tibial_angular_acceleration_balance_rad_s2=bal,
                      hinge_equivalent_acceleration_rad_s2=hinge, patellar_moment_arm_m=arm,
                      peak_time_s=float(t[k_peak]), first_ligament_engagement_s=t_eng, first_engaged_ligament=first,
                      ligament_setup=knee.setup.name,
                      quadriceps_phase_peak_tibial_angular_acceleration_rad_s2=q_peak,
                      quadriceps_phase_peak_hinge_equivalent_rad_s2=q_hinge,
                      filtered_peak_tibial_angular_acceleration_rad_s2=_lowpass_peak(t, acc, ACCELERATION_FILTER_CUTOFF_HZ),
                      patellofemoral_above_tibiofemoral_share=float(np.mean(N_pf > N_tf)),
                      ligament_groups=knee.setup.groups, patellar_ligament_k_N=geometry.patellar_ligament_k_N,
                      simulation=res)
