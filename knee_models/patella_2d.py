"""The three-body knee of Tumer & Engin (seed 000 section 3.5), as data and a builder on
:mod:`linkage`; every solution comes from :func:`linkage.simulate` / :func:`linkage.close_loops`.

Bodies: femur fixed (frame F of :mod:`knee_models.engin_2d`: x anterior, y proximal, origin at the
epicondyle mid-point); tibia (m = 4 kg, I = 0.1 kg m^2, planar joint ``"TF"``) and patella (planar
joint ``"PF"``). Higher pairs: ``"TF_contact"`` (femoral quartic on tibial quadratic, exactly as in
engin_2d) and ``"PF_contact"`` (patellar articular curve on the femoral groove). Both contacts are
unilateral (default perfectly plastic re-contact). Forces: patellar ligament (a stiff tension-only
ligament, patella apex to tibial tuberosity), quadriceps (time force on the patellar base along the
femoral long axis), hamstrings and gastrocnemius (time forces on the tibia, zero in the kicking
run, as in the seed's "activation of the quadriceps femoris muscle group"), ACL, PCL, MCL, LCL
(Wismans parabolic-linear law, eps_b = 0.03, seed 000 section 3.5).

Geometry: the patella and groove geometry is NOT printed in any seed. Everything in
:data:`PATELLA_GEOMETRY` is OUR documented, plausible choice:

* groove: circle of radius 3.9 cm about the epicondyle mid-point (seed 004's patella description),
  written as a degree-8 polynomial (least-squares fit over +-70 deg, error < 0.04 mm) in a groove frame whose y axis
  points outward at 20 deg distal of anterior (a circle is not a graph over the whole arc);
* patellar articular ridge: convex parabola y = -x^2 / (2 R_P), R_P = 4 cm, in the patella frame P
  (origin at the articular centre, y_P toward the femur, x_P toward the patellar BASE: a right-handed
  frame; the seed's p axis points to the apex, i.e. -x_P here); patella 4.4 cm long, 2 cm thick,
  m = 0.1 kg, I = 2e-5 kg m^2 (a 4.5 x 2 cm plate);
* quadriceps at the base (x_P, y_P) = (+0.022, -0.010) m, patellar ligament at the apex
  (-0.020, -0.010) m, tibial tuberosity (u, v) = (0.030, 0.105) m (4.3 cm below the plateau, 3 cm
  anterior of the tibial axis); the patellar ligament's slack length is its length at the start
  (55 deg, patellar contact 40 deg distal of anterior on the groove: a 4.9 cm ligament, seed 004's
  minimum wrap distance 2.2 cm is respected: the ligament line stays > 2.2 cm from the origin);
  stiffness k = 1e5 N per unit strain (about 2e6 N/m), transition strain 0.01, damper 100 N s/m
  (numerical: the 0.1 kg patella on a 2e6 N/m ligament rings at ~700 Hz otherwise);
* ligaments: the section 1.4 attachments of engin_2d, Wismans law, each ligament exactly slack at the
  55 deg start (the 1993 set's full-extension slack lengths put the PCL at ~50 % strain at 55 deg,
  see engin_2d; so this start state is OUR choice, as for the 1983 set).

Kicking run (seed 000): quadriceps force an exponentially decaying sinusoidal pulse (the envelope
of :class:`linkage.DecayingSinePulse`, assumed: knee_parameters.md section 1.5) of 0.1 s and
2650 N, from rest at 55 deg flexion. Results and their comparison with the seed (peak tibial
angular acceleration ~360 rad/s^2; patello-femoral force above the tibio-femoral one) are in
:func:`kick` and the issue note.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.surfaces import PolynomialCurve

from . import engin_2d as E

FloatArray = NDArray[np.float64]

TF_PAIR = E.PAIR
PF_PAIR = "PF_contact"
TF_JOINT = E.JOINT
PF_JOINT = "PF"


@dataclass(frozen=True, slots=True)
class PatellaGeometry:
    """Our documented patello-femoral geometry (module docstring); lengths [m], angles [deg]."""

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
    patellar_ligament_k_N: float = 1.0e5
    patellar_ligament_transition_strain: float = 0.01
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
    ``slack_lengths_m`` (ACL..LCL and 'patellar_ligament'), ``closure_residual``."""

    linkage: lk.Linkage
    model: lk.Model
    q0: FloatArray
    start_flexion_deg: float
    slack_lengths_m: Mapping[str, float]
    geometry: PatellaGeometry
    closure_residual: float

    def __post_init__(self) -> None:
        self.q0.setflags(write=False)


