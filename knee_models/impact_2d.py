"""Impact on the 2D knee of :mod:`knee_models.engin_2d` (seed 000 section 3.4, Figs 3.9-3.15):
classical impact theory (geometry frozen, ligaments carry no impulse) and finite-duration pulses
that tend to it.

The knee is placed at the given flexion on its set-up's passive path (the least-energy state of
the unloaded tibia, :func:`knee_models.laxity.passive_state`) unless a tibial contact abscissa is
given. Classical theory holds the contact bilateral (seed 000 eq 3.49); when that contact impulse
comes out tensile the joint would in fact separate, which :class:`ImpactRatio` flags and answers
with the unilateral result too (the contact released: no impulse). Finite-duration runs are
unilateral by default and report the least and largest contact force and the time the joint was
open.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.results import StatusMixin

from .engin_2d import (DEFAULT_SETUP, PAIR, THETA, X_C, EnginKnee, LigamentSetup, build_knee, laxity_knee,
                       simulation_options, start_configuration)

FloatArray = NDArray[np.float64]

#: Seed 000 section 3.4: impulse 0.25 m below the leg's mass centre, m = 4 kg, I = 0.1 kg m^2.
IMPACT_OFFSET_M = 0.25
#: Seed 000 Fig 3.10 (at 35 deg): the classical contact impulse peaks at beta = 80 deg and is
#: compressive at beta = 0 (tensile at 180).
SEED_PEAK_BETA_DEG = 80.0


def impulse_direction_body(beta_deg: float) -> FloatArray:
    """Unit impulse direction in tibial axes: beta = 0 posterior (-u), 90 proximal (+v, toward the
    femur), 180 anterior (+u) (seed 000 Fig 3.10; the sense of beta is ASSUMED: not printed)."""
    b = math.radians(beta_deg)
    return np.array([-math.cos(b), math.sin(b), 0.0])


def passive_tibial_contact_u(flexion_deg: float, setup: LigamentSetup | None = None) -> float:
    """Tibial contact abscissa [m] of the set-up's passive (least-energy) state at ``flexion_deg``
    [deg] (:func:`knee_models.laxity.passive_state`).

    Raises
    ------
    linkage.ConvergenceError
        The passive state is not found.
    """
    from .laxity import passive_state
    ps = passive_state(laxity_knee(DEFAULT_SETUP if setup is None else setup), flexion_deg).raise_if_failed()
    return float(ps.contact_coordinates_m["tibial_contact_u"])


@dataclass(frozen=True, slots=True)
class ImpactRatio(StatusMixin):
    """Classical contact impulse over the external impulse at ``flexion_deg`` for an impulse at
    ``beta_deg`` (see :func:`impulse_direction_body`), ``offset_m`` below the mass centre, with the
    tibial contact at ``tibial_contact_u_m`` [m] (``contact_path`` says where it came from).

    ``contact_impulse_ratio``: the bilateral (classical, seed 000) ratio, compressive positive;
    ``tensile``: it is negative, i.e. the joint would separate; ``unilateral_contact_impulse_ratio``:
    the ratio with a contact that can only push (0 when it is released); ``delta_theta_dot_rad_s``
    / ``unilateral_delta_theta_dot_rad_s``: the change of dtheta/dt [rad/s] per unit impulse
    (theta = -flexion); ``residual``; ``status``."""

    setup: str
    flexion_deg: float
    beta_deg: float
    tibial_contact_u_m: float
    contact_path: str
    contact_impulse_ratio: float
    tensile: bool
    unilateral_contact_impulse_ratio: float
    delta_theta_dot_rad_s: float
    unilateral_delta_theta_dot_rad_s: float
    residual: float
    status: lk.SolverStatus
    message: str = ""


def _placed(setup: LigamentSetup, flexion_deg: float, u_c_m: float | None, *, offset_m: float, mass_kg: float,
            inertia_kg_m2: float) -> tuple[EnginKnee, FloatArray, float, str]:
    if u_c_m is None:
        u_c_m, path = passive_tibial_contact_u(flexion_deg, setup), "passive"
    else:
        path = "given"
    knee = build_knee(setup, mass_kg=mass_kg, inertia_kg_m2=inertia_kg_m2, impact_offset_m=offset_m)
    q, _ = start_configuration(knee.model, flexion_deg, u_c_m)
    return knee, q, float(u_c_m), path


def _world_direction(flexion_deg: float, beta_deg: float) -> FloatArray:
    th = -math.radians(flexion_deg)
    R = np.array([[math.cos(th), -math.sin(th), 0.0], [math.sin(th), math.cos(th), 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(R @ impulse_direction_body(beta_deg), dtype=float)


def impact_ratios(flexion_deg: float, betas_deg: Sequence[float], *, setup: LigamentSetup | None = None,
                  offset_m: float = IMPACT_OFFSET_M, mass_kg: float = 4.0, inertia_kg_m2: float = 0.1,
                  u_c_m: float | None = None) -> tuple[ImpactRatio, ...]:
    """:class:`ImpactRatio` for each impulse direction ``betas_deg`` [deg] at one flexion [deg]
    (seed 000 Figs 3.9-3.10, by :func:`linkage.impact`); the tibial contact on the set-up's passive
    path unless ``u_c_m`` [m] is given.

    Raises
    ------
    linkage.ModelError / linkage.ClosureError / linkage.ConvergenceError
        The configuration cannot be built, or its passive state not found.
    """
    setup = DEFAULT_SETUP if setup is None else setup
    knee, q, u, path = _placed(setup, flexion_deg, u_c_m, offset_m=offset_m, mass_kg=mass_kg,
                               inertia_kg_m2=inertia_kg_m2)
    i_th = lk.coordinate_names(knee.model).index(THETA)
    out = []
    for beta in betas_deg:
        P = _world_direction(flexion_deg, float(beta))
        imp = [lk.Impulse("impact_point", (float(P[0]), float(P[1]), 0.0))]
        bil = lk.impact(knee.model, q, np.zeros(knee.model.nv), imp)
        uni = lk.impact(knee.model, q, np.zeros(knee.model.nv), imp, unilateral=(PAIR,))
        ratio = float(bil.contact_impulses[PAIR])
        msg = "tensile: the joint would separate (the unilateral contact opens)" if ratio < 0 else ""
        out.append(ImpactRatio(setup.name, float(flexion_deg), float(beta), u, path, ratio, ratio < 0,
                               float(uni.contact_impulses[PAIR]), float(bil.delta_v[i_th]), float(uni.delta_v[i_th]),
                               max(bil.residual, uni.residual), lk.SolverStatus.CONVERGED, msg))
    return tuple(out)


def impact_ratio(flexion_deg: float, beta_deg: float = 0.0, *, setup: LigamentSetup | None = None,
                 offset_m: float = IMPACT_OFFSET_M, mass_kg: float = 4.0, inertia_kg_m2: float = 0.1,
                 u_c_m: float | None = None) -> ImpactRatio:
    """One :class:`ImpactRatio` (see :func:`impact_ratios`)."""
    return impact_ratios(flexion_deg, (beta_deg,), setup=setup, offset_m=offset_m, mass_kg=mass_kg,
                         inertia_kg_m2=inertia_kg_m2, u_c_m=u_c_m)[0]


def initial_velocity(knee: EnginKnee, q: FloatArray, theta_dot_rad_s: float) -> FloatArray:
    """Admissible velocity (nv,) at q with dtheta/dt = ``theta_dot_rad_s`` [rad/s] and the femoral
    contact abscissa at rest (the rest completed by the closure Jacobian)."""
    names = lk.coordinate_names(knee.model)
    _, J = lk.residual_and_jacobian(knee.model, q)
    iI = [names.index(THETA), names.index(X_C)]
    iD = [k for k in range(knee.model.nv) if k not in iI]
    vI = np.array([theta_dot_rad_s, 0.0])
    v0 = np.zeros(knee.model.nv)
    v0[iI] = vI
    v0[iD] = np.linalg.lstsq(J[:, iD], -J[:, iI] @ vI, rcond=None)[0]
    return v0


def duration_sweep(durations_s: Sequence[float] = (0.02, 0.01, 0.005, 0.002, 0.001), *, impulse_Ns: float = 10.0,
                   flexion_deg: float = 35.0, beta_deg: float = 0.0, initial_angular_velocity_rad_s: float = 0.0,
                   setup: LigamentSetup | None = None, t_after_s: float = 0.0, dt_s: float = 1e-4,
                   method: str = "mde", integrator: str = "rk4", unilateral: bool = True,
                   u_c_m: float | None = None) -> lk.PulseSweepResult:
    """Seed 000 Figs 3.11-3.15: rectangular impulses of ``impulse_Ns`` [N s] (10) at ``beta_deg``
    (0: posterior, perpendicular to the tibial axis), 0.25 m below the mass centre, at
    ``flexion_deg`` (35), lasting each of ``durations_s`` [s], against the classical value, by
    :func:`linkage.impulse_duration_sweep`. ``initial_angular_velocity_rad_s``: the leg's initial
    dtheta/dt [rad/s] (seed 000: 10 rad/s "in the opposite direction" to the impulse's rotation,
    i.e. toward extension: +theta here). The contact is unilateral (``unilateral=False``: held
    bilateral, as classical theory does); the classical reference is then unilateral too. Each run
    reports its least and largest contact force and the time the joint was open."""
    setup = DEFAULT_SETUP if setup is None else setup
    knee, q0, _, _ = _placed(setup, flexion_deg, u_c_m, offset_m=IMPACT_OFFSET_M, mass_kg=4.0, inertia_kg_m2=0.1)
    v0 = initial_velocity(knee, q0, initial_angular_velocity_rad_s) if initial_angular_velocity_rad_s else None
    opts = simulation_options(method, integrator, unilateral=unilateral)
    return lk.impulse_duration_sweep(knee.linkage, q0, v0, point="impact_point",
                                     direction=_world_direction(flexion_deg, beta_deg), impulse_Ns=impulse_Ns,
                                     durations_s=durations_s, t_after_s=t_after_s, dt=dt_s, contact=PAIR,
                                     options=dataclasses.replace(opts))


__all__ = ["IMPACT_OFFSET_M", "SEED_PEAK_BETA_DEG", "impulse_direction_body", "passive_tibial_contact_u",
           "ImpactRatio", "impact_ratios", "impact_ratio", "initial_velocity", "duration_sweep"]
