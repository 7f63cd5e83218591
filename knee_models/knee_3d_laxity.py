"""The laxity bench in 3D: anterior-posterior drawer, internal-external rotation and varus-valgus
under stated loads, and the passive flexion path, for :mod:`knee_models.knee_3d` - held against
published laxity of normal knees.

Every state is a static equilibrium (:func:`knee_models.knee_3d.static_equilibrium`) with the
flexion held, gravity off (the bench measures the passive joint, as in vitro rigs do), the five
other coordinates free, and unilateral contacts (a compartment whose force would pull opens). The
loads are conservative: the drawer a fixed-direction force through the tibial centre of mass along
the tibial antero-posterior axis of the reference state, the moments constant generalised forces on
the joint-coordinate rotations (exactly couples about the floating axis and, with the flexion held,
about the tibial axis: :func:`knee_models.knee_3d.moment_load`).

Reference state. Where every ligament is slack the tibia has a range of zero-energy positions; as
in :mod:`knee_models.laxity` (issue 12) the bench finds both ends of that range along the tested
direction with probe loads of +-:data:`PROBE_FORCE_N` / +-:data:`PROBE_MOMENT_NM` and measures
from the middle. The displacement reported for a load is the tested coordinate's change from that
reference: anterior translation of the JCS centre point along the floating axis [mm], external
rotation [deg] or adduction (varus) [deg]; the other joint coordinates are reported as coupled
motions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.clitools import to_jsonable
from linkage.results import StatusMixin

from . import knee_3d as k3
from .laxity import continue_outward, midway_configuration, value_at_load

FloatArray = NDArray[np.float64]

PROBE_FORCE_N = 0.1
PROBE_MOMENT_NM = 0.01
TESTS = ("drawer", "rotation", "varus_valgus")
#: What each test moves, the loads' sign convention and the unit of the displacement.
_TEST_AXES = {"drawer": ("anterior", "posterior", "anterior", "mm"),
              "rotation": ("external", "internal", "external_rotation", "deg"),
              "varus_valgus": ("varus", "valgus", "adduction", "deg")}
#: Default bench: the issue's drawer at 89 N (25, 30, 75 deg), torques and moments at 30 / 0 deg.
DEFAULT_DRAWER_N = (22.0, 45.0, 67.0, 89.0, 134.0)
DEFAULT_TORQUE_NM = (1.0, 3.0, 5.0)
DEFAULT_VARUS_NM = (2.0, 5.0, 10.0)
EQUILIBRIUM_OPTIONS = lk.EquilibriumOptions(max_iter=400, trust_radius=0.02)


@dataclass(frozen=True, slots=True)
class PublishedValue:
    """A published laxity of normal knees: ``test`` ('drawer' | 'rotation' | 'varus_valgus'),
    ``quantity`` ('anterior' | 'total' | 'internal' | 'external' | 'varus' | ...), ``flexion_deg``,
    ``load`` [N | N m] (None: not stated in what we read), ``value`` [mm | deg], ``subjects``
    ('in vivo' | 'cadaver'), ``source``."""

    test: str
    quantity: str
    flexion_deg: float
    load: float | None
    value: float
    subjects: str
    source: str


#: The published numbers the 3D bench is held against (see knee_models/docs/knee_3d.md).
PUBLISHED: tuple[PublishedValue, ...] = (
    PublishedValue("drawer", "anterior", 25.0, 67.0, 3.5, "in vivo", "KT-2000, 150 normal knees (issue 15)"),
    PublishedValue("drawer", "anterior", 25.0, 89.0, 4.4, "in vivo", "KT-2000, 150 normal knees (issue 15)"),
    PublishedValue("drawer", "anterior", 75.0, 67.0, 1.3, "in vivo", "KT-2000, 150 normal knees (issue 15)"),
    PublishedValue("drawer", "anterior", 75.0, 89.0, 1.8, "in vivo", "KT-2000, 150 normal knees (issue 15)"),
    PublishedValue("drawer", "anterior", 30.0, None, 5.8, "cadaver", "KT-1000, intact knees, Komzak et al., The Knee 20 (2013) 551-555"),
    PublishedValue("drawer", "total", 0.0, 200.0, 3.7, "in vivo", "Markolf et al., JBJS 60-A (1978) 664-674, +-200 N"),
    PublishedValue("drawer", "total", 20.0, 200.0, 5.5, "in vivo", "Markolf et al., JBJS 60-A (1978) 664-674, +-200 N"),
    PublishedValue("drawer", "total", 90.0, 200.0, 4.8, "in vivo", "Markolf et al., JBJS 60-A (1978) 664-674, +-200 N"),
    PublishedValue("rotation", "internal", 30.0, None, 12.1, "cadaver", "Komzak et al., The Knee 20 (2013) 551-555 (rollimeter)"),
    PublishedValue("rotation", "external", 30.0, None, 10.1, "cadaver", "Komzak et al., The Knee 20 (2013) 551-555 (rollimeter)"),
    PublishedValue("rotation", "internal", 30.0, 4.0, 17.5, "in vivo", "robot-aided, 40 knees, BMC Musculoskelet Disord 16 (2015) 377 (17.5-20 deg at 30-90 deg)"),
    PublishedValue("varus_valgus", "total", 0.0, None, 6.7, "in vivo", "Markolf et al., JBJS 60-A (1978) 664-674 (cadaver agreement stated)"),
)


@dataclass(frozen=True, slots=True)
class LaxityPoint3D(StatusMixin):
    """One loaded state: ``load`` [N | N m] (signed: anterior / external / varus positive),
    ``displacement`` [mm | deg] of the tested coordinate from the curve's reference, the six
    joint coordinates ``jcs``, contact forces, open compartments, ligament group tensions, the
    equilibrium's residual and status."""

    load: float
    displacement: float
    jcs: k3.JcsCoordinates
    contact_force_N: Mapping[str, float]
    open: tuple[str, ...]
    ligament_force_N: Mapping[str, float]
    residual: float
    status: lk.SolverStatus
    message: str = ""
    q: FloatArray = field(default_factory=lambda: np.zeros(0), repr=False)


