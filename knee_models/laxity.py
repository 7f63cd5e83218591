"""Laxity bench: how far a knee model's tibia moves under the clinical drawer test, where it rests
unloaded, and what it takes to hyperextend it - held against the laxity of real knees.

Any knee model that exposes its tibial degrees of freedom can be tested: it implements the small
protocol :class:`LaxityKnee` (the 2D knee: :func:`knee_models.engin_2d.laxity_knee`; the 3D
knee plugs in the same way). The protocol asks for

* ``model``: a compiled :class:`linkage.Model` with the femur as ground and the tibia free in
  every degree of freedom the model has, except that ``flexion_inputs(flexion_deg)`` names the
  joint variable(s) that hold the flexion (a mapping for :func:`linkage.equilibrium`'s
  ``inputs``, SI values);
* ``drawer_points``: two named points on the tibia, (centre, anterior), the first the tibial
  centre through which the drawer force acts, the second anterior of it on the perpendicular to
  the tibial long axis in the sagittal plane (their difference gives the drawer direction);
* ``contact_pairs``: the tibio-femoral higher pairs, which must push (a pulling contact means the
  joint would separate: that point of a curve is reported as infeasible, not as a result);
* ``configuration(flexion_deg)``: a closed configuration near the least-energy state at that
  flexion (where the bench's equilibrium starts);
* ``contact_coordinates(q)``: named contact-point coordinates [m] (the 2D knee:
  'tibial_contact_u', 'femoral_contact_x').

Everything is static, by :func:`linkage.equilibrium` (least potential energy on the closure
manifold with the flexion held; contact forces and the holding moment by
:func:`linkage.static_forces`); no dynamics. The drawer force is a fixed-direction load of the
given magnitude through the tibial centre, along the drawer direction of the unloaded state
(anterior positive), added with ``equilibrium(elements=...)``: a conservative load, so every
equilibrium is a minimum of the total potential energy.

Least-energy state. Where the ligaments leave the tibia a range of positions in which every one
is slack (zero energy), the least-energy state is not a point: the bench finds both ends of the
range with probe forces of +-``PROBE_FORCE_N`` and takes the middle (``free_slide_m`` = the range).
The drawer displacement is measured from that middle, as the clinical test measures from the
neutral, relaxed position.

Results are frozen dataclasses with a status; a failed or infeasible point carries NaN (null in
JSON) with its status and message.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, Sequence, TypeVar, runtime_checkable

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.clitools import to_jsonable
from linkage.results import StatusMixin

FloatArray = NDArray[np.float64]

#: Drawer loads of the clinical arthrometers [N]: 67, 89 and 134 N (15, 20 and 30 lbf; KT-1000 /
#: KT-2000), with intermediate steps for the curve. Applied anteriorly and posteriorly.
DRAWER_FORCES_N = (0.0, 22.0, 45.0, 67.0, 89.0, 111.0, 134.0)
#: Flexion angles of the drawer test [deg] (the issue's bench; 25-30 deg: the Lachman position).
DRAWER_FLEXIONS_DEG = (0.0, 25.0, 30.0, 55.0, 75.0)
#: Flexion angles of the passive path [deg].
PASSIVE_PATH_FLEXIONS_DEG = tuple(float(a) for a in range(0, 76, 5))
#: Flexion angles of the hyperextension moment-angle curve [deg].
HYPEREXTENSION_FLEXIONS_DEG = (5.0, 2.5, 0.0, -2.5, -5.0, -7.5, -10.0)
#: Probe force [N] that finds the ends of a zero-energy (all-slack) range.
PROBE_FORCE_N = 0.1
#: A contact normal force below -this [N] counts as pulling (the joint would separate).
CONTACT_FORCE_TOL_N = 1e-6


@dataclass(frozen=True, slots=True)
class PublishedLaxity:
    """One published anterior laxity of normal knees: ``flexion_deg`` [deg], ``force_N`` [N] (None
    where the source gives none), ``anterior_mm`` [mm], the device and the source."""

    flexion_deg: float
    force_N: float | None
    anterior_mm: float
    device: str
    source: str


#: The envelope every set-up is held against (as quoted in issue 12): KT-2000 on 150 normal knees
#: at 25 and 75 deg; intact cadaver knees, KT-1000 at 30 deg (Komzak et al., The Knee 2013; the
#: load is not quoted). Anterior laxity falls with flexion.
NORMAL_KNEE_LAXITY: tuple[PublishedLaxity, ...] = (
    PublishedLaxity(25.0, 67.0, 3.5, "KT-2000", "150 normal knees (issue 12)"),
    PublishedLaxity(25.0, 89.0, 4.4, "KT-2000", "150 normal knees (issue 12)"),
    PublishedLaxity(75.0, 67.0, 1.3, "KT-2000", "150 normal knees (issue 12)"),
    PublishedLaxity(75.0, 89.0, 1.8, "KT-2000", "150 normal knees (issue 12)"),
    PublishedLaxity(30.0, None, 5.8, "KT-1000", "intact cadaver knees, Komzak et al., The Knee 2013"),
)
#: The issue's acceptance band for the anterior drawer at 89 N, 25-30 deg [mm].
ANTERIOR_89N_BAND_MM = (2.0, 8.0)


@runtime_checkable
class LaxityKnee(Protocol):
    """What the laxity bench needs from a knee model (module docstring)."""

    @property
    def name(self) -> str: ...

    @property
    def model(self) -> lk.Model: ...

    @property
    def drawer_points(self) -> tuple[str, str]: ...

    @property
    def contact_pairs(self) -> tuple[str, ...]: ...

    def flexion_inputs(self, flexion_deg: float) -> Mapping[str, Any]: ...

    def configuration(self, flexion_deg: float) -> FloatArray: ...

    def contact_coordinates(self, q: FloatArray) -> Mapping[str, float]: ...


@dataclass(frozen=True, slots=True)
class LaxityState(StatusMixin):
    """One static state of the bench.

    ``flexion_deg`` [deg]; ``drawer_force_N`` [N] (anterior positive); ``q`` (nq,) (NaN if no
    equilibrium); ``tibial_centre_m`` (3,) [m] (femoral frame); ``contact_normal_N``: pair -> normal
    force [N] (compressive positive); ``extension_moment_Nm`` [N m]: the moment the holder applies to
    keep the flexion (positive toward extension); ``contact_coordinates_m`` [m]; ``potential_J``
    [J] (ligaments, and the drawer load's potential); ``residual``: the equilibrium's reduced force
    [N | N m]; ``iterations``; ``status`` (INFEASIBLE: a contact would pull); ``message``."""

    flexion_deg: float
    drawer_force_N: float
    q: FloatArray
    tibial_centre_m: FloatArray
    contact_normal_N: Mapping[str, float]
    extension_moment_Nm: float
    contact_coordinates_m: Mapping[str, float]
    potential_J: float
    residual: float
    iterations: int
    status: lk.SolverStatus
    message: str = ""




@dataclass(frozen=True, slots=True)
class PassiveState(StatusMixin):
    """The least-energy state of the unloaded tibia at one flexion (module docstring): ``state``
    (the middle of the zero-energy range, or the unique minimum), ``free_slide_m`` [m]: the length
    of that range along the drawer direction (0: none), ``drawer_direction`` (3,): unit anterior
    drawer direction at the state (femoral frame); ``anterior_end`` / ``posterior_end``: the probe
    states (+-:data:`PROBE_FORCE_N`)."""

    state: LaxityState
    free_slide_m: float
    drawer_direction: FloatArray
    anterior_end: LaxityState
    posterior_end: LaxityState
    status: lk.SolverStatus
    message: str = ""



    @property
    def flexion_deg(self) -> float:
        return self.state.flexion_deg

    @property
    def contact_coordinates_m(self) -> Mapping[str, float]:
        return self.state.contact_coordinates_m



@dataclass(frozen=True, slots=True)
class DrawerCurve(StatusMixin):
    """Drawer force-displacement curve at one flexion: ``forces_N`` (n,) [N] (anterior positive,
    posterior negative, sorted), ``translation_m`` (n,) [m]: tibial-centre displacement along the
    drawer direction from the passive state (NaN where that point failed), ``states`` (n,),
    ``passive``; ``status``: CONVERGED if every point is."""

    flexion_deg: float
    forces_N: FloatArray
    translation_m: FloatArray
    states: tuple[LaxityState, ...]
    passive: PassiveState
    status: lk.SolverStatus
    message: str = ""



    def translation_at(self, force_N: float) -> float:
        """Translation [m] at a force of the curve (NaN if that point failed).

        Raises
        ------
        linkage.ModelError
            ``force_N`` is not one of the curve's forces.
        """
        return value_at_load(self.forces_N, self.translation_m, force_N, "drawer point", " N")


@dataclass(frozen=True, slots=True)
class PassivePath(StatusMixin):
    """The passive path: least-energy states over ``flexion_deg`` (n,), the contact coordinates
    (name -> (n,) [m]), ``free_slide_m`` (n,) [m] and the states; ``status`` CONVERGED if all are."""

    flexion_deg: FloatArray
    contact_coordinates_m: Mapping[str, FloatArray]
    free_slide_m: FloatArray
    states: tuple[PassiveState, ...]
    status: lk.SolverStatus
    message: str = ""




@dataclass(frozen=True, slots=True)
class HyperextensionCurve(StatusMixin):
    """Moment-angle curve of the unloaded knee held at ``flexion_deg`` (n,) [deg]:
    ``extension_moment_Nm`` (n,) [N m], the moment that holds each angle (positive toward
    extension; NaN where a point failed); ``status``."""

    flexion_deg: FloatArray
    extension_moment_Nm: FloatArray
    states: tuple[PassiveState, ...]
    status: lk.SolverStatus
    message: str = ""




# ====================================================================== shared by every bench
class _SolvedState(Protocol):
    """A bench state that continuation can start from: its status and configuration."""

    @property
    def converged(self) -> bool: ...

    @property
    def q(self) -> FloatArray: ...


_State = TypeVar("_State", bound=_SolvedState)


def value_at_load(loads: FloatArray, values: FloatArray, load: float, what: str, unit: str = "") -> float:
    """``values[k]`` where ``loads[k]`` is ``load`` (to 1e-9; NaN if that point failed).

    Raises
    ------
    linkage.ModelError
        ``load`` is not one of ``loads`` (the message names ``what`` and the ``unit`` suffix).
    """
    k = np.nonzero(np.isclose(loads, load, rtol=0.0, atol=1e-9))[0]
    if not k.size:
        raise lk.ModelError(f"no {what} at {load!r}{unit}; the curve has {loads.tolist()}{unit}")
    return float(values[k[0]])


def midway_configuration(model: lk.Model, q_from: FloatArray, q_to: FloatArray) -> FloatArray:
    """The configuration half-way from ``q_from`` to ``q_to`` on the configuration manifold (where
    the bench starts the unloaded state between the two probe ends)."""
    return np.asarray(model.integrate(q_from, 0.5 * model.difference(q_from, q_to)), dtype=float)


def continue_outward(solve: Callable[[float, FloatArray], _State], magnitudes: Sequence[float],
                     start_q: Mapping[float, FloatArray]) -> dict[float, _State]:
    """The states at +- each of ``magnitudes`` (zero skipped), by continuation outward in each
    direction: the positive loads from ``start_q[1.0]``, the negative from ``start_q[-1.0]``, each
    state started from the last one that converged. ``solve(load, q_start)`` solves one load;
    returns load -> state."""
    states: dict[float, _State] = {}
    for sign in (1.0, -1.0):
        q = start_q[sign]
        for magnitude in (m for m in magnitudes if m > 0.0):
            state = solve(sign * magnitude, q)
            states[sign * magnitude] = state
            if state.converged:
                q = state.q
    return states


def _failed_state(knee: LaxityKnee, flexion_deg: float, force_N: float, status: lk.SolverStatus,
                  message: str, iterations: int = 0, residual: float = math.nan) -> LaxityState:
    nan3 = np.full(3, np.nan)
    return LaxityState(float(flexion_deg), float(force_N), np.full(knee.model.nq, np.nan), nan3,
                       {p: math.nan for p in knee.contact_pairs}, math.nan, {}, math.nan, residual,
                       iterations, status, message)


def _drawer_load(knee: LaxityKnee, force_N: float, direction: FloatArray) -> lk.PointForce:
    d = tuple(float(x) for x in direction)
    return lk.PointForce("_laxity_drawer", knee.drawer_points[0], float(force_N), direction=(d[0], d[1], d[2]))


def _flexion_sign(knee: LaxityKnee, flexion_deg: float) -> tuple[str, float]:
    """The held joint and d(its variable)/d(flexion) (sign): the holding moment toward extension
    is -sign x the input force (the bench holds one variable)."""
    a, b = knee.flexion_inputs(flexion_deg), knee.flexion_inputs(flexion_deg + 1.0)
    if len(a) != 1:
        raise lk.ModelError(f"{knee.name}: the laxity bench holds the flexion by one joint; got {sorted(a)}")
    name = next(iter(a))
    da = float(np.atleast_1d(b[name])[0]) - float(np.atleast_1d(a[name])[0])
    if np.atleast_1d(a[name]).size != 1 or da == 0.0:
        raise lk.ModelError(f"{knee.name}: flexion input {name!r} must be one variable that moves with flexion")
    return name, math.copysign(1.0, da)


def solve_state(knee: LaxityKnee, flexion_deg: float, force_N: float = 0.0, *,
                direction: FloatArray | None = None, q_start: FloatArray | None = None,
                options: lk.EquilibriumOptions | None = None) -> LaxityState:
    """The equilibrium of the knee held at ``flexion_deg`` [deg] under a drawer force ``force_N``
    [N] along ``direction`` (3,) (unit, femoral frame; default: the drawer direction at the start),
    from ``q_start`` (default ``knee.configuration(flexion_deg)``).

    Returns a :class:`LaxityState`; its status is the equilibrium's, or INFEASIBLE when a contact
    pulls (NaN values then, with the message)."""
    if not (math.isfinite(flexion_deg) and math.isfinite(force_N)):
        raise lk.ModelError(f"laxity: flexion and force must be finite, got {flexion_deg!r}, {force_N!r}")
    model = knee.model
    try:
        q0 = knee.configuration(flexion_deg) if q_start is None else q_start
    except (lk.ModelError, lk.ConvergenceError) as exc:
        return _failed_state(knee, flexion_deg, force_N, lk.SolverStatus.STOPPED, f"no start configuration: {exc}")
    held, sign = _flexion_sign(knee, flexion_deg)
    inputs = knee.flexion_inputs(flexion_deg)
    if direction is None:
        direction = _drawer_direction(knee, q0)
    elements = (*model.linkage.elements, _drawer_load(knee, force_N, direction)) if force_N else None
    eq = lk.equilibrium(model, q0, inputs, options, elements=elements)
    if not eq.converged:
        return _failed_state(knee, flexion_deg, force_N, eq.status, eq.message, eq.iterations, eq.residual)
    st = lk.static_forces(model, eq.q, [held], elements=elements)
    normals = {p: float(st.contacts[p].normal) for p in knee.contact_pairs}
    moment = st.input_forces[held][0]
    status, message = lk.SolverStatus.CONVERGED, "converged"
    pulling = [p for p, n in normals.items() if n < -CONTACT_FORCE_TOL_N]
    if pulling:
        return _failed_state(knee, flexion_deg, force_N, lk.SolverStatus.INFEASIBLE,
                             f"contact {pulling} would pull ({[normals[p] for p in pulling]} N): the joint "
                             "separates under this load", eq.iterations, eq.residual)
    if moment is None:
        status, message = lk.SolverStatus.SINGULAR_JACOBIAN, "holding moment indeterminate"
    centre = lk.point_positions(model, eq.q, [knee.drawer_points[0]])[knee.drawer_points[0]]
    return LaxityState(float(flexion_deg), float(force_N), np.array(eq.q), np.array(centre, dtype=float), normals,
                       -sign * float(moment) if moment is not None else math.nan,
                       dict(knee.contact_coordinates(eq.q)), float(eq.potential), float(eq.residual),
                       int(eq.iterations), status, message)


def _drawer_direction(knee: LaxityKnee, q: FloatArray) -> FloatArray:
    pts = lk.point_positions(knee.model, q, list(knee.drawer_points))
    d = np.asarray(pts[knee.drawer_points[1]] - pts[knee.drawer_points[0]], dtype=float)
    n = float(np.linalg.norm(d))
    if n == 0.0:
        raise lk.ModelError(f"{knee.name}: the two drawer points coincide")
    return d / n


def passive_state(knee: LaxityKnee, flexion_deg: float, *, options: lk.EquilibriumOptions | None = None,
                  probe_force_N: float = PROBE_FORCE_N) -> PassiveState:
    """The least-energy state of the unloaded tibia held at ``flexion_deg`` [deg] (module
    docstring): the probe equilibria at +-``probe_force_N`` [N] give the ends of any zero-energy
    range; the state returned is the unloaded equilibrium started half-way between them."""
    q0 = None
    try:
        q0 = knee.configuration(flexion_deg)
        direction = _drawer_direction(knee, q0)
    except (lk.ModelError, lk.ConvergenceError) as exc:
        bad = _failed_state(knee, flexion_deg, 0.0, lk.SolverStatus.STOPPED, f"no start configuration: {exc}")
        return PassiveState(bad, math.nan, np.full(3, np.nan), bad, bad, bad.status, bad.message)
    ant = solve_state(knee, flexion_deg, probe_force_N, direction=direction, q_start=q0, options=options)
    post = solve_state(knee, flexion_deg, -probe_force_N, direction=direction, q_start=q0, options=options)
    if not (ant.converged and post.converged):
        bad = ant if not ant.converged else post
        return PassiveState(bad, math.nan, direction, ant, post, bad.status, f"probe state: {bad.message}")
    q_mid = midway_configuration(knee.model, post.q, ant.q)
    mid = solve_state(knee, flexion_deg, 0.0, direction=direction, q_start=q_mid, options=options)
    slide = float((ant.tibial_centre_m - post.tibial_centre_m) @ direction)
    return PassiveState(mid, max(slide, 0.0), direction, ant, post, mid.status, mid.message)


def drawer_curve(knee: LaxityKnee, flexion_deg: float, forces_N: Sequence[float] = DRAWER_FORCES_N, *,
                 passive: PassiveState | None = None, options: lk.EquilibriumOptions | None = None) -> DrawerCurve:
    """Anterior and posterior drawer at ``flexion_deg`` [deg]: the equilibrium under each force of
    ``forces_N`` [N] (magnitudes; both signs are run, continuation outward from the passive state),
    translation from the passive state along its drawer direction."""
    mags = sorted({abs(float(f)) for f in forces_N})
    if any(not math.isfinite(f) for f in mags):
        raise lk.ModelError(f"drawer forces must be finite, got {list(forces_N)!r}")
    ps = passive_state(knee, flexion_deg, options=options) if passive is None else passive
    by_force: dict[float, LaxityState] = {}
    if not ps.converged:
        for f in mags:
            for s in ((1.0, -1.0) if f else (1.0,)):
                by_force[s * f] = _failed_state(knee, flexion_deg, s * f, ps.status, f"passive state: {ps.message}")
    else:
        by_force[0.0] = ps.state

        def solve(force_N: float, q_start: FloatArray) -> LaxityState:
            return solve_state(knee, flexion_deg, force_N, direction=ps.drawer_direction, q_start=q_start,
                               options=options)
        by_force.update(continue_outward(solve, mags, {1.0: ps.anterior_end.q, -1.0: ps.posterior_end.q}))
    forces = np.array(sorted(by_force))
    states = tuple(by_force[f] for f in forces)
    ref = ps.state.tibial_centre_m
    trans = np.array([float((s.tibial_centre_m - ref) @ ps.drawer_direction) if s.converged else math.nan
                      for s in states])
    bad = [s for s in states if not s.converged]
    status = bad[0].status if bad else lk.SolverStatus.CONVERGED
    msg = (f"{len(bad)} of {len(states)} points failed; first at {bad[0].drawer_force_N:g} N: {bad[0].message}"
           if bad else "converged")
    return DrawerCurve(float(flexion_deg), forces, trans, states, ps, status, msg)


def passive_path(knee: LaxityKnee, flexions_deg: Sequence[float] = PASSIVE_PATH_FLEXIONS_DEG, *,
                 options: lk.EquilibriumOptions | None = None) -> PassivePath:
    """The least-energy state of the unloaded tibia at each flexion [deg] (the contact path of the
    ligament-balanced knee)."""
    states = tuple(passive_state(knee, float(a), options=options) for a in flexions_deg)
    names = sorted({k for s in states for k in s.contact_coordinates_m})
    coords = {n: np.array([s.contact_coordinates_m.get(n, math.nan) if s.converged else math.nan for s in states])
              for n in names}
    bad = [s for s in states if not s.converged]
    return PassivePath(np.array([float(a) for a in flexions_deg]), coords,
                       np.array([s.free_slide_m if s.converged else math.nan for s in states]), states,
                       bad[0].status if bad else lk.SolverStatus.CONVERGED,
                       f"{len(bad)} flexions failed; first at {bad[0].flexion_deg:g} deg: {bad[0].message}" if bad
                       else "converged")


def hyperextension_curve(knee: LaxityKnee, flexions_deg: Sequence[float] = HYPEREXTENSION_FLEXIONS_DEG, *,
                         options: lk.EquilibriumOptions | None = None) -> HyperextensionCurve:
    """Moment-angle curve: the moment [N m] that holds the unloaded knee at each flexion [deg]
    (positive toward extension; rises steeply once the posterior structures tighten)."""
    states = tuple(passive_state(knee, float(a), options=options) for a in flexions_deg)
    M = np.array([s.state.extension_moment_Nm if s.converged else math.nan for s in states])
    bad = [s for s in states if not s.converged]
    return HyperextensionCurve(np.array([float(a) for a in flexions_deg]), M, states,
                               bad[0].status if bad else lk.SolverStatus.CONVERGED,
                               f"{len(bad)} angles failed" if bad else "converged")


@dataclass(frozen=True, slots=True)
class LaxityReport(StatusMixin):
    """The whole bench for one knee: drawer curves at ``flexion_deg``, the passive path, the
    hyperextension curve; ``status`` CONVERGED if every part is."""

    knee: str
    drawer: tuple[DrawerCurve, ...]
    passive: PassivePath
    hyperextension: HyperextensionCurve
    status: lk.SolverStatus
    message: str = ""
    notes: Mapping[str, str] = field(default_factory=dict)


    def curve(self, flexion_deg: float) -> DrawerCurve:
        for c in self.drawer:
            if abs(c.flexion_deg - flexion_deg) < 1e-9:
                return c
        raise lk.ModelError(f"no drawer curve at {flexion_deg!r} deg; have {[c.flexion_deg for c in self.drawer]}")

    def as_dict(self, force_N: float | None = None) -> dict[str, Any]:
        """JSON-ready mapping in mm and degrees (the keys of ``arthrolab knee laxity --json``):
        anterior / posterior translation at ``force_N`` [N] per flexion (default 89 N, or the
        largest force of the curves if they do not have 89 N), the whole curves, the passive path
        and the hyperextension curve.

        Raises
        ------
        linkage.ModelError
            ``force_N`` is not a force of the curves.
        """
        if force_N is None:
            force_N = 89.0 if all(np.any(np.isclose(c.forces_N, 89.0)) for c in self.drawer) else \
                float(max((float(np.max(c.forces_N)) for c in self.drawer), default=0.0))

        def mm(x: float) -> float:
            return 1e3 * x
        doc: dict[str, Any] = to_jsonable({
            "setup": self.knee, "flexion_deg": [c.flexion_deg for c in self.drawer], "force_N": float(force_N),
            "anterior_mm": [mm(c.translation_at(force_N)) for c in self.drawer],
            "posterior_mm": [-mm(c.translation_at(-force_N)) for c in self.drawer],
            "drawer_status": [c.status.value for c in self.drawer],
            "start_free_slide_mm": [mm(c.passive.free_slide_m) for c in self.drawer],
            "curves": [{"flexion_deg": c.flexion_deg, "force_N": c.forces_N.tolist(),
                        "translation_mm": (1e3 * c.translation_m).tolist(),
                        "status": [s.status.value for s in c.states]} for c in self.drawer],
            "passive_path": {
                "flexion_deg": self.passive.flexion_deg.tolist(),
                **{f"{k}_mm": (1e3 * v).tolist() for k, v in self.passive.contact_coordinates_m.items()},
                "free_slide_mm": (1e3 * self.passive.free_slide_m).tolist(),
                "status": [s.status.value for s in self.passive.states]},
            "hyperextension": {"flexion_deg": self.hyperextension.flexion_deg.tolist(),
                               "extension_moment_Nm": self.hyperextension.extension_moment_Nm.tolist(),
                               "status": self.hyperextension.status.value},
            "published": [{"flexion_deg": p.flexion_deg, "force_N": p.force_N, "anterior_mm": p.anterior_mm,
                           "device": p.device, "source": p.source} for p in NORMAL_KNEE_LAXITY],
            "notes": dict(self.notes), "status": self.status.value, "message": self.message,
        })
        return doc


def laxity_report(knee: LaxityKnee, *, flexions_deg: Sequence[float] = DRAWER_FLEXIONS_DEG,
                  forces_N: Sequence[float] = DRAWER_FORCES_N,
                  path_flexions_deg: Sequence[float] = PASSIVE_PATH_FLEXIONS_DEG,
                  hyperextension_flexions_deg: Sequence[float] = HYPEREXTENSION_FLEXIONS_DEG,
                  options: lk.EquilibriumOptions | None = None,
                  notes: Mapping[str, str] | None = None) -> LaxityReport:
    """The whole bench (:class:`LaxityReport`) for one knee model."""
    drawer = tuple(drawer_curve(knee, float(a), forces_N, options=options) for a in flexions_deg)
    path = passive_path(knee, path_flexions_deg, options=options)
    hyper = hyperextension_curve(knee, hyperextension_flexions_deg, options=options)
    parts: list[StatusMixin] = [*drawer, path, hyper]
    bad = [p for p in parts if not p.converged]
    return LaxityReport(knee.name, drawer, path, hyper, lk.SolverStatus(bad[0].status_value) if bad else
                        lk.SolverStatus.CONVERGED, bad[0].failure_message() if bad else "converged", dict(notes or {}))


# ====================================================================== a reference knee
#: Geometry of :func:`reference_knee` [m]: condyle radius at its apex, rest length of the two
#: ligaments, height of the ligament line (and drawer point) below the plateau; preload [N].
REFERENCE_CONDYLE_RADIUS_M = 0.03
REFERENCE_LIGAMENT_LENGTH_M = 0.05
REFERENCE_LIGAMENT_DEPTH_M = 0.02
REFERENCE_PRELOAD_N = 2.0


@dataclass(frozen=True, slots=True)
class ReferenceKnee:
    """A knee with closed-form laxity, for checking the bench and as an example of the protocol:
    a flat tibial plateau under a parabolic condyle y = x^2 / (2 R) (R =
    :data:`REFERENCE_CONDYLE_RADIUS_M`), the tibia on an x-slide, y-slide, flexion-revolute chain
    ('flex', variable = -flexion), two opposed horizontal quadratic ligaments (F = K (L - L0)^2,
    L0 = rest length + slack) through the drawer point, a rotational spring on the flexion and a
    constant upward preload :data:`REFERENCE_PRELOAD_N` that presses the plateau on the condyle. At
    0 deg the plateau slides under the apex along the ligaments' line, so the drawer is
    d = slack + sqrt(F / K) and the free slide 2 slack. Made by :func:`reference_knee`."""

    model: lk.Model
    name: str = "reference_knee"
    drawer_points: tuple[str, str] = ("tibial_centre", "tibial_anterior")
    contact_pairs: tuple[str, ...] = ("contact",)

    def flexion_inputs(self, flexion_deg: float) -> dict[str, float]:
        return {"flex": -math.radians(flexion_deg)}

    def configuration(self, flexion_deg: float) -> FloatArray:
        th = -math.radians(flexion_deg)
        R = REFERENCE_CONDYLE_RADIUS_M
        xc = R * math.tan(th)                  # where the condyle's slope equals the plateau's
        yc = xc * xc / (2.0 * R)
        c, s = math.cos(th), math.sin(th)
        q = lk.configuration_from_body_poses(self.model, {
            "tibia_x": (np.eye(3), np.array([xc, 0.0, 0.0])), "tibia_xy": (np.eye(3), np.array([xc, yc, 0.0])),
            "tibia": (np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([xc, yc, 0.0]))},
            {"contact": np.array([xc, 0.0])})
        return np.array(lk.close_loops(self.model, q, self.flexion_inputs(flexion_deg)).raise_if_failed().q)

    def contact_coordinates(self, q: FloatArray) -> dict[str, float]:
        cp = lk.contact_parameters(self.model, q)["contact"]
        return {"tibial_contact_u": float(cp[1][0]), "femoral_contact_x": float(cp[0][0])}


def reference_knee(*, slack_m: float = 0.0, K_N_per_m2: float = 2e6, k_flexion_Nm_per_rad: float = 1.0) -> ReferenceKnee:
    """The :class:`ReferenceKnee` with ligament slack ``slack_m`` [m] each side, ligament constant
    ``K_N_per_m2`` [N/m^2] and flexion spring ``k_flexion_Nm_per_rad`` [N m/rad]."""
    y = -REFERENCE_LIGAMENT_DEPTH_M
    arm = REFERENCE_LIGAMENT_LENGTH_M
    b = lk.LinkageBuilder("reference_knee")
    b.add_body("femur", ground=True)
    b.add_body("tibia_x")
    b.add_body("tibia_xy")
    b.add_body("tibia", mass=1.0, inertia=[1e-3] * 3)
    b.add_joint("x", "prismatic", "femur", "tibia_x", origin=(0, 0, 0), axis=(1, 0, 0))
    b.add_joint("y", "prismatic", "tibia_x", "tibia_xy", origin=(0, 0, 0), axis=(0, 1, 0))
    b.add_joint("flex", "revolute", "tibia_xy", "tibia", origin=(0, 0, 0), axis=(0, 0, 1))
    b.add_higher_pair("contact", "femur", lk.PolynomialCurve((0.0, 0.0, -0.5 / REFERENCE_CONDYLE_RADIUS_M)),
                      "tibia", lk.PolynomialCurve((0.0,)), frame1=lk.Pose(np.diag([1.0, -1.0, -1.0]), np.zeros(3)))
    b.add_point("tibial_centre", "tibia", (0.0, y, 0.0))
    b.add_point("tibial_anterior", "tibia", (0.01, y, 0.0))
    for side, x in (("front", arm), ("back", -arm)):
        b.add_point(f"{side}_femur", "femur", (x, y, 0.0))
        b.add_element(lk.Ligament(side, f"{side}_femur", "tibial_centre", lk.QuadraticLaw(K_N_per_m2, arm + slack_m)))
    b.add_element(lk.JointSpring("posterior_structures", "flex", (k_flexion_Nm_per_rad,), (0.0,)))
    b.add_element(lk.PointForce("preload", "tibial_centre", REFERENCE_PRELOAD_N, direction=(0.0, 1.0, 0.0)))
    return ReferenceKnee(b.build().compile())


__all__ = ["LaxityKnee", "LaxityState", "PassiveState", "DrawerCurve", "PassivePath", "HyperextensionCurve",
           "LaxityReport", "PublishedLaxity", "NORMAL_KNEE_LAXITY", "ANTERIOR_89N_BAND_MM", "DRAWER_FORCES_N",
           "DRAWER_FLEXIONS_DEG", "PASSIVE_PATH_FLEXIONS_DEG", "HYPEREXTENSION_FLEXIONS_DEG", "PROBE_FORCE_N",
           "solve_state", "passive_state", "drawer_curve", "passive_path", "hyperextension_curve", "laxity_report",
           "value_at_load", "midway_configuration", "continue_outward", "ReferenceKnee", "reference_knee"]
