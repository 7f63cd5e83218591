"""Running an IMP deck's own requests (EXECUTE, PRINT/LIST POSITION, VELOCITY, ACCEL, FORCE,
FREQUENCY, FIND EQUILIB, FIND DYNAMICS): :func:`run_deck` returns a :class:`DeckRun` whose tables
are in deck units, and the ``*_document`` functions give analysis results in deck units.

It lives beside the analyses because it calls them; the deck reader (:mod:`linkage.io.imp`)
sits below and never imports them.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..compiled import Model, compile_linkage
from ..constraints import joint_values, joint_variable_rows
from ..exceptions import ConvergenceError, ModelError
from ..io.imp.records import Deck
from ..io.imp.units import deck_units, joint_from_si
from ..loads import evaluate_loads
from ..model import JointType, Linkage
from ..results import SolverStatus, StatusMixin, freeze_arrays, to_jsonable
from ..spatial import Pose
from .equilibrium import equilibrium
from .mobility import MobilityOptions, MobilityResult, mobility
from .modes import natural_frequencies
from .position import ClosureResult, SweepResult, close_loops, sweep
from ._common import split_by_joint
from .simulate import SimulationOptions, simulate
from .statics import static_forces
from .velocity import acceleration, velocity

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DeckRun(StatusMixin):
    """Kinematic run of a deck (see :func:`run_deck`). Tables are in deck units: joint variables
    in degrees / deck lengths (screws: IMP's slide distance), joint rates in rad/s / length/s,
    point coordinates in deck lengths (per s, per s^2). Every table has one row per position.

    Attributes
    ----------
    input_joint : str or None
        The swept DATA POSITION joint.
    input_values : ndarray, shape (n,)
        Its value at each position reached [deg | length].
    joint_positions : mapping joint -> ndarray (n, dof)
    joint_origins : mapping joint -> ndarray (n, 3)
        Global position of link1's element origin [length].
    point_positions : mapping point -> ndarray (n, 3)
    link_positions : mapping link -> ndarray (n, 4, 4)
        Link coordinates -> global (translation in deck lengths).
    spring_lengths : mapping spring or damper -> ndarray (n,)
    joint_velocities, joint_accelerations : mapping joint -> ndarray (n, dof)
    point_velocities, point_accelerations : mapping point -> ndarray (n, 3)
    design : ClosureResult
        Closure at the design position.
    mobility : MobilityResult or None
        At the closed design position (None if it did not close).
    sweep : SweepResult or None
    status : SolverStatus
        CONVERGED when every requested position was reached and every rate was determined.
    iterations : ndarray (n,) of int
    residual_norm : ndarray (n,)
        Unit-free closure residual at each position.
    rate_status : tuple of str
        Status of the velocity / acceleration solution at each position.
    notes : tuple of str
        What was not analysed, and why (VALUE requests, FIND DYNAMICS, ...).
    length_unit_m : float
    forces : tuple of dict
        ``PRINT/LIST FORCE``: one :func:`statics_document` per analysed position (deck units).
    equilibrium : dict or None
        ``FIND EQUILIB``: :func:`equilibrium_document` of the equilibrium found.
    frequencies : tuple of dict
        ``PRINT FREQUENCY``: one :func:`modes_document` per analysed position.
    force_positions : str
        Where forces and frequencies were analysed: ``"sweep"`` (each kinematic position) or
        ``"equilibrium"`` (static mode: the equilibrium position).
    force_unit_N : float
    dynamics : dict or None
        ``FIND DYNAMICS`` with ``DATA TIME``: :func:`dynamics_document` of the simulation.
    """

    title: str
    input_joint: str | None
    input_values: FloatArray
    joint_positions: Mapping[str, FloatArray]
    joint_origins: Mapping[str, FloatArray]
    point_positions: Mapping[str, FloatArray]
    link_positions: Mapping[str, FloatArray]
    spring_lengths: Mapping[str, FloatArray]
    joint_velocities: Mapping[str, FloatArray]
    point_velocities: Mapping[str, FloatArray]
    joint_accelerations: Mapping[str, FloatArray]
    point_accelerations: Mapping[str, FloatArray]
    design: ClosureResult
    mobility: MobilityResult | None
    sweep: SweepResult | None
    status: SolverStatus
    iterations: NDArray[np.int64]
    residual_norm: FloatArray
    rate_status: tuple[str, ...]
    notes: tuple[str, ...]
    length_unit_m: float
    forces: tuple[dict[str, Any], ...] = ()
    equilibrium: dict[str, Any] | None = None
    frequencies: tuple[dict[str, Any], ...] = ()
    force_positions: str = "sweep"
    force_unit_N: float = 1.0
    dynamics: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        freeze_arrays(self, "input_values", "iterations", "residual_norm")
        for table in (self.joint_positions, self.joint_origins, self.point_positions,
                      self.link_positions, self.spring_lengths, self.joint_velocities,
                      self.point_velocities, self.joint_accelerations, self.point_accelerations):
            for arr in table.values():
                arr.setflags(write=False)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready document (plain lists and floats, non-finite numbers as None; degrees and
        deck units, named in ``units``)."""
        def tab(t: Mapping[str, FloatArray]) -> dict[str, object]:
            return {k: np.asarray(v).tolist() for k, v in t.items()}
        doc: dict[str, object] = {
            "title": self.title, "length_unit_m": self.length_unit_m,
            "units": deck_units(self.length_unit_m, self.force_unit_N),
            "status": self.status.value, "input_joint": self.input_joint,
            "input_values": self.input_values.tolist(),
            "positions": {"joints": tab(self.joint_positions), "joint_origins": tab(self.joint_origins),
                          "points": tab(self.point_positions), "links": tab(self.link_positions),
                          "springs": tab(self.spring_lengths)},
            "velocities": {"joints": tab(self.joint_velocities), "points": tab(self.point_velocities)},
            "accelerations": {"joints": tab(self.joint_accelerations),
                              "points": tab(self.point_accelerations)},
            "design": {"status": self.design.status.value, "iterations": self.design.iterations,
                       "residual_norm": self.design.residual_norm, "message": self.design.message},
            "mobility": None if self.mobility is None else self.mobility.as_dict(),
            "sweep": None if self.sweep is None else {
                "status": self.sweep.status.value, "reason": self.sweep.reason,
                "stopped_at": self.sweep.stopped_at},
            "iterations": self.iterations.tolist(), "residual_norm": self.residual_norm.tolist(),
            "rate_status": list(self.rate_status), "notes": list(self.notes),
            "force_unit_N": self.force_unit_N, "force_positions": self.force_positions,
            "forces": copy.deepcopy(list(self.forces)),
            "equilibrium": copy.deepcopy(self.equilibrium),
            "frequencies": copy.deepcopy(list(self.frequencies)),
            "dynamics": copy.deepcopy(self.dynamics),
        }
        return dict(to_jsonable(doc))


@dataclass(frozen=True, slots=True)
class _Wanted:
    """Names asked for by the requests, per object."""

    position: tuple[str, ...]
    velocity: tuple[str, ...]
    accel: tuple[str, ...]
    force: tuple[str, ...] = ()
    force_requested: bool = False
    frequency: bool = False


def _wanted(deck: Deck, notes: list[str]) -> _Wanted:
    lk = deck.linkage
    everything = tuple(j.name for j in lk.joints) + tuple(p.name for p in lk.points)
    springs = tuple(_spring_points(deck))
    names: dict[str, list[str]] = {"POSITION": [], "VELOCITY": [], "ACCEL": []}
    force: list[str] = []
    force_requested = frequency = False
    for r in deck.requests:
        if r.object in names:
            for n in r.names:
                for m in (everything + springs if n == "ALL" else (n,)):
                    if m not in names[r.object]:
                        names[r.object].append(m)
        elif r.object == "FORCE":
            force_requested = True
            for n in r.names:
                for m in (tuple(j.name for j in lk.joints) if n == "ALL" else (n,)):
                    if m not in force:
                        force.append(m)
        elif r.object == "FREQUENCY":
            frequency = True
        elif r.object != "HEADING":
            notes.append(f"line {r.line}: {r.command} {r.object} is not produced by this version")
    return _Wanted(tuple(names["POSITION"]), tuple(names["VELOCITY"]), tuple(names["ACCEL"]),
                   tuple(force), force_requested, frequency)


def _spring_points(deck: Deck) -> dict[str, tuple[str, str]]:
    """Springs and dampers between two points: name -> (p1, p2)."""
    out: dict[str, tuple[str, str]] = {}
    for f in deck.force_statements:
        if f.keyword in ("SPRING", "DAMPER") and len(f.items) == 3:
            p1, p2, name = f.items
            out[str(name)] = (str(p1), str(p2))
    return out


def _start_configuration(model: Model, deck: Deck, notes: list[str]) -> FloatArray:
    tree = {n: v for n, v in deck.pairs.items() if model.record(n).is_tree}
    for n in deck.pairs:
        if n not in tree:
            notes.append(f"DATA PAIR({n}): {n!r} is a cut joint here; its estimate is not used")
    return model.configuration_from_joints(dict(tree)) if tree else np.array(model.design_q)


def _held_inputs(deck: Deck, notes: list[str]) -> dict[str, FloatArray]:
    held: dict[str, FloatArray] = {}
    for n, (start, _, _) in list(deck.inputs.items())[1:]:
        held[n] = np.array([start])
    for n, vals in deck.motions.items():
        if all(v is not None for v in vals):
            held[n] = np.array(vals, dtype=float)
        else:
            notes.append(f"DATA MOTION({n}): partly NONE; the joint is left free")
    return held


def run_deck(deck: Deck, *, progress: Callable[[int, int], None] | None = None,
             dynamics_progress: Callable[[int, int], None] | None = None) -> DeckRun:
    """Kinematic run of a deck: design closure, mobility, then the input sweep and the requests.

    The design position is closed first (from the frames, with ``DATA PAIR`` estimates on tree
    joints), and the mobility is found there (rank tolerance ``ZERO(SYSTEM)`` when given). The
    first ``DATA POSITION`` joint is swept through start + k * increment, k = 0..nsteps
    (:func:`linkage.sweep`, branch tracking); further DATA POSITION joints are held at their start
    values, and joints with a fully numeric ``DATA MOTION`` at those values. Free generalized
    coordinates are not held constant as IMP does: they take the minimum-norm correction. At each
    position the PRINT/LIST/STORE/PLOT requests for POSITION, VELOCITY and ACCEL of joints,
    points, links (position only) and point-to-point springs / dampers (length) are evaluated,
    with ``DATA VELOCITY`` / ``DATA ACCEL`` on the swept joint (held joints at rest).

    Force analyses (deck units, see :func:`statics_document`, :func:`equilibrium_document`,
    :func:`modes_document`): ``FIND EQUILIB`` runs :func:`~linkage.analysis.equilibrium.equilibrium`
    from the design position with the DATA POSITION (and numeric DATA MOTION) joints held at
    their start values; ``PRINT/LIST FORCE`` runs :func:`~linkage.analysis.statics.static_forces`
    with those joints as inputs, at every kinematic position (kinematic mode) or at the
    equilibrium (static mode), reporting the requested joints' reactions (None for
    indeterminate components), every element and the input forces (static: no inertia loads);
    ``PRINT FREQUENCY`` runs :func:`~linkage.analysis.modes.natural_frequencies` at the same
    positions with those joints held. Other requests are listed in ``notes`` as not analysed.

    Dynamic mode (``FIND DYNAMICS``): the deck is simulated with
    :func:`~linkage.analysis.simulate.simulate`, method ``"newmark"`` (average acceleration,
    Newton-Raphson on the whole DAE), fixed step ``dtmin`` of ``DATA TIME`` up to ``tfinal``, an
    output every ``round(dtprint / dtmin)`` steps, from the state of :func:`initial_state`
    (``DATA IC``); ``DeckRun.dynamics`` holds :func:`dynamics_document` (deck units). IMP's
    adaptive step control (``ZERO(FORCE)``) is not reproduced. Without ``DATA TIME`` nothing is
    simulated (a note says so); other methods and integrators: ``arthrolab simulate``.

    Parameters
    ----------
    deck : Deck
    progress : callable (done, total) -> None, optional
        Called after each position is evaluated.
    dynamics_progress : callable (done, total) -> None, optional
        Called after each time step of a dynamic deck.

    Returns
    -------
    DeckRun
        ``status`` is not CONVERGED if the design did not close, the sweep stopped early
        (``sweep.reason``), or a rate could not be determined.
    """
    notes: list[str] = []
    model = compile_linkage(deck.linkage)
    wanted = _wanted(deck, notes)
    design = close_loops(model, _start_configuration(model, deck, notes))
    mob = None
    if design.converged:
        tol = deck.tolerances.get("SYSTEM")
        mob = mobility(model, design.q, MobilityOptions(rank_rtol=tol.value) if tol else None)
    else:
        notes.append(f"design position did not close: {design.message}")
    input_joint = next(iter(deck.inputs), None)
    held = _held_inputs(deck, notes)
    sw: SweepResult | None = None
    if not design.converged:
        qs = np.zeros((0, model.nq))
        its, norms, status = np.zeros(0, dtype=np.int64), np.zeros(0), design.status
        reached = np.zeros(0)
    elif input_joint is None:
        res = close_loops(model, design.q, held) if held else design
        qs, its, norms, status = res.q[None, :], np.array([res.iterations]), np.array([res.residual_norm]), res.status
        reached = np.zeros(0)
        if not deck.requests:
            notes.append("no DATA POSITION: the design position alone is analysed")
    else:
        start, inc, n = deck.inputs[input_joint]
        sw = sweep(model, input_joint, [start + inc * k for k in range(n + 1)], q0=design.q,
                   fixed_inputs=held)
        qs, its, norms, status, reached = sw.q, sw.iterations, sw.residual_norm, sw.status, sw.values
        if not sw.completed:
            notes.append(sw.reason)
    tables = _evaluate(model, deck, qs, wanted, input_joint, held, progress)
    bad_rates = [s for s in tables.rate_status if s != SolverStatus.CONVERGED.value]
    if status is SolverStatus.CONVERGED and bad_rates:
        status = SolverStatus(bad_rates[0])
    if SolverStatus.DIVERGED.value in tables.rate_status or not tables.finite():
        notes.append(NON_FINITE_NOTE)
        if status is SolverStatus.CONVERGED:
            status = SolverStatus.DIVERGED
    unit = deck.length_unit_m
    in_vals = (np.array([joint_from_si(deck.linkage.joint(input_joint), [v], unit)[0] for v in reached])
               if input_joint is not None else np.zeros(0))
    forces, eq_doc, freqs, where, status = _force_analyses(model, deck, qs, design, held, wanted,
                                                           status, notes)
    docs = [*forces, *freqs, *([eq_doc] if eq_doc else [])]
    if any(d.get("status") == SolverStatus.DIVERGED.value for d in docs) and status is SolverStatus.CONVERGED:
        status = SolverStatus.DIVERGED
        notes.append(f"force analyses: {NON_FINITE_NOTE}")
    dyn_doc = None
    if deck.mode == "dynamic":
        dyn_doc, status = _dynamics(model, deck, status, notes, dynamics_progress)
    f = tables.frozen
    return DeckRun(deck.title, input_joint, np.asarray(in_vals, dtype=float),
                   joint_positions=f(tables.joint_positions), joint_origins=f(tables.joint_origins),
                   point_positions=f(tables.point_positions), link_positions=f(tables.link_positions),
                   spring_lengths=f(tables.spring_lengths),
                   joint_velocities=f(tables.joint_velocities),
                   point_velocities=f(tables.point_velocities),
                   joint_accelerations=f(tables.joint_accelerations),
                   point_accelerations=f(tables.point_accelerations), design=design, mobility=mob,
                   sweep=sw, status=status, iterations=np.asarray(its, dtype=np.int64),
                   residual_norm=np.asarray(norms, dtype=float), rate_status=tables.rate_status,
                   notes=tuple(notes), length_unit_m=unit, forces=tuple(forces), equilibrium=eq_doc,
                   frequencies=tuple(freqs), force_positions=where, force_unit_N=deck.force_unit_N,
                   dynamics=dyn_doc)


def _dynamics(model: Model, deck: Deck, status: SolverStatus, notes: list[str],
              progress: Callable[[int, int], None] | None
              ) -> tuple[dict[str, Any] | None, SolverStatus]:
    """FIND DYNAMICS: newmark from the DATA IC state over DATA TIME (see :func:`run_deck`)."""
    if deck.time is None:
        notes.append("FIND DYNAMICS without DATA TIME: not simulated")
        return None, status
    tm = deck.time
    try:
        q0, v0, ic_notes = initial_state(model, deck)
    except ConvergenceError as e:
        notes.append(f"FIND DYNAMICS: the initial conditions cannot be met: {e}")
        return None, (status if status is not SolverStatus.CONVERGED else SolverStatus.INFEASIBLE)
    notes.extend(ic_notes)
    every = max(1, int(round(tm.dtprint_s / tm.dtmin_s)))
    res = simulate(model, q0, v0, tm.tfinal_s, tm.dtmin_s,
                   SimulationOptions(method="newmark", output_every=every), progress=progress)
    notes.append(f"FIND DYNAMICS: newmark (average acceleration, Newton-Raphson) with the fixed "
                 f"step dtmin = {tm.dtmin_s:g} s to {tm.tfinal_s:g} s, output every {every} step(s); "
                 "IMP's adaptive step (ZERO FORCE) is not used")
    if not res.converged:
        notes.append(f"FIND DYNAMICS: {res.message}")
        if status is SolverStatus.CONVERGED:
            status = res.status
    doc = dynamics_document(deck, model, res)
    if doc["status"] != SolverStatus.CONVERGED.value and status is SolverStatus.CONVERGED:
        status = SolverStatus(doc["status"])
    return doc, status


def _force_analyses(model: Model, deck: Deck, qs: FloatArray, design: ClosureResult,
                    held: Mapping[str, FloatArray], wanted: _Wanted, status: SolverStatus,
                    notes: list[str]) -> tuple[list[dict[str, Any]], dict[str, Any] | None,
                                               list[dict[str, Any]], str, SolverStatus]:
    """FIND EQUILIB, PRINT FORCE and PRINT FREQUENCY (section 5) on the positions of the run."""
    held_names = tuple(deck.inputs) + tuple(n for n in held if n not in deck.inputs)
    positions: Sequence[FloatArray] = list(qs)
    where = "sweep"
    eq_doc: dict[str, Any] | None = None
    if deck.mode == "static":
        where = "equilibrium"
        positions = []
        if design.converged:
            eq = equilibrium(model, design.q, start_inputs(deck))
            eq_doc = equilibrium_document(deck, model, eq)
            if eq.converged:
                positions = [eq.q]
            else:
                notes.append(f"FIND EQUILIB did not converge: {eq.message}")
                status = eq.status
        if len(qs) > 1:
            notes.append("static mode: the equilibrium is found once, with the DATA POSITION inputs "
                         "at their start values (the sweep is kinematic)")
    forces: list[dict[str, Any]] = []
    if wanted.force_requested:
        joints = [n for n in wanted.force if n in {j.name for j in deck.linkage.joints}]
        if deck.velocities and any(b.mass for b in deck.linkage.bodies):
            notes.append("FORCE results are static: the inertia (d'Alembert) loads of DATA VELOCITY "
                         "are not included")
        for q in positions:
            forces.append(statics_document(deck, model, static_forces(model, q, held_names),
                                           joints=joints))
    freqs: list[dict[str, Any]] = []
    if wanted.frequency:
        for q in positions:
            try:
                freqs.append(modes_document(natural_frequencies(model, q, held_names)))
            except ModelError as e:
                freqs.append({"status": "error", "message": str(e), "frequencies_hz": [],
                              "damping_ratios": [], "mode_shapes": []})
                notes.append(f"PRINT FREQUENCY: {e}")
                break
    return forces, eq_doc, freqs, where, status


InitialConditions = Mapping[str, tuple[Sequence[float | None], Sequence[float | None] | None]]


def initial_state(model: Model, deck: Deck, initial_conditions: InitialConditions | None = None
                  ) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
    """Start state of a dynamic run from initial conditions (default: the deck's ``DATA IC``).

    The design position is closed first (with ``DATA PAIR`` estimates). Every joint with an
    initial position is then set to it (:meth:`Model.configuration_from_joints` for tree
    joints) and the loops are closed with those joints held (:func:`close_loops`; a NONE
    position of a partly given joint keeps its closed design value; a joint whose positions are
    all NONE is not held); the other coordinates come from the closure. Velocities: every joint
    with an initial condition is given its velocities (NONE or absent: 0, IMP's "values IMP
    chooses start with zero velocity") and :func:`velocity` finds the rest (minimum norm where
    the inputs leave freedoms). Without any initial velocity the start is at rest.

    Parameters
    ----------
    model : Model
        ``compile_linkage(deck.linkage)``.
    deck : Deck
    initial_conditions : mapping joint -> (positions SI, velocities SI or None), optional
        Replaces ``deck.initial_conditions`` (see :func:`initial_condition_to_si`).

    Returns
    -------
    q0 : ndarray, shape (nq,)
    v0 : ndarray, shape (nv,)
    notes : tuple of str

    Raises
    ------
    ModelError
        Unknown joint, wrong number of values.
    ClosureError
        The design position, or the initial positions, cannot be closed (e.g. more positions
        given than the mechanism's freedoms, inconsistent).
    ConvergenceError
        The initial velocities are incompatible with the closure constraints.
    """
    notes: list[str] = []
    ics = dict(deck.initial_conditions if initial_conditions is None else initial_conditions)
    design = close_loops(model, _start_configuration(model, deck, notes)).raise_if_failed()
    q = design.q
    base = joint_values(model, q)
    held: dict[str, FloatArray] = {}
    for name, (pos, _vel) in ics.items():
        rec = model.record(name)
        if len(pos) != rec.type.dof:
            raise ModelError(f"initial condition of joint {name!r}: {rec.type.dof} position(s) "
                             f"expected, got {len(pos)}")
        if all(p is None for p in pos):
            continue
        held[name] = np.array([base[name][k] if p is None else float(p) for k, p in enumerate(pos)])
    tree = {n: v for n, v in held.items() if model.record(n).is_tree and model.record(n).pin_joint >= 0}
    if tree:
        q = model.configuration_from_joints(tree, q)
    if held or model.n_constraints:
        q = close_loops(model, q, held).raise_if_failed().q
    if not any(vel is not None for _, vel in ics.values()):
        return q, np.zeros(model.nv), tuple(notes)
    rates: dict[str, FloatArray] = {}
    for name, (_pos, vel) in ics.items():
        dof = model.record(name).type.dof
        if vel is not None and len(vel) != dof:
            raise ModelError(f"initial condition of joint {name!r}: {dof} velocit(y/ies) expected, "
                             f"got {len(vel)}")
        given = [None] * dof if vel is None else list(vel)
        rates[name] = np.array([0.0 if x is None else float(x) for x in given])
    vr = velocity(model, q, rates)
    if vr.status is not SolverStatus.CONVERGED:
        raise ConvergenceError(f"initial velocities: {vr.message}", vr)
    if vr.undetermined:
        notes.append(f"initial velocities leave {vr.undetermined} freedom(s) undetermined: "
                     "minimum-norm rates used")
    return q, np.array(vr.v), tuple(notes)


def _joint_rate_rows(model: Model, q: FloatArray, v: FloatArray, names: Sequence[str]) -> dict[str, FloatArray]:
    _, D, _ = joint_variable_rows(model, q, names)
    return split_by_joint(model, names, D @ v)


def dynamics_document(deck: Deck, model: Model, result: Any) -> dict[str, Any]:
    """A :class:`~linkage.analysis.simulate.SimulationResult` in deck units, one entry per
    output time.

    Keys: ``t_s``; ``joints`` (joint -> series of its variable values [deg | length], one list
    per output time); ``velocities`` (joint -> series of rates [rad/s | length/s]);
    ``element_forces`` (element -> series of forces as :func:`elements_document` gives them:
    tension / magnitude [force], torque [force length], joint elements a list per variable);
    ``contact_forces`` (higher pair -> series of normal forces [force], compressive positive);
    ``energy_J`` (total mechanical energy series [J], null unless every element is
    conservative); ``kinetic_J``, ``potential_J``; ``closure_residual``;
    ``max_closure_residual``; ``steps``; ``newton_iterations`` (per step, newmark; empty
    otherwise); ``function_evaluations``; ``events`` ({t_s, pair, kind}); ``method``;
    ``integrator``; ``wall_time_s``; ``status``; ``message``; ``units``.
    """
    L, F = deck.length_unit_m, deck.force_unit_N
    names = [r.name for r in model.records]
    joints: dict[str, list[list[float]]] = {n: [] for n in names}
    rates: dict[str, list[list[float]]] = {n: [] for n in names}
    forces: dict[str, list[Any]] = {}
    for t, q, v in zip(result.t, result.q, result.v):
        jv = joint_values(model, q)
        jr = _joint_rate_rows(model, q, v, names)
        for n in names:
            joint = deck.linkage.joint(n)
            joints[n].append(joint_from_si(joint, jv[n], L).tolist())
            rates[n].append(joint_from_si(joint, jr[n], L, rates=True).tolist())
        states = evaluate_loads(model, q, v, wrenches=False, t=float(t)).elements
        for name, e in elements_document(deck, states).items():
            forces.setdefault(name, []).append(e["force"])
    energy = result.energy_J
    return _finite_document({
        "t_s": np.asarray(result.t).tolist(), "joints": joints, "velocities": rates,
        "element_forces": forces,
        "contact_forces": {k: (np.asarray(c) / F).tolist() for k, c in result.contact_forces.items()},
        "energy_J": None if energy is None else np.asarray(energy).tolist(),
        "kinetic_J": np.asarray(result.kinetic_J).tolist(),
        "potential_J": np.asarray(result.potential_J).tolist(),
        "closure_residual": np.asarray(result.closure_residual).tolist(),
        "max_closure_residual": float(result.max_closure_residual), "steps": int(result.steps),
        "newton_iterations": np.asarray(result.newton_iterations).tolist(),
        "function_evaluations": int(result.function_evaluations),
        "events": [{"t_s": e.t, "pair": e.pair, "kind": e.kind} for e in result.events],
        "method": result.method, "integrator": result.integrator,
        "wall_time_s": float(result.wall_time_s), "status": result.status.value,
        "message": result.message,
        "units": deck_units(L, F),
    })


def start_inputs(deck: Deck) -> dict[str, FloatArray]:
    """The DATA POSITION joints at their start values, and fully numeric DATA MOTION joints at
    theirs [rad | m] (what IMP holds at the first position)."""
    out = {n: np.array([start]) for n, (start, _, _) in deck.inputs.items()}
    for n, vals in deck.motions.items():
        if all(v is not None for v in vals) and n not in out:
            out[n] = np.array(vals, dtype=float)
    return out


# ---------------------------------------------------------------------- deck-unit documents
def _generalised_to_deck(deck: Deck, joint: str, values: Sequence[float | None]) -> list[float | None]:
    """Generalised forces on a joint's variables, SI [N m | N] -> deck [force length | force]."""
    j = deck.linkage.joint(joint)
    F, L = deck.force_unit_N, deck.length_unit_m
    if j.type is JointType.SCREW:      # our variable is the angle; IMP's the slide: Q / pitch
        return [None if v is None else v / j.pitch / F for v in values]
    return [None if v is None else v / (F * L if k == "angle" else F)
            for v, k in zip(values, j.type.variable_kinds)]


def elements_document(deck: Deck, elements: Sequence[Any]) -> dict[str, dict[str, Any]]:
    """Element states (:class:`linkage.loads.ElementState`) in deck units: name -> {kind, force,
    length, slack}. Two-point elements: tension [force], length [length]; FORCE: magnitude
    [force]; TORQUE: [force length]; joint elements: one value per variable [force length |
    force]."""
    F, L = deck.force_unit_N, deck.length_unit_m
    joint_of = {e.name: e.joint for e in deck.linkage.elements if hasattr(e, "joint")}
    out: dict[str, dict[str, Any]] = {}
    for e in elements:
        if isinstance(e.force, tuple):
            force: Any = _generalised_to_deck(deck, joint_of[e.name], e.force)
        elif e.kind == "torque":
            force = e.force / (F * L)
        else:
            force = e.force / F
        out[e.name] = {"kind": e.kind, "force": force,
                       "length": None if e.length is None else e.length / L, "slack": e.slack}
    return out


def statics_document(deck: Deck, model: Model, result: Any, *,
                     joints: Sequence[str] | None = None) -> dict[str, Any]:
    """A :class:`~linkage.analysis.statics.StaticForcesResult` in deck units.

    Keys: ``status``, ``message``, ``residual`` (max unbalanced generalised force, in deck
    units like the forces: force on slides, force x length on angles), ``redundant_constraints``,
    ``reactions`` (joint -> {force: [u, v, w] [force], moment: [u, v, w] [force length]}, by
    link 1 on link 2 along link 2's element axes; None for an indeterminate component; only
    ``joints`` if given), ``input_forces`` (joint -> one value per variable [force length |
    force]), ``elements`` (:func:`elements_document`), ``joints`` (joint variables at the
    position [deg | length])."""
    F, L = deck.force_unit_N, deck.length_unit_m
    names = list(result.reactions) if joints is None else list(joints)
    reactions = {}
    for n in names:
        r = result.reactions[n]
        reactions[n] = {"force": [None if c is None else c / F for c in r.force],
                        "moment": [None if c is None else c / (F * L) for c in r.moment]}
    jv = joint_values(model, result.q)
    return _finite_document({"status": result.status.value, "message": result.message,
            "residual": _residual_in_deck_units(model, result, F, L),
            "redundant_constraints": list(result.redundant), "reactions": reactions,
            "input_forces": {n: _generalised_to_deck(deck, n, v) for n, v in result.input_forces.items()},
            "elements": elements_document(deck, result.elements),
            "joints": {n: joint_from_si(deck.linkage.joint(n), v, L).tolist() for n, v in jv.items()}})


#: Note and message of a result that overflowed (a finite deck, numbers out of range for the analysis).
NON_FINITE_NOTE = ("a computed value is not finite (overflow: the deck's numbers are out of range for the "
                   "analysis); such values are null and the status is diverged")


def _has_non_finite(x: Any) -> bool:
    if isinstance(x, float):
        return not math.isfinite(x)
    if isinstance(x, Mapping):
        return any(_has_non_finite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return any(_has_non_finite(v) for v in x)
    return False


def _finite_document(doc: dict[str, Any]) -> dict[str, Any]:
    """A document whose numbers include a non-finite value cannot say converged: its status
    becomes ``diverged`` with :data:`NON_FINITE_NOTE` (the values become null when written)."""
    if doc.get("status") == SolverStatus.CONVERGED.value and _has_non_finite(doc):
        doc["status"] = SolverStatus.DIVERGED.value
        doc["message"] = (f"{doc.get('message') or ''}; " if doc.get("message") else "") + NON_FINITE_NOTE
    return doc


def _residual_in_deck_units(model: Model, result: Any, F: float, L: float) -> float | None:
    """max |unbalanced generalised force| in deck units: force on slide coordinates, force x
    length on angle coordinates (SI residual / F when the result has no per-coordinate vector)."""
    r = np.asarray(getattr(result, "unbalanced", np.zeros(0)), dtype=float)
    if r.size != model.nv:
        value = float(result.residual) / F
    else:
        value = float(np.max(np.abs(r / np.where(model.col_is_length, F, F * L)))) if r.size else 0.0
    return value if math.isfinite(value) else None


def equilibrium_document(deck: Deck, model: Model, result: Any) -> dict[str, Any]:
    """An :class:`~linkage.analysis.equilibrium.EquilibriumResult` in deck units: ``status``,
    ``iterations``, ``stability``, ``residual`` (max reduced generalised force, SI [N | N m]),
    ``joints`` (joint -> variables [deg | length]), ``elements`` (:func:`elements_document`),
    ``message``."""
    L = deck.length_unit_m
    jv = joint_values(model, result.q)
    return _finite_document({"status": result.status.value, "iterations": int(result.iterations),
            "stability": result.stability,
            "residual": float(result.residual) if math.isfinite(result.residual) else None,
            "joints": {n: joint_from_si(deck.linkage.joint(n), v, L).tolist() for n, v in jv.items()},
            "elements": elements_document(deck, result.elements), "message": result.message})


def modes_document(result: Any) -> dict[str, Any]:
    """A :class:`~linkage.analysis.modes.ModesResult` as a document: ``status``,
    ``frequencies_hz`` (ascending), ``frequencies_rad_s`` (as IMP prints them),
    ``damping_ratios``, ``mode_shapes`` (rows = modes, tangent coordinates), ``time_constants_s``
    (overdamped or unstable motions), ``message``."""
    f = np.asarray(result.frequencies_hz, dtype=float)
    return _finite_document({"status": result.status.value, "frequencies_hz": f.tolist(),
            "frequencies_rad_s": (2.0 * math.pi * f).tolist(),
            "damping_ratios": np.asarray(result.damping_ratios).tolist(),
            "mode_shapes": np.asarray(result.mode_shapes).tolist(),
            "time_constants_s": np.asarray(result.time_constants_s).tolist(),
            "message": result.message})


@dataclass
class _Tables:
    joint_positions: dict[str, list[FloatArray]] = field(default_factory=dict)
    joint_origins: dict[str, list[FloatArray]] = field(default_factory=dict)
    point_positions: dict[str, list[FloatArray]] = field(default_factory=dict)
    link_positions: dict[str, list[FloatArray]] = field(default_factory=dict)
    spring_lengths: dict[str, list[FloatArray]] = field(default_factory=dict)
    joint_velocities: dict[str, list[FloatArray]] = field(default_factory=dict)
    point_velocities: dict[str, list[FloatArray]] = field(default_factory=dict)
    joint_accelerations: dict[str, list[FloatArray]] = field(default_factory=dict)
    point_accelerations: dict[str, list[FloatArray]] = field(default_factory=dict)
    rate_status: tuple[str, ...] = ()

    def finite(self) -> bool:
        """Every value of every table is finite."""
        tables = (self.joint_positions, self.joint_origins, self.point_positions, self.link_positions,
                  self.spring_lengths, self.joint_velocities, self.point_velocities, self.joint_accelerations,
                  self.point_accelerations)
        return all(np.all(np.isfinite(np.asarray(v, dtype=float))) for t in tables for v in t.values())

    @staticmethod
    def frozen(table: Mapping[str, list[FloatArray]]) -> Mapping[str, FloatArray]:
        """Rows stacked into arrays, in a read-only mapping."""
        return MappingProxyType({k: np.array(v, dtype=float) for k, v in table.items()})


def _evaluate(model: Model, deck: Deck, qs: FloatArray, wanted: _Wanted, input_joint: str | None,
              held: Mapping[str, FloatArray], progress: Callable[[int, int], None] | None) -> _Tables:
    lk = deck.linkage
    unit = deck.length_unit_m
    joints = {j.name for j in lk.joints}
    points = {p.name for p in lk.points}
    links = {b.name for b in lk.bodies}
    springs = _spring_points(deck)
    rates: dict[str, FloatArray] = {n: np.zeros_like(v) for n, v in held.items()}
    accs: dict[str, FloatArray] = dict(rates)
    if input_joint is not None:
        rates[input_joint] = np.array([deck.velocities.get(input_joint, 0.0)])
        accs[input_joint] = np.array([deck.accelerations.get(input_joint, 0.0)])
    t = _Tables()
    statuses: list[str] = []
    need_rates = bool(wanted.velocity or wanted.accel)
    for k, q in enumerate(qs):
        jv = joint_values(model, q)
        for n in wanted.position:
            if n in joints:
                j = lk.joint(n)
                t.joint_positions.setdefault(n, []).append(joint_from_si(j, jv[n], unit))
                p1, _ = model.tree.frame_poses(q, [model.record(n).frame1])
                t.joint_origins.setdefault(n, []).append(p1[0] / unit)
            elif n in points:
                p, _ = model.tree.frame_poses(q, [model.frame_of_point(n)])
                t.point_positions.setdefault(n, []).append(p[0] / unit)
            elif n in links:
                t.link_positions.setdefault(n, []).append(_link_matrix(model, q, n, unit))
            elif n in springs:
                fa, fb = (model.frame_of_point(x) for x in springs[n])
                p, _ = model.tree.frame_poses(q, [fa, fb])
                t.spring_lengths.setdefault(n, []).append(np.array(np.linalg.norm(p[1] - p[0]) / unit))
        if need_rates:
            statuses.append(_rates_at(model, lk, q, rates, accs, wanted, unit, t))
        if progress is not None:
            progress(k + 1, len(qs))
    t.rate_status = tuple(statuses)
    return t


def _link_matrix(model: Model, q: FloatArray, link: str, unit: float) -> FloatArray:
    """4x4 link -> global at q, translation in deck lengths (from any element frame on it)."""
    lk = model.linkage
    body = lk.body(link)
    rec = next((r for r in model.records if link in (r.joint.body1, r.joint.body2)), None)
    if rec is None or body.is_ground:
        X = body.design_pose
    else:
        first = rec.joint.body1 == link
        p, R = model.tree.frame_poses(q, [rec.frame1 if first else rec.frame2])
        X = Pose(R[0], p[0]) * (rec.joint.frame1 if first else rec.joint.frame2).inverse()
    T = X.homogeneous()
    T[:3, 3] /= unit
    return T


def _rates_at(model: Model, lk: Linkage, q: FloatArray, rates: Mapping[str, FloatArray],
              accs: Mapping[str, FloatArray], wanted: _Wanted, unit: float, t: _Tables) -> str:
    vel = velocity(model, q, rates)
    acc = acceleration(model, q, vel.v, accs)
    joints = {j.name for j in lk.joints}
    points = [n for n in dict.fromkeys(wanted.velocity + wanted.accel) if n in model.point_frames]
    pv: dict[str, FloatArray] = {}
    pa: dict[str, FloatArray] = {}
    if points:
        frames = [model.frame_of_point(n) for n in points]
        _, _, J = model.tree.frame_jacobians(q, frames)
        _, _, a0, _ = model.tree.frame_motion(q, vel.v, frames)
        for k, n in enumerate(points):
            pv[n] = J[k, :3] @ vel.v / unit
            pa[n] = (J[k, :3] @ acc.a + a0[k]) / unit
    for n in wanted.velocity:
        if n in joints:
            t.joint_velocities.setdefault(n, []).append(
                joint_from_si(lk.joint(n), vel.joint_rates[n], unit, rates=True))
        elif n in pv:
            t.point_velocities.setdefault(n, []).append(pv[n])
    for n in wanted.accel:
        if n in joints:
            t.joint_accelerations.setdefault(n, []).append(
                joint_from_si(lk.joint(n), acc.joint_accelerations[n], unit, rates=True))
        elif n in pa:
            t.point_accelerations.setdefault(n, []).append(pa[n])
    worst = vel if not vel.converged else acc
    if worst.converged and not all(np.all(np.isfinite(x)) for x in (vel.v, acc.a, *pv.values(), *pa.values())):
        return SolverStatus.DIVERGED.value           # overflow: the rates are out of range
    return worst.status.value


__all__ = ["DeckRun", "run_deck", "initial_state", "start_inputs", "dynamics_document", "statics_document",
           "equilibrium_document", "modes_document", "elements_document"]