@dataclass(frozen=True, slots=True)
class LaxityCurve3D(StatusMixin):
    """Load-displacement curve of one test at one flexion: ``loads`` (n,) (sorted, signed),
    ``displacement`` (n,) [``unit``] from the reference (NaN where a point failed), ``coupled``:
    the other joint coordinates' changes (name -> (n,), degrees and millimetres), ``points``,
    ``slack_range``: the length of the zero-load range along the tested coordinate [``unit``]
    (probe ends), ``reference``: the middle state; ``status`` CONVERGED if every point is."""

    test: str
    flexion_deg: float
    unit: str
    loads: FloatArray
    displacement: FloatArray
    coupled: Mapping[str, FloatArray]
    points: tuple[LaxityPoint3D, ...]
    slack_range: float
    reference: LaxityPoint3D
    status: lk.SolverStatus
    message: str = ""

    def at(self, load: float) -> float:
        """Displacement at a load of the curve (NaN if that point failed).

        Raises
        ------
        linkage.ModelError
            ``load`` is not one of the curve's loads.
        """
        return value_at_load(self.loads, self.displacement, load, f"{self.test} point")

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_jsonable({
            "test": self.test, "flexion_deg": self.flexion_deg, "unit": self.unit, "loads": self.loads,
            "displacement": self.displacement, "coupled": dict(self.coupled), "slack_range": self.slack_range,
            "open": [list(p.open) for p in self.points],
            "point_status": [p.status_value for p in self.points], "status": self.status_value,
            "message": self.message})
        return out


def _coordinate(c: k3.JcsCoordinates, name: str) -> float:
    value = float(getattr(c, name))
    return value / k3.MM if name in ("lateral", "anterior", "proximal") else math.degrees(value)


def _load_elements(knee: k3.Knee3D, test: str, load: float, R_ref: FloatArray) -> tuple[Any, ...]:
    pos, neg, _, _ = _TEST_AXES[test]
    if load == 0.0:
        return ()
    kind = pos if load > 0 else neg
    if test == "drawer":
        d = R_ref @ k3.load_axis(kind, knee.side)[1]
        return (lk.PointForce("laxity_load", "tibia_com", abs(load), direction=(float(d[0]), float(d[1]), float(d[2]))),)
    return (k3.moment_load(knee, kind, abs(load), "laxity_load"),)