def _p3(xy: tuple[float, float]) -> tuple[float, float, float]:
    return (float(xy[0]), float(xy[1]), 0.0)


def build_three_body_knee(*, quadriceps: object = None, hamstrings: object = None, gastrocnemius: object = None,
                          start_flexion_deg: float = 55.0, geometry: PatellaGeometry = PATELLA_GEOMETRY,
                          mass_kg: float = 4.0, inertia_kg_m2: float = 0.1, gravity: bool = False) -> ThreeBodyKnee:
    """Build the three-body knee (module docstring) with muscle force waveforms [N] (callables of
    t [s]; None: zero).

    Raises
    ------
    linkage.ModelError / linkage.ClosureError
        Bad data, or the start configuration does not close.
    """
    geo = geometry
    zero = lk.TabulatedLoad((0.0, 1.0), (0.0, 0.0))
    th = -math.radians(start_flexion_deg)
    u_c = E.U_C_PLATEAU_BOTTOM_M
    x_c, x0, y0 = E.contact_configuration(th, u_c)
    R_P, p_P = _patella_pose(geo.start_contact_angle_deg, geo)
    _, s_groove = _groove_point_param(geo.start_contact_angle_deg, geo)
    # slack lengths at the start configuration
    lig_len = E.ligament_lengths_at(E.ENGIN_MOEINZADEH_1983, start_flexion_deg, u_c)
    apex = p_P + R_P @ np.array(_p3(geo.apex_P))
    tub = E._tibia_world(geo.tuberosity_T, x0, y0, th)
    L_pt = float(np.linalg.norm(tub - apex))
    slack = dict(lig_len, patellar_ligament=L_pt)

    b = lk.LinkageBuilder("tumer_engin_three_body")
    b.add_body("femur", ground=True)
    b.add_body("tibia", mass=mass_kg, com=(0.0, 0.0, 0.0), inertia=[inertia_kg_m2] * 3)
    b.add_body("patella", mass=geo.patella_mass_kg, com=_p3(geo.patella_com_P), inertia=[geo.patella_inertia_kg_m2] * 3)
    b.add_joint(TF_JOINT, "planar", "femur", "tibia", frame1=lk.Pose.identity(), frame2=lk.Pose.identity())
    b.add_joint(PF_JOINT, "planar", "femur", "patella", frame1=lk.Pose.identity(), frame2=lk.Pose.identity())
    flip = lk.Pose(np.diag([1.0, -1.0, -1.0]), np.zeros(3))
    b.add_higher_pair(TF_PAIR, "femur", PolynomialCurve(E.FEMUR_COEFFS, outward=1), "tibia",
                      PolynomialCurve(E.TIBIA_COEFFS, outward=1), frame1=flip,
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
    for L in E.SCHUTTE_2D_LIGAMENTS:
        b.add_point(f"{L.name}_femur", "femur", E._femur_world(L.femur_xy))
        b.add_point(f"{L.name}_tibia", "tibia", _p3(L.tibia_uv))
        b.add_element(lk.Ligament(L.name, f"{L.name}_femur", f"{L.name}_tibia",
                                  lk.ParabolicLinearLaw(L.k_N, slack[L.name], transition_strain=0.03)))
    b.add_element(lk.Ligament("patellar_ligament", "patella_apex", "tuberosity",
                              lk.ParabolicLinearLaw(geo.patellar_ligament_k_N, L_pt,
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
    model = lin.compile()
    q_guess = lk.configuration_from_body_poses(
        model, {"tibia": (_rot(th), np.array([x0, y0, 0.0])), "patella": (R_P, p_P)},
        {TF_PAIR: np.array([x_c, u_c]), PF_PAIR: np.array([s_groove, 0.0])})
    res = lk.close_loops(model, q_guess).raise_if_failed()
    r = float(np.max(np.abs(res.residual))) if res.residual.size else 0.0
    return ThreeBodyKnee(lin, model, np.array(res.q), float(start_flexion_deg), slack, geo, r)


# ====================================================================== kicking run
#: Seed 000 section 3.5: quadriceps pulse 0.1 s, 2650 N; peak tibial angular acceleration ~360 rad/s^2.
KICK_QUADRICEPS_N = 2650.0
KICK_DURATION_S = 0.1
SEED_PEAK_ANGULAR_ACCELERATION = 360.0


@dataclass(frozen=True, slots=True)
class KickResult:
    """The kicking run. Series shape (n,): ``t_s``, ``flexion_deg``, ``tibiofemoral_force_N``,
    ``patellofemoral_force_N`` (compressive positive, 0 while open), ``patellar_ligament_force_N``,
    ``quadriceps_force_N``, ``tibial_angular_acceleration_rad_s2`` (d^2 theta / dt^2, positive =
    extending); peaks; ``open_intervals`` per pair [(t_open, t_close | None)]; status etc."""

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

    def __post_init__(self) -> None:
        for a in (self.t_s, self.flexion_deg, self.tibiofemoral_force_N, self.patellofemoral_force_N,
                  self.patellar_ligament_force_N, self.quadriceps_force_N, self.tibial_angular_acceleration_rad_s2):
            a.setflags(write=False)

    @property
    def converged(self) -> bool:
        return self.status is lk.SolverStatus.CONVERGED

    def summary(self) -> dict[str, object]:
        """JSON-ready peaks (the keys of ``arthrolab knee kick --json``)."""
        return {"peak_tibial_angular_acceleration_rad_s2": self.peak_tibial_angular_acceleration_rad_s2,
                "peak_tibiofemoral_force_N": self.peak_tibiofemoral_force_N,
                "peak_patellofemoral_force_N": self.peak_patellofemoral_force_N,
                "min_flexion_deg": self.min_flexion_deg,
                "seed_peak_tibial_angular_acceleration_rad_s2": SEED_PEAK_ANGULAR_ACCELERATION,
                "events": [{"t_s": e.t, "pair": e.pair, "kind": e.kind} for e in self.events],
                "dt_s": self.dt_s, "wall_time_s": self.wall_time_s,
                "max_closure_residual": self.max_closure_residual,
                "status": self.status.value, "message": self.message}


def kick(*, amplitude_N: float = KICK_QUADRICEPS_N, duration_s: float = KICK_DURATION_S, t_end_s: float | None = None,
         dt_s: float = 1e-4, method: str = "mde", integrator: str = "rk4", start_flexion_deg: float = 55.0,
         geometry: PatellaGeometry = PATELLA_GEOMETRY, gravity: bool = False) -> KickResult:
    """Seed 000 section 3.5 kicking run: quadriceps exp-sine pulse ``amplitude_N`` [N] of
    ``duration_s`` [s] from rest at ``start_flexion_deg`` [deg]; run ``t_end_s`` (default the
    pulse). Both contacts unilateral.

    Raises
    ------
    linkage.ModelError
        Non-positive amplitude / duration / step.
    """
    if not (amplitude_N > 0 and duration_s > 0 and dt_s > 0):
        raise lk.ModelError("kick: amplitude, duration and dt must be positive")
    wave = lk.DecayingSinePulse(float(amplitude_N), float(duration_s))
    knee = build_three_body_knee(quadriceps=wave, start_flexion_deg=start_flexion_deg, geometry=geometry,
                                 gravity=gravity)
    opts = lk.SimulationOptions(method=method, integrator=integrator, unilateral=(TF_PAIR, PF_PAIR), restitution=0.0)
    t_end = duration_s if t_end_s is None else t_end_s
    res = lk.simulate(knee.model, knee.q0, None, t_end, dt_s, opts)
    model = res.model if res.model is not None else knee.model
    names = lk.coordinate_names(model)
    i_th = names.index(E.THETA)
    t = np.array(res.t)
    n = t.size
    flex = np.array([-math.degrees(float(lk.joint_values(model, q)[TF_JOINT][2])) for q in res.q])
    w = np.array([float(v[i_th]) for v in res.v])
    keep = np.concatenate(([True], np.diff(t) > 0))          # event instants repeat a time
    acc = np.interp(t, t[keep], np.gradient(w[keep], t[keep])) if keep.sum() > 2 else np.zeros(n)
    pl = np.empty(n)
    for k, (tk, q, v) in enumerate(zip(t, res.q, res.v)):
        for e in lk.evaluate_loads(model, q, v, wrenches=False, t=float(tk)).elements:
            if e.name == "patellar_ligament":
                pl[k] = float(e.force)          # type: ignore[arg-type]
    quad = np.array([wave(float(x)) for x in t])
    N_tf = np.array(res.contact_forces[TF_PAIR], dtype=float)
    N_pf = np.array(res.contact_forces[PF_PAIR], dtype=float)
    status, message = res.status, res.message
    if status is lk.SolverStatus.CONVERGED and t[-1] < t_end - 1e-9:
        status, message = lk.SolverStatus.MAX_ITER, f"run stopped at t = {t[-1]:.6g} s before {t_end:.6g} s"
    return KickResult(t, flex, N_tf, N_pf, pl, quad, acc, float(np.max(np.abs(acc))), float(np.max(N_tf)),
                      float(np.max(N_pf)), float(np.min(flex)), tuple(res.events), float(dt_s), float(res.wall_time_s),
                      float(res.max_closure_residual), status, message)


def plot_kick(r: KickResult, path: str) -> str:
    """Contact forces vs time (flexion marked) and vs flexion (cf. seed 000 Fig 3.17); PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    ax[0].plot(1e3 * r.t_s, r.tibiofemoral_force_N, label="tibio-femoral")
    ax[0].plot(1e3 * r.t_s, r.patellofemoral_force_N, label="patello-femoral")
    ax[0].plot(1e3 * r.t_s, r.quadriceps_force_N, ":", label="quadriceps")
    for k in np.linspace(0, r.t_s.size - 1, 6).astype(int):
        ax[0].annotate(f"({r.flexion_deg[k]:.0f})", (1e3 * r.t_s[k], r.patellofemoral_force_N[k]), fontsize=7)
    ax[0].set(xlabel="time [ms]", ylabel="force [N]", title="kick: contact forces (flexion deg)")
    ax[0].legend()
    ax[1].plot(r.flexion_deg, r.tibiofemoral_force_N, label="tibio-femoral")
    ax[1].plot(r.flexion_deg, r.patellofemoral_force_N, label="patello-femoral")
    ax[1].set(xlabel="flexion [deg]", ylabel="force [N]")
    ax[1].invert_xaxis()
    ax[1].legend()
    ax[2].plot(1e3 * r.t_s, r.tibial_angular_acceleration_rad_s2)
    ax[2].axhline(SEED_PEAK_ANGULAR_ACCELERATION, ls="--", c="k", lw=0.8)
    ax[2].set(xlabel="time [ms]", ylabel="tibial angular acceleration [rad/s^2]", title="seed peak ~360 (dashed)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
