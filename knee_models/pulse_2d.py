"""Pulse experiments on the 2D knee of :mod:`knee_models.engin_2d` (seed 000 section 3.3, seed 001):
the response to an external pulse through the tibial mass centre, perpendicular to the tibial long
axis; the method comparison of seed 000 Table 3.1; the seed-001 findings table.

Every run comes from :func:`linkage.simulate` with :func:`knee_models.engin_2d.simulation_options`
(the contact unilateral, with event hysteresis). What the runs show is in
``knee_models/docs/engin_2d_findings.md``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.clitools import to_jsonable
from linkage.results import StatusMixin

from .engin_2d import DEFAULT_SETUP, JOINT, PAIR, EnginKnee, LigamentSetup, build_knee, simulation_options

FloatArray = NDArray[np.float64]

SHAPES = ("rectangular", "exp-sine")


def pulse_waveform(shape: str, amplitude_N: float, duration_s: float) -> lk.RectangularPulse | lk.DecayingSinePulse:
    """The external pulse: 'rectangular' (:class:`linkage.RectangularPulse`) or 'exp-sine'
    (:class:`linkage.DecayingSinePulse`, ASSUMED form A exp(-t / (t0 / 2)) sin(pi t / t0) on
    [0, t0]: the seeds do not print the envelope, knee_parameters.md section 1.5).

    Raises
    ------
    linkage.ModelError
        Unknown shape or non-positive duration.
    """
    if shape == "rectangular":
        return lk.RectangularPulse(float(amplitude_N), float(duration_s))
    if shape in ("exp-sine", "exp_sine", "decaying-sine"):
        return lk.DecayingSinePulse(float(amplitude_N), float(duration_s))
    raise lk.ModelError(f"unknown pulse shape {shape!r}; known: {list(SHAPES)}")


@dataclass(frozen=True, slots=True)
class OpenInterval:
    """The joint open (tibia in free flight) from ``t_open_s`` to ``t_close_s`` [s] (None: still
    open at the end of the run)."""

    t_open_s: float
    t_close_s: float | None


@dataclass(frozen=True, slots=True)
class PulseResponse(StatusMixin):
    """Response of the knee to one pulse (series all shape (n,), SI units and degrees where named).

    ``flexion_deg``: knee flexion (negative = hyperextension); ``contact_force_N``: normal
    tibio-femoral force (compressive positive, 0 while open); ``ligament_force_N`` /
    ``ligament_length_m``: mapping ligament (bundle) -> series; ``ligament_groups``: group (ACL,
    PCL, MCL, LCL, capsule) -> its bundles; ``femoral_contact_x_m`` / ``tibial_contact_u_m``:
    contact abscissae on each profile (last contact values while open); ``tibia_com_m`` (n, 2);
    ``peak_contact_force_N``; ``peak_group_force_N``: peak of each group's summed tension;
    ``max_extension_deg``: largest extension swept from the start (start flexion - least flexion);
    ``max_hyperextension_deg``: largest hyperextension reached (0 if none); ``turning_point_s``:
    when the extension reverses (:func:`turning_point`; None if not reached) and
    ``extension_at_turning_point_deg`` the extension swept until then; ``events``,
    ``open_intervals``: contact openings/closings; ``min_contact_force_N``: the least normal force
    recorded while closed (release instants excluded: the force recorded there is the one that
    opened the joint); ``start_free_slide_m``: the start state's all-slack range; ``status``,
    ``message``, ``wall_time_s``, ``steps``, ``newton_iterations`` (total, newmark),
    ``max_closure_residual``; ``simulation``: the run itself (for :mod:`linkage.view`)."""

    setup: str
    shape: str
    amplitude_N: float
    duration_s: float
    method: str
    integrator: str
    dt_s: float
    t_s: FloatArray
    flexion_deg: FloatArray
    contact_force_N: FloatArray
    ligament_force_N: Mapping[str, FloatArray]
    ligament_length_m: Mapping[str, FloatArray]
    ligament_groups: Mapping[str, tuple[str, ...]]
    femoral_contact_x_m: FloatArray
    tibial_contact_u_m: FloatArray
    tibia_com_m: FloatArray
    peak_contact_force_N: float
    peak_group_force_N: Mapping[str, float]
    max_extension_deg: float
    max_hyperextension_deg: float
    turning_point_s: float | None
    extension_at_turning_point_deg: float | None
    events: tuple[lk.ContactEvent, ...]
    open_intervals: tuple[OpenInterval, ...]
    min_contact_force_N: float
    start_free_slide_m: float
    max_closure_residual: float
    steps: int
    newton_iterations: int
    wall_time_s: float
    status: lk.SolverStatus
    message: str = ""
    simulation: lk.SimulationResult | None = dataclasses.field(default=None, repr=False, compare=False)

    def group_force_N(self, group: str) -> FloatArray:
        """Summed tension (n,) [N] of a group's bundles.

        Raises
        ------
        linkage.ModelError
            Unknown group.
        """
        if group not in self.ligament_groups:
            raise lk.ModelError(f"unknown ligament group {group!r}; known: {sorted(self.ligament_groups)}")
        return np.asarray(np.sum([self.ligament_force_N[n] for n in self.ligament_groups[group]], axis=0), dtype=float)

    def group_length_m(self, group: str) -> FloatArray:
        """Mean length (n,) [m] of a group's bundles."""
        if group not in self.ligament_groups:
            raise lk.ModelError(f"unknown ligament group {group!r}; known: {sorted(self.ligament_groups)}")
        return np.asarray(np.mean([self.ligament_length_m[n] for n in self.ligament_groups[group]], axis=0), dtype=float)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (the keys of ``arthrolab knee pulse --json``)."""
        doc: dict[str, Any] = to_jsonable({
            "setup": self.setup, "shape": self.shape, "amplitude_N": self.amplitude_N,
            "duration_s": self.duration_s, "method": self.method, "integrator": self.integrator,
            "dt_s": self.dt_s, "t_s": self.t_s, "flexion_deg": self.flexion_deg,
            "contact_force_N": self.contact_force_N, "ligament_force_N": dict(self.ligament_force_N),
            "ligament_length_m": dict(self.ligament_length_m),
            "ligament_groups": {k: list(v) for k, v in self.ligament_groups.items()},
            "femoral_contact_x_m": self.femoral_contact_x_m, "tibial_contact_u_m": self.tibial_contact_u_m,
            "peak_contact_force_N": self.peak_contact_force_N,
            "peak_ligament_force_N": {k: float(np.max(v)) for k, v in self.ligament_force_N.items()},
            "peak_group_force_N": dict(self.peak_group_force_N),
            "max_extension_deg": self.max_extension_deg, "max_hyperextension_deg": self.max_hyperextension_deg,
            "turning_point_s": self.turning_point_s,
            "extension_at_turning_point_deg": self.extension_at_turning_point_deg,
            "events": [{"t_s": e.t, "pair": e.pair, "kind": e.kind} for e in self.events],
            "open_intervals": [{"t_open_s": o.t_open_s, "t_close_s": o.t_close_s} for o in self.open_intervals],
            "min_contact_force_N": self.min_contact_force_N, "start_free_slide_m": self.start_free_slide_m,
            "max_closure_residual": self.max_closure_residual, "steps": self.steps,
            "newton_iterations": self.newton_iterations, "wall_time_s": self.wall_time_s,
            "status": self.status.value, "message": self.message,
        })
        return doc


def _open_intervals(events: Sequence[lk.ContactEvent]) -> tuple[OpenInterval, ...]:
    out: list[OpenInterval] = []
    t_open: float | None = None
    for e in events:
        if e.pair != PAIR:
            continue
        if e.kind == "release" and t_open is None:
            t_open = e.t
        elif e.kind == "engage" and t_open is not None:
            out.append(OpenInterval(t_open, e.t))
            t_open = None
    if t_open is not None:
        out.append(OpenInterval(t_open, None))
    return tuple(out)


#: The flexion must rise this much [deg] above its least value so far for the motion to count as
#: reversed (a re-contact or a grazing bounce can stall the extension for a few steps).
TURNING_POINT_BAND_DEG = 0.5


def _reversal(flexion_deg: FloatArray, band_deg: float) -> tuple[int, int] | None:
    """(index of the least flexion, index where the flexion first rises ``band_deg`` above it)."""
    k_min = 0
    for k in range(1, len(flexion_deg)):
        if flexion_deg[k] < flexion_deg[k_min]:
            k_min = k
        elif flexion_deg[k] > flexion_deg[k_min] + band_deg:
            return (k_min, k) if k_min > 0 else None
    return None


def turning_point(t_s: FloatArray, flexion_deg: FloatArray, band_deg: float = TURNING_POINT_BAND_DEG
                  ) -> tuple[float | None, int | None]:
    """The turning point of an extension (seed 001: "the direction of motion reverses"): the
    sample of least flexion reached before the flexion first rises ``band_deg`` [deg] above its
    least value so far; (time [s], index), or (None, None) if the run does not reverse."""
    rev = _reversal(flexion_deg, band_deg)
    return (float(t_s[rev[0]]), rev[0]) if rev is not None else (None, None)


def response_from_result(knee: EnginKnee, res: lk.SimulationResult, *, shape: str = "", amplitude_N: float = 0.0,
                         duration_s: float = 0.0, dt_s: float = 0.0, t_end_s: float | None = None) -> PulseResponse:
    """Post-process a :class:`linkage.SimulationResult` of a built knee (model ``res.model``).

    A run that reports success but stopped short of ``t_end_s`` is returned with status MAX_ITER
    and a message saying so."""
    model = res.model if res.model is not None else knee.model
    data = model.create_data()
    n = len(res.t)
    names = knee.setup.ligament_names
    flex, xc, uc, com = np.empty(n), np.empty(n), np.empty(n), np.empty((n, 2))
    # ligament tensions and lengths as the simulation recorded them (no re-evaluation)
    forces = {L: np.array(res.element_forces[L], dtype=float) for L in names}
    lengths = {L: np.array(res.element_lengths[L], dtype=float) for L in names}
    for i, q in enumerate(res.q):
        jv = lk.joint_values(model, q, data=data)[JOINT]
        flex[i] = -math.degrees(float(jv[2]))
        com[i] = jv[:2]
        cp = lk.contact_parameters(model, q)[PAIR]
        xc[i], uc[i] = float(cp[0][0]), float(cp[1][0])
    N = np.array(res.contact_forces[PAIR], dtype=float)
    opens = _open_intervals(res.events)
    closed = np.ones(n, dtype=bool)
    for o in opens:      # open, and the release instant itself (its recorded force is what opened it)
        closed &= ~((res.t >= o.t_open_s - 1e-12) & ((res.t < o.t_close_s) if o.t_close_s is not None else True))
    t_turn, k_turn = turning_point(np.asarray(res.t), flex)
    start = float(flex[0])
    groups = knee.setup.groups
    status, message = res.status, res.message
    if t_end_s is not None and status is lk.SolverStatus.CONVERGED and res.t[-1] < t_end_s - 1e-9:
        status = lk.SolverStatus.MAX_ITER
        message = (f"run stopped at t = {res.t[-1]:.6g} s before t_end = {t_end_s:.6g} s after "
                   f"{len(res.events)} contact events")
    return PulseResponse(
        knee.setup.name, shape, float(amplitude_N), float(duration_s), res.method, res.integrator, float(dt_s),
        np.array(res.t), flex, N, forces, lengths, groups, xc, uc, com, float(np.max(N)),
        {g: float(np.max(np.sum([forces[b] for b in bs], axis=0))) for g, bs in groups.items()},
        float(start - np.min(flex)), float(max(0.0, -np.min(flex))), t_turn,
        None if k_turn is None else float(start - flex[k_turn]), tuple(res.events), opens,
        float(np.min(N[closed])) if np.any(closed) else 0.0, knee.start_free_slide_m, res.max_closure_residual,
        int(res.steps), int(np.sum(res.newton_iterations)), float(res.wall_time_s), status, message, res)


#: How long [s] past its turning point a response is evaluated by :func:`past_turning_point`.
TURNING_MARGIN_S = 0.02


def past_turning_point(knee: EnginKnee, resp: PulseResponse, margin_s: float = TURNING_MARGIN_S) -> PulseResponse:
    """The response over [0, turning point + ``margin_s``] [s] (at least to where the reversal is
    confirmed, :data:`TURNING_POINT_BAND_DEG`; seed 001's events of interest end at
    the turning point; a run left going may rebound into deep flexion and leave the femoral profile
    later). Peaks and events are those of that window; a failure of the run AFTER the window is not
    a failure of the window (the message says where the run ended). A response without a turning
    point (or whose run failed before the window's end) is returned unchanged.

    Parameters
    ----------
    knee : EnginKnee
        The knee the response was run on.
    resp : PulseResponse
        Carrying its simulation.
    margin_s : float
        Time kept past the turning point [s].
    """
    sim = resp.simulation
    rev = _reversal(resp.flexion_deg, TURNING_POINT_BAND_DEG)
    if sim is None or rev is None:
        return resp
    # the window keeps the sample that confirms the reversal, so the turning point stays in it
    t_end = max(float(resp.t_s[rev[0]]) + margin_s, float(resp.t_s[rev[1]]))
    if t_end >= float(sim.t[-1]):
        return resp
    n = int(np.searchsorted(sim.t, t_end, side="right"))
    steps = max(n - 1, 0)
    ended = "" if sim.converged else f"; the run went on and {sim.status.value} at t = {float(sim.t[-1]):.4g} s: {sim.message}"
    cut = dataclasses.replace(
        sim, t=np.array(sim.t[:n]), q=np.array(sim.q[:n]), v=np.array(sim.v[:n]), kinetic_J=np.array(sim.kinetic_J[:n]),
        potential_J=np.array(sim.potential_J[:n]),
        energy_J=None if sim.energy_J is None else np.array(sim.energy_J[:n]),
        closure_residual=np.array(sim.closure_residual[:n]),
        contact_forces={k: np.array(v[:n]) for k, v in sim.contact_forces.items()},
        element_forces={k: np.array(v[:n]) for k, v in sim.element_forces.items()},
        element_lengths={k: np.array(v[:n]) for k, v in sim.element_lengths.items()},
        newton_iterations=np.array(sim.newton_iterations[:steps]),
        events=tuple(e for e in sim.events if e.t <= float(sim.t[n - 1])), steps=steps,
        status=lk.SolverStatus.CONVERGED,
        message=f"evaluated to {float(sim.t[n - 1]):.4g} s (past the turning point at {resp.turning_point_s:.4g} s){ended}")
    return response_from_result(knee, cut, shape=resp.shape, amplitude_N=resp.amplitude_N, duration_s=resp.duration_s,
                                dt_s=resp.dt_s)


def pulse_response(setup: LigamentSetup | None = None, *, shape: str = "rectangular", amplitude_N: float = 100.0,
                   duration_s: float = 0.15, t_end_s: float | None = None, method: str = "mde",
                   integrator: str = "rk4", dt_s: float = 1e-4, start_flexion_deg: float = 55.0,
                   mass_kg: float = 4.0, inertia_kg_m2: float = 0.1, gravity: bool = False,
                   restitution: float = 0.0, output_every: int = 1,
                   knee: EnginKnee | None = None, backend: str = "auto") -> PulseResponse:
    """Response to an external pulse through the tibial mass centre, perpendicular to the tibial
    long axis, pushing anteriorly (it extends the knee), from rest in the set-up's start state at
    ``start_flexion_deg`` (seed 000 section 3.3, seed 001 Figs 5-9).

    Parameters
    ----------
    setup : LigamentSetup, optional
        Default :data:`knee_models.engin_2d.DEFAULT_SETUP`.
    shape : {'rectangular', 'exp-sine'}
    amplitude_N : float
        Pulse amplitude [N] (seeds: 20-180).
    duration_s : float
        Pulse duration [s] (seeds: 0.05, 0.10, 0.15).
    t_end_s : float, optional
        Length of the run [s] (default: the pulse duration).
    method, integrator : str
        'newmark' | 'ede' | 'mde' and 'euler' | 'semi_implicit_euler' | 'rk4' (see :func:`linkage.simulate`).
    dt_s : float
        Time step [s] (seed 001: 1e-4).
    start_flexion_deg, mass_kg, inertia_kg_m2, gravity
        See :func:`knee_models.engin_2d.build_knee`.
    restitution : float
        Coefficient at re-contact after a separation (default 0: perfectly plastic).
    output_every : int
        Keep every n-th step in the series.
    knee : EnginKnee, optional
        A knee already built with this pulse's set-up but WITHOUT the pulse load (its start state is
        reused; the pulse is added here).
    backend : str
        Numerics of the run (see :func:`linkage.simulate`; default 'auto').

    Returns
    -------
    PulseResponse
        With ``status`` from the simulation (a failed run returns its history so far).

    Raises
    ------
    linkage.ModelError
        Unknown shape / method / integrator, non-positive amplitude, duration or step.
    """
    setup = DEFAULT_SETUP if setup is None else setup
    if not (math.isfinite(amplitude_N) and amplitude_N > 0):
        raise lk.ModelError(f"pulse amplitude must be positive, got {amplitude_N!r} N")
    wave = pulse_waveform(shape, amplitude_N, duration_s)
    load = lk.TimeForce("pulse", "tibia_com", wave, (1.0, 0.0, 0.0), frame="body")
    if knee is None:
        knee = build_knee(setup, start_flexion_deg=start_flexion_deg, mass_kg=mass_kg, inertia_kg_m2=inertia_kg_m2,
                          gravity=gravity, extra_elements=(load,))
    else:
        b = lk.LinkageBuilder.from_linkage(knee.linkage)
        b.add_element(load)
        lin = b.build()
        knee = dataclasses.replace(knee, linkage=lin, model=lin.compile())
    t_end = duration_s if t_end_s is None else t_end_s
    opts = dataclasses.replace(simulation_options(method, integrator, restitution=restitution),
                               output_every=int(output_every))
    res = lk.simulate(knee.model, knee.q0, None, t_end, dt_s, opts, backend=backend)
    return response_from_result(knee, res, shape=shape, amplitude_N=amplitude_N, duration_s=duration_s, dt_s=dt_s,
                                t_end_s=t_end)


# ====================================================================== Table 3.1
TABLE_3_1_RUNS = (("mde", "rk4"), ("mde", "euler"), ("mde", "semi_implicit_euler"), ("ede", "rk4"), ("ede", "euler"),
                  ("ede", "semi_implicit_euler"), ("newmark", "-"))
#: Seed 000 Table 3.1: % variation of the maxima from RK4 + MDE (contact, ACL, extension) and the
#: 1993 execution times [min:s] on an IBM PS/2. The seed names its first-order method "Euler"
#: without saying which update; its numbers are shown beside both the explicit and the
#: semi-implicit (Euler-Cromer) rows.
TABLE_3_1_SEED: Mapping[str, tuple[float, float, float, str]] = {
    "mde/euler": (0.1, 0.1, 0.02, "1:05"), "ede/rk4": (0.1, 0.1, 0.5, "3:35"), "ede/euler": (2.5, 2.1, 3.4, "1:06"),
    "mde/rk4": (0.0, 0.0, 0.0, "3:31"), "mde/semi_implicit_euler": (0.1, 0.1, 0.02, "1:05"),
    "ede/semi_implicit_euler": (2.5, 2.1, 3.4, "1:06")}


@dataclass(frozen=True, slots=True)
class MethodRow(StatusMixin):
    """One row of :func:`method_comparison`: peaks of the contact force and the ACL (summed
    bundles), the extension swept until the turning point, and their % deviation from RK4 + MDE
    (NaN where a run failed or did not reach its turning point)."""

    method: str
    integrator: str
    peak_contact_force_N: float
    peak_acl_force_N: float
    extension_at_turning_point_deg: float
    turning_point_s: float
    contact_dev_pct: float
    acl_dev_pct: float
    extension_dev_pct: float
    joint_openings: int
    wall_time_s: float
    steps: int
    status: lk.SolverStatus
    message: str = ""


@dataclass(frozen=True, slots=True)
class MethodComparison(StatusMixin):
    """Seed 000 Table 3.1 on this machine; ``rows`` in :data:`TABLE_3_1_RUNS` order."""

    setup: str
    rows: tuple[MethodRow, ...]
    shape: str
    amplitude_N: float
    duration_s: float
    t_end_s: float
    dt_s: float
    status: lk.SolverStatus
    message: str = ""

    def row(self, method: str, integrator: str) -> MethodRow:
        """The row of ``method`` / ``integrator`` (any integrator for newmark).

        Raises
        ------
        linkage.ModelError
            No such row.
        """
        for r in self.rows:
            if r.method == method and (r.integrator == integrator or method == "newmark"):
                return r
        raise lk.ModelError(f"no row {method}/{integrator}; rows: {[(r.method, r.integrator) for r in self.rows]}")


def method_comparison(setup: LigamentSetup | None = None, *, shape: str = "rectangular", amplitude_N: float = 100.0,
                      duration_s: float = 0.05, t_end_s: float = 0.4, dt_s: float = 1e-4,
                      runs: Sequence[tuple[str, str]] = TABLE_3_1_RUNS) -> MethodComparison:
    """Seed 000 Table 3.1: the same pulse solved by EDE / MDE x explicit Euler / semi-implicit
    Euler / RK4 and Newmark (seed 001's iterative method); peaks of contact force and ACL force and
    the extension at the turning point, relative to RK4 + MDE, with wall times. Each run is made
    to ``t_end_s`` and evaluated up to :data:`TURNING_MARGIN_S` past its own turning point
    (:func:`past_turning_point`). A run that fails before that, or does not turn within
    ``t_end_s``, has NaN values and its status."""
    setup = DEFAULT_SETUP if setup is None else setup
    knee = build_knee(setup)
    out: dict[tuple[str, str], PulseResponse] = {}
    for m, i in runs:
        r = pulse_response(setup, shape=shape, amplitude_N=amplitude_N, duration_s=duration_s, t_end_s=t_end_s,
                           method=m, integrator="rk4" if i == "-" else i, dt_s=dt_s, knee=knee)
        out[(m, i)] = past_turning_point(knee, r)
    ref = out.get(("mde", "rk4"))

    def peak_acl(r: PulseResponse) -> float:
        return r.peak_group_force_N.get("ACL", math.nan)

    def dev(x: float, r: float) -> float:
        return 100.0 * (x - r) / r if (math.isfinite(x) and math.isfinite(r) and abs(r) > 1e-12) else math.nan

    rows = []
    ref_vals = (math.nan,) * 3
    if ref is not None and ref.converged and ref.extension_at_turning_point_deg is not None:
        ref_vals = (ref.peak_contact_force_N, peak_acl(ref), ref.extension_at_turning_point_deg)
    for (m, i), r in out.items():
        ok = r.converged and r.extension_at_turning_point_deg is not None
        status = r.status if not r.converged else (lk.SolverStatus.CONVERGED if ok else lk.SolverStatus.MAX_ITER)
        msg = r.message if (not r.converged or ok) else f"no turning point within {t_end_s:g} s"
        ext = r.extension_at_turning_point_deg
        vals = (r.peak_contact_force_N, peak_acl(r), ext) if (ok and ext is not None) else (math.nan,) * 3
        devs = [dev(a, b) for a, b in zip(vals, ref_vals)]
        rows.append(MethodRow(m, i, vals[0], vals[1], vals[2],
                              r.turning_point_s if r.turning_point_s is not None else math.nan,
                              devs[0], devs[1], devs[2], len(r.open_intervals), r.wall_time_s, r.steps, status, msg))
    bad = [r for r in rows if not r.converged]
    return MethodComparison(setup.name, tuple(rows), shape, float(amplitude_N), float(duration_s), float(t_end_s),
                            float(dt_s), bad[0].status if bad else lk.SolverStatus.CONVERGED,
                            f"{len(bad)} runs failed or ended early: " + "; ".join(
                                f"{r.method}/{r.integrator}: {r.message}" for r in bad) if bad else "converged")


# ====================================================================== seed 001 findings
@dataclass(frozen=True, slots=True)
class Finding(StatusMixin):
    """One finding of seed 001 rerun: ``key``, the seed's ``statement``, the ``criterion`` we test it
    by, ``reproduced`` (None: the runs failed), the ``numbers`` behind it and ``status``."""

    key: str
    statement: str
    criterion: str
    reproduced: bool | None
    numbers: Mapping[str, float | None]
    status: lk.SolverStatus
    message: str = ""


@dataclass(frozen=True, slots=True)
class FindingsTable(StatusMixin):
    """The seed-001 findings on one set-up (:func:`seed_001_findings`)."""

    setup: str
    findings: tuple[Finding, ...]
    dt_s: float
    method: str
    status: lk.SolverStatus
    message: str = ""

    def finding(self, key: str) -> Finding:
        for f in self.findings:
            if f.key == key:
                return f
        raise lk.ModelError(f"no finding {key!r}; known: {[f.key for f in self.findings]}")

    def as_dict(self) -> dict[str, Any]:
        doc: dict[str, Any] = to_jsonable({
            "setup": self.setup, "dt_s": self.dt_s, "method": self.method, "status": self.status.value,
            "message": self.message,
            "findings": [{"key": f.key, "statement": f.statement, "criterion": f.criterion,
                          "reproduced": f.reproduced, "numbers": dict(f.numbers), "status": f.status.value,
                          "message": f.message} for f in self.findings]})
        return doc


#: The pulses of the findings (seed 001 Figs 5-7): 100 N / 0.15 s rectangular (Fig 5a), 100 N at
#: 0.05 / 0.10 / 0.15 s (Fig 6a), 20-180 N at 0.10 s (Fig 7a); each run for 0.4 s, past its turning point.
FINDINGS_AMPLITUDES_N = (20.0, 60.0, 100.0, 140.0, 180.0)
FINDINGS_DURATIONS_S = (0.05, 0.10, 0.15)
FINDINGS_T_END_S = 0.4
#: Seed 001: "up to 6 deg of hyperextension was allowed for illustrative purposes; 1 to 3 deg is
#: anatomically tolerable".
SEED_HYPEREXTENSION_DEG = 6.0


def seed_001_findings(setup: LigamentSetup | None = None, *, dt_s: float = 1e-4, method: str = "mde",
                      t_end_s: float = FINDINGS_T_END_S, amplitudes_N: Sequence[float] = FINDINGS_AMPLITUDES_N,
                      durations_s: Sequence[float] = FINDINGS_DURATIONS_S) -> FindingsTable:
    """Rerun seed 001's findings on a set-up: each marked reproduced or not, with the numbers (see
    :class:`Finding`). Pulses: rectangular, from the 55 deg start, run ``t_end_s`` [s] and evaluated to
    :data:`TURNING_MARGIN_S` past their turning point (:func:`past_turning_point`): 100 N x
    0.15 s (the length, force, contact-path and hyperextension findings), ``amplitudes_N`` [N] x
    0.10 s and 100 N x ``durations_s`` [s] (the turning-point trends; fewer than two pulses leave a
    trend unevaluated)."""
    setup = DEFAULT_SETUP if setup is None else setup
    knee = build_knee(setup)
    runs: dict[tuple[float, float], PulseResponse] = {}
    for A, D in {(100.0, 0.15), *((100.0, float(d)) for d in durations_s), *((float(a), 0.10) for a in amplitudes_N)}:
        runs[(A, D)] = past_turning_point(knee, pulse_response(setup, amplitude_N=A, duration_s=D, t_end_s=t_end_s,
                                                               method=method, dt_s=dt_s, knee=knee))
    out: list[Finding] = []
    main = runs[(100.0, 0.15)]

    def failed(key: str, statement: str, criterion: str, rs: Sequence[PulseResponse]) -> Finding | None:
        bad = [r for r in rs if not r.converged]
        if bad:
            return Finding(key, statement, criterion, None, {}, bad[0].status,
                           f"{bad[0].amplitude_N:g} N / {bad[0].duration_s:g} s: {bad[0].message}")
        return None

    def on_main_run(key: str, statement: str, criterion: str,
                    judge: Callable[[], tuple[bool, Mapping[str, float | None]]]) -> Finding:
        """A finding judged on the 100 N / 0.15 s run by ``judge() -> (reproduced, numbers)``
        (that run's failure if it failed)."""
        f = failed(key, statement, criterion, [main])
        if f is not None:
            return f
        reproduced, numbers = judge()
        return Finding(key, statement, criterion, reproduced, numbers, lk.SolverStatus.CONVERGED)

    k_turn = (turning_point(main.t_s, main.flexion_deg)[1] if main.converged else None)
    k_end = int(np.argmin(main.flexion_deg)) if k_turn is None else k_turn

    def length_changes() -> tuple[bool, Mapping[str, float | None]]:
        ch = {g: float(main.group_length_m(g)[k_end] / main.group_length_m(g)[0] - 1.0) for g in main.ligament_groups}
        ok = all(ch.get(g, 0.0) > 0 for g in ("ACL", "MCL", "LCL")) and ch.get("PCL", 0.0) < 0
        return ok, {f"{g}_change_pct": 100.0 * v for g, v in ch.items()}
    out.append(on_main_run(
        "length_changes", "ACL, MCL and LCL lengthen and the PCL shortens when the knee is extended dynamically",
        "mean bundle length of each group at the turning point vs the start, 100 N / 0.15 s", length_changes))

    def acl_above_collaterals() -> tuple[bool, Mapping[str, float | None]]:
        P = main.peak_group_force_N
        coll = max(P.get("MCL", 0.0), P.get("LCL", 0.0))
        ratio = P.get("ACL", 0.0) / coll if coll > 0 else math.inf
        return ratio > 2.0, {"peak_ACL_N": P.get("ACL"), "peak_MCL_N": P.get("MCL"), "peak_LCL_N": P.get("LCL"),
                             "ratio": ratio}
    out.append(on_main_run(
        "acl_above_collaterals", "the ACL carries substantially more load than the LCL and the MCL",
        "peak ACL tension > 2 x the larger collateral peak, 100 N / 0.15 s", acl_above_collaterals))

    def acl_comparable_to_contact() -> tuple[bool, Mapping[str, float | None]]:
        acl = main.peak_group_force_N.get("ACL", 0.0)
        ratio = main.peak_contact_force_N / acl if acl > 0 else math.inf
        return 1.0 / 3.0 <= ratio <= 3.0, {"peak_contact_N": main.peak_contact_force_N, "peak_ACL_N": acl,
                                           "ratio": ratio}
    out.append(on_main_run(
        "acl_comparable_to_contact", "the ACL force and the contact force are comparable",
        "peak contact force / peak ACL tension within [1/3, 3], 100 N / 0.15 s", acl_comparable_to_contact))

    def contact_paths_differ() -> tuple[bool, Mapping[str, float | None]]:
        dx = abs(float(main.femoral_contact_x_m[k_end] - main.femoral_contact_x_m[0]))
        du = abs(float(main.tibial_contact_u_m[k_end] - main.tibial_contact_u_m[0]))
        return dx > 1e-3 and du > 1e-3 and abs(dx - du) > 1e-3, {"femoral_travel_mm": 1e3 * dx,
                                                                  "tibial_travel_mm": 1e3 * du}
    out.append(on_main_run(
        "contact_paths_differ", "the femoral and tibial contact paths differ (rolling and sliding)",
        "from the start to the turning point both contact points move > 1 mm, by amounts > 1 mm apart",
        contact_paths_differ))
    for key, statement, series, label in (
            ("turning_sooner_shorter_pulse", "for a fixed amplitude, the shorter the pulse the sooner the turning point",
             [runs[(100.0, float(d))] for d in sorted(durations_s)], "duration"),
            ("turning_sooner_smaller_amplitude", "for a given duration, the smaller the amplitude the sooner the turning point",
             [runs[(float(a), 0.10)] for a in sorted(amplitudes_N)], "amplitude")):
        crit = (f"turning-point times rise with the pulse {label} " + (
            f"(100 N; {', '.join(f'{d:g}' for d in sorted(durations_s))} s)" if label == "duration"
            else f"(0.10 s; {', '.join(f'{a:g}' for a in sorted(amplitudes_N))} N)"))
        f = failed(key, statement, crit, series)
        if f is None and len(series) < 2:
            f = Finding(key, statement, crit, None, {}, lk.SolverStatus.STOPPED, "a trend needs two pulses at least")
        if f is None:
            times = [r.turning_point_s for r in series]
            tags = [f"{r.duration_s:g}s" if label == "duration" else f"{r.amplitude_N:g}N" for r in series]
            rising: bool | None = (None if any(t is None for t in times)
                                   else bool(np.all(np.diff(np.array(times, dtype=float)) > 0)))
            f = Finding(key, statement, crit, rising, {f"turning_s_{tag}": t for tag, t in zip(tags, times)},
                        lk.SolverStatus.CONVERGED if rising is not None else lk.SolverStatus.MAX_ITER,
                        "" if rising is not None else f"a run ended before its turning point ({t_end_s:g} s)")
        out.append(f)
    out.append(on_main_run(
        "hyperextension",
        "hyperextension within a few degrees (up to 6 deg allowed for illustration, 1-3 deg tolerable)",
        f"largest hyperextension <= {SEED_HYPEREXTENSION_DEG:g} deg, 100 N / 0.15 s",
        lambda: (main.max_hyperextension_deg <= SEED_HYPEREXTENSION_DEG,
                 {"max_hyperextension_deg": main.max_hyperextension_deg})))
    bad = [x for x in out if not x.converged]
    return FindingsTable(setup.name, tuple(out), float(dt_s), method, bad[0].status if bad else lk.SolverStatus.CONVERGED,
                         f"{len(bad)} findings not evaluated" if bad else "converged")


__all__ = ["SHAPES", "pulse_waveform", "OpenInterval", "PulseResponse", "turning_point", "response_from_result",
           "past_turning_point", "TURNING_MARGIN_S",
           "pulse_response", "TABLE_3_1_RUNS", "TABLE_3_1_SEED", "MethodRow", "MethodComparison",
           "method_comparison", "Finding", "FindingsTable", "seed_001_findings", "FINDINGS_AMPLITUDES_N",
           "FINDINGS_DURATIONS_S", "SEED_HYPEREXTENSION_DEG"]