def _point(knee: k3.Knee3D, test: str, flexion_deg: float, load: float, R_ref: FloatArray, q0: FloatArray,
           ref: k3.JcsCoordinates | None) -> LaxityPoint3D:
    st = k3.static_equilibrium(knee, flexion_deg=flexion_deg, loads=_load_elements(knee, test, load, R_ref),
                               gravity=False, q0=q0, options=EQUILIBRIUM_OPTIONS)
    name = _TEST_AXES[test][2]
    disp = math.nan
    if st.converged and ref is not None:
        disp = _coordinate(st.jcs, name) - _coordinate(ref, name)
    return LaxityPoint3D(float(load), disp, st.jcs, dict(st.contact_force_N), st.open, dict(st.ligament_force_N),
                       st.residual, st.status, st.message, st.q)


def passive_configuration(knee: k3.Knee3D, flexion_deg: float, *, step_deg: float = 5.0) -> FloatArray:
    """A closed configuration at ``flexion_deg`` [deg] reached from full extension by flexing about
    the condyles (the other rotations and the antero-posterior and medio-lateral shifts held at
    zero, the contacts closing the rest), in steps of ``step_deg``: the start of the bench's
    equilibria.

    Raises
    ------
    linkage.ClosureError
        The contacts could not be closed along the way.
    """
    model = knee.model
    joints = knee.joints
    q = knee.q_full_extension
    n = max(1, int(math.ceil(abs(flexion_deg) / step_deg)))
    for k in range(1, n + 1):
        a = math.radians(flexion_deg * k / n)
        if knee.config.coordinates == "grood_suntay":
            held = {"flexion": a, "lateral_shift": 0.0, "anterior_shift": 0.0, "external_rotation": 0.0}
        else:
            held = {joints[3]: a, joints[0]: 0.0, joints[1]: 0.0, joints[5]: 0.0}
        q = np.array(lk.close_loops(model, q, held).raise_if_failed().q)
    return q


def laxity_curve(knee: k3.Knee3D, test: str, flexion_deg: float, loads: Sequence[float], *,
                 q0: FloatArray | None = None) -> LaxityCurve3D:
    """The ``test`` ('drawer' [N], 'rotation' [N m], 'varus_valgus' [N m]) at ``flexion_deg``:
    equilibria under +- each of ``loads`` (magnitudes; continuation outward from the probe ends),
    displacements from the middle of the zero-load range (module docstring).

    Raises
    ------
    linkage.ModelError
        Unknown test, non-finite loads.
    """
    if test not in TESTS:
        raise lk.ModelError(f"unknown laxity test {test!r}; known: {list(TESTS)}")
    mags = sorted({abs(float(x)) for x in loads} - {0.0})
    if not all(math.isfinite(x) for x in mags):
        raise lk.ModelError(f"laxity loads must be finite, got {list(loads)!r}")
    q_start = passive_configuration(knee, flexion_deg) if q0 is None else q0
    R_ref, _ = knee.tibia_pose(q_start)
    probe = PROBE_FORCE_N if test == "drawer" else PROBE_MOMENT_NM
    ends = {s: _point(knee, test, flexion_deg, s * probe, R_ref, q_start, None) for s in (1.0, -1.0)}
    unit = _TEST_AXES[test][3]
    name = _TEST_AXES[test][2]
    if not all(p.converged for p in ends.values()):
        bad = next(p for p in ends.values() if not p.converged)
        failed = tuple(_failed(knee, s * m, bad) for m in mags for s in (1.0, -1.0))
        return LaxityCurve3D(test, float(flexion_deg), unit, np.array([p.load for p in failed]),
                           np.full(len(failed), np.nan), {}, failed, math.nan, bad, bad.status,
                           f"probe state: {bad.message}")
    q_mid = midway_configuration(knee.model, ends[-1.0].q, ends[1.0].q)
    mid = _point(knee, test, flexion_deg, 0.0, R_ref, q_mid, None)
    slack = _coordinate(ends[1.0].jcs, name) - _coordinate(ends[-1.0].jcs, name)
    ref = mid.jcs if mid.converged else None
    points: dict[float, LaxityPoint3D] = {0.0: _point(knee, test, flexion_deg, 0.0, R_ref, mid.q, ref) if ref else mid}

    def solve(load: float, q_start: FloatArray) -> LaxityPoint3D:
        return _point(knee, test, flexion_deg, load, R_ref, q_start, ref)
    points.update(continue_outward(solve, mags, {s: ends[s].q for s in (1.0, -1.0)}))
    order = sorted(points)
    pts = tuple(points[k] for k in order)
    others = [c for c in ("flexion", "adduction", "external_rotation", "lateral", "anterior", "proximal") if c != name]
    coupled = {c: np.array([_coordinate(p.jcs, c) - _coordinate(ref, c) if (p.converged and ref) else math.nan
                            for p in pts]) for c in others if c != "flexion"}
    failures = [p for p in pts if not p.converged]
    return LaxityCurve3D(test, float(flexion_deg), unit, np.array(order, dtype=float),
                         np.array([p.displacement for p in pts]), coupled, pts, float(slack), points[0.0],
                         failures[0].status if failures else lk.SolverStatus.CONVERGED,
                         f"{len(failures)} of {len(pts)} points failed; first: {failures[0].message}" if failures
                         else "converged")


def _failed(knee: k3.Knee3D, load: float, like: LaxityPoint3D) -> LaxityPoint3D:
    nan = math.nan
    return LaxityPoint3D(float(load), nan, k3.JcsCoordinates(nan, nan, nan, nan, nan, nan),
                       {c: nan for c in k3.CONDYLES}, (), {g: nan for g in knee.ligament_names}, math.inf,
                       like.status, like.message, np.full(knee.model.nq, np.nan))


@dataclass(frozen=True, slots=True)
class PassivePath3D(StatusMixin):
    """The passive flexion path: at each ``flexion_deg`` the middle of the internal-external
    envelope under +-``torque_Nm`` (Blankevoort et al. 1988 define the envelope of passive
    motion by +-3 N m), unloaded otherwise. ``internal_rotation_deg`` (n,): the middle, relative to
    full extension (internal positive); ``envelope_internal_deg`` / ``envelope_external_deg``: the
    two limits; ``anterior_mm``, ``adduction_deg``: the middle state's antero-posterior shift of the
    JCS centre point and adduction; ``tibial_contact_x_mm``: condyle -> antero-posterior position of
    the tibial contact (tibial frame, relative to full extension; negative = posterior: rollback);
    ``free_drawer_mm``: the zero-load antero-posterior range; ``status`` per flexion and overall."""

    flexion_deg: FloatArray
    torque_Nm: float
    internal_rotation_deg: FloatArray
    envelope_internal_deg: FloatArray
    envelope_external_deg: FloatArray
    anterior_mm: FloatArray
    adduction_deg: FloatArray
    tibial_contact_x_mm: Mapping[str, FloatArray]
    free_drawer_mm: FloatArray
    point_status: tuple[str, ...]
    status: lk.SolverStatus
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_jsonable({
            "flexion_deg": self.flexion_deg, "torque_Nm": self.torque_Nm,
            "internal_rotation_deg": self.internal_rotation_deg, "envelope_internal_deg": self.envelope_internal_deg,
            "envelope_external_deg": self.envelope_external_deg, "anterior_mm": self.anterior_mm,
            "adduction_deg": self.adduction_deg, "tibial_contact_x_mm": dict(self.tibial_contact_x_mm),
            "free_drawer_mm": self.free_drawer_mm, "point_status": list(self.point_status),
            "status": self.status_value, "message": self.message})
        return out


def _tibial_contact_x(knee: k3.Knee3D, q: FloatArray) -> dict[str, float]:
    g = knee.config.geometry
    assert g is not None
    params = lk.contact_parameters(knee.model, q)
    return {c: float(g.plateaus[c].frame.act(g.plateaus[c].surface.evaluate(params[c][1]).r)[0]) for c in k3.CONDYLES}


def passive_path_3d(knee: k3.Knee3D, flexions_deg: Sequence[float] = tuple(range(0, 91, 15)), *,
                    torque_Nm: float = 3.0) -> PassivePath3D:
    """The passive flexion path (:class:`PassivePath3D`), continuation in flexion."""
    n = len(flexions_deg)
    mid, lo, hi, ant, add, free = (np.full(n, np.nan) for _ in range(6))
    tib = {c: np.full(n, np.nan) for c in k3.CONDYLES}
    status: list[str] = []
    x0 = _tibial_contact_x(knee, knee.q_full_extension)
    s = 1.0 if knee.side == "left" else -1.0
    for i, a in enumerate(flexions_deg):
        try:
            q0 = passive_configuration(knee, float(a))
        except lk.ConvergenceError as exc:
            status.append(f"stopped: {exc}")
            continue
        rot = laxity_curve(knee, "rotation", float(a), (torque_Nm,), q0=q0)
        drw = laxity_curve(knee, "drawer", float(a), (), q0=q0)
        if not (rot.converged and drw.converged):
            status.append(rot.status_value if not rot.converged else drw.status_value)
            continue
        ext = {p.load: math.degrees(p.jcs.external_rotation) for p in rot.points}
        lo[i], hi[i] = -ext[-torque_Nm], -ext[torque_Nm]           # internal positive
        mid[i] = 0.5 * (lo[i] + hi[i])
        ref = rot.reference
        ant[i] = ref.jcs.anterior / k3.MM
        add[i] = math.degrees(ref.jcs.adduction)
        for c, x in _tibial_contact_x(knee, ref.q).items():
            tib[c][i] = (x - x0[c]) / k3.MM
        free[i] = drw.slack_range
        status.append("converged")
    del s
    bad = [x for x in status if x != "converged"]
    return PassivePath3D(np.array([float(a) for a in flexions_deg]), float(torque_Nm), mid, lo, hi, ant, add, tib, free,
                         tuple(status), lk.SolverStatus.CONVERGED if not bad else lk.SolverStatus.MAX_ITER,
                         "converged" if not bad else f"{len(bad)} of {n} flexions failed: {bad[0]}")


@dataclass(frozen=True, slots=True)
class LaxityRow3D:
    """One line of :func:`laxity_table`: the model's value beside a published one (None where a
    point failed)."""

    published: PublishedValue
    model_value: float | None
    model_load: float
    status: str

    def as_dict(self) -> dict[str, Any]:
        p = self.published
        out: dict[str, Any] = to_jsonable({"test": p.test, "quantity": p.quantity, "flexion_deg": p.flexion_deg,
                                           "published_load": p.load, "published_value": p.value,
                                           "subjects": p.subjects, "source": p.source, "model_load": self.model_load,
                                           "model_value": self.model_value, "status": self.status})
        return out


@dataclass(frozen=True, slots=True)
class LaxityTable3D(StatusMixin):
    """The 3D bench for one ligament set: rows against :data:`PUBLISHED`, the curves they came
    from, and the passive path."""

    ligament_set: str
    rows: tuple[LaxityRow3D, ...]
    curves: tuple[LaxityCurve3D, ...]
    passive_path: PassivePath3D | None
    status: lk.SolverStatus
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = to_jsonable({
            "ligament_set": self.ligament_set, "rows": [r.as_dict() for r in self.rows],
            "curves": [c.as_dict() for c in self.curves],
            "passive_path": None if self.passive_path is None else self.passive_path.as_dict(),
            "status": self.status_value, "message": self.message})
        return out


def _model_value(p: PublishedValue, curves: Mapping[tuple[str, float], LaxityCurve3D]) -> tuple[float | None, float, str]:
    """The model's counterpart of a published value: the same quantity at the same flexion, at the
    published load (or, where none is stated, at the bench's largest load of that test)."""
    c = curves.get((p.test, p.flexion_deg))
    if c is None:
        return None, math.nan, "not run"
    loads = c.loads
    load = p.load if p.load is not None else float(np.max(loads))
    if p.quantity == "total":
        if not (np.any(np.isclose(loads, load)) and np.any(np.isclose(loads, -load))):
            return None, load, "load not run"
        v = c.at(load) - c.at(-load)
        return (None if not math.isfinite(v) else abs(v)), load, c.status_value
    sign = 1.0 if p.quantity in ("anterior", "external", "varus") else -1.0
    if not np.any(np.isclose(loads, sign * load)):
        return None, load, "load not run"
    v = c.at(sign * load) * sign
    return (None if not math.isfinite(v) else v), load, c.status_value


#: The bench of :func:`laxity_table`: (test, flexion [deg], loads [N | N m]).
DEFAULT_PLAN: tuple[tuple[str, float, tuple[float, ...]], ...] = (
    *(("drawer", a, (*DEFAULT_DRAWER_N, 200.0)) for a in (0.0, 20.0, 25.0, 30.0, 75.0, 90.0)),
    ("rotation", 30.0, (1.0, 3.0, 4.0, 5.0)), ("varus_valgus", 0.0, DEFAULT_VARUS_NM),
    ("varus_valgus", 30.0, DEFAULT_VARUS_NM))


def laxity_table(ligament_set: str = "schutte", *, geometry: k3.Knee3DGeometry | None = None,
                 plan: Sequence[tuple[str, float, Sequence[float]]] = DEFAULT_PLAN, path: bool = True,
                 path_flexions_deg: Sequence[float] = tuple(range(0, 91, 15))) -> LaxityTable3D:
    """Run the 3D bench ``plan`` for ``ligament_set`` and set it beside :data:`PUBLISHED` (rows
    whose test the plan does not run say so): by default drawer at 0, 20, 25, 30, 75 and 90 deg
    (22-134 N, and 200 N for Markolf's +-200 N total), rotation at 30 deg (1, 3, 4, 5 N m),
    varus-valgus at 0 and 30 deg (2, 5, 10 N m), and the passive path."""
    knee = k3.build_knee_3d(k3.Knee3DConfig(ligament_set=ligament_set, geometry=geometry))
    curves = {(t, float(a)): laxity_curve(knee, t, float(a), loads) for t, a, loads in plan}
    rows = tuple(LaxityRow3D(p, *_model_value(p, curves)) for p in PUBLISHED)
    pp = passive_path_3d(knee, path_flexions_deg) if path else None
    parts: list[StatusMixin] = [*curves.values(), *([pp] if pp is not None else [])]
    bad = [x for x in parts if not x.converged]
    return LaxityTable3D(ligament_set, rows, tuple(curves.values()), pp,
                       lk.SolverStatus.CONVERGED if not bad else lk.SolverStatus.MAX_ITER,
                       "converged" if not bad else f"{len(bad)} parts did not converge; first: {bad[0].failure_message()}")


@dataclass(frozen=True)
class Knee3DBenchKnee:
    """The 3D knee as a :class:`knee_models.laxity.LaxityKnee` (issue 12's bench): gravity off,
    the flexion held by the chain's flexion joint, the drawer through the tibial centre of mass
    along the tibial antero-posterior axis, contact coordinates = the antero-posterior positions of
    the two tibial contacts (tibial frame). The bench's contacts are bilateral (a pulling one is
    reported infeasible); :func:`laxity_curve` here opens them instead."""

    knee: k3.Knee3D
    model: lk.Model
    name: str
    drawer_points: tuple[str, str] = ("tibia_com", "tibia_anterior")
    contact_pairs: tuple[str, ...] = k3.CONDYLES

    def flexion_inputs(self, flexion_deg: float) -> dict[str, float]:
        joint = "flexion" if self.knee.config.coordinates == "grood_suntay" else "phi"
        return {joint: math.radians(float(flexion_deg))}

    def configuration(self, flexion_deg: float) -> FloatArray:
        return passive_configuration(self.knee, float(flexion_deg))

    def contact_coordinates(self, q: FloatArray) -> dict[str, float]:
        return {f"{c}_tibial_contact_x": float(x) for c, x in _tibial_contact_x(self.knee, q).items()}


def bench_knee(config: k3.Knee3DConfig | None = None) -> Knee3DBenchKnee:
    """The 3D knee of ``config`` for :mod:`knee_models.laxity` (gravity off)."""
    knee = k3.build_knee_3d(replace(config or k3.Knee3DConfig(), gravity_F=(0.0, 0.0, 0.0)),
                            points={"tibia_anterior": (0.01, 0.0, 0.0)})
    return Knee3DBenchKnee(knee, knee.model, f"knee_3d_{knee.config.ligament_set}")


__all__ = ["Knee3DBenchKnee", "bench_knee", "PublishedValue", "PUBLISHED", "LaxityPoint3D", "LaxityCurve3D", "PassivePath3D", "LaxityRow3D", "LaxityTable3D",
           "laxity_curve", "passive_configuration", "passive_path_3d", "laxity_table", "TESTS"]
