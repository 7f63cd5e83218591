"""Constrained dynamics of linkages: Newmark + Newton-Raphson on the whole DAE (seeds 000/001),
excess differential equations (EDE) and minimal differential equations (MDE, coordinate
partitioning), with explicit Euler, classical RK4 or an adaptive scipy integrator; unilateral
contacts that open when their force turns tensile and close when the gap does.

Equations: M(q) a + b(q, v) = Q(q, v, t) + Phi_q^T lambda, Phi_q a + gamma = 0 (b: Coriolis,
centrifugal and gravity terms from Pinocchio's RNEA; Q: the force elements, time loads included).
The acceleration is found by the null-space method (robust to redundant constraints and to the
massless contact-parameter coordinates): a = a_p + N z with Phi_q a_p = -gamma, N spanning the null
space of Phi_q and (N^T M N) z = N^T (Q - b - M a_p); lambda by least squares.

Backends (``backend=``, see :mod:`linkage.compiled_fns.backend`). The compiled backend evaluates
the same equations with functions traced from the model (:mod:`linkage.compiled_fns`): the
acceleration and multipliers from the KKT system on an independent subset of the closure rows
(chosen per contact mode), whole steps of ede (Euler, semi-implicit Euler, RK4) and mde (with its
predictor and Newton completions), and Newmark's iterations with the exact Jacobian of its
residual. Contact events, impacts, partition choices and projections stay in Python, on either
backend; a compiled step whose completion does not close (or whose linear solve is refused) is
redone on the Python path.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..compiled import Data, Model, workspace
from ..compiled_fns.backend import resolve_backend
from ..compiled_fns.runtime import add_vm_time
from ..constraints import constraints_with_modes, contact_gaps, joint_values
from ..exceptions import ModelError, SingularConfigurationError, SurfaceDomainError
from ..forces import Ligament, PointDamper, PointSpring
from ..loads import evaluate_loads
from ..results import SolverStatus, StatusMixin, freeze_arrays
from ._common import column_scale

if TYPE_CHECKING:
    from ..compiled_fns.runtime import BoundFunction, BuildCosts, Builder

FloatArray = NDArray[np.float64]

METHODS = ("newmark", "ede", "mde")
INTEGRATORS = ("euler", "semi_implicit_euler", "rk4", "adaptive")


@dataclass(frozen=True, slots=True, kw_only=True)
class SimulationOptions:
    """method: 'newmark' | 'ede' | 'mde'; integrator (ede, mde): 'euler' (explicit: positions with the
    old velocity) | 'semi_implicit_euler' (symplectic Euler-Cromer: the new velocity first, then the
    positions with it) | 'rk4' | 'adaptive'.
    baumgarte: (alpha, beta) [1/s] adds 2 alpha Phi' + beta^2 Phi to the closure acceleration
    (ede); projection: project q and v back onto the constraints after each step (ede);
    newmark_beta, newmark_gamma: Newmark parameters (average acceleration 1/4, 1/2);
    newton_tol: relative tolerance on every Newton increment (seed 001: 0.01 % = 1e-4);
    newmark_jacobian: Newton iteration matrix of Newmark: 'modified' ([[M, -Phi_q^T], [Phi_q, 0]],
    tangent stiffness and damping neglected) or 'exact' (the exact Jacobian of the residual by
    automatic differentiation: quadratic convergence; compiled backend only);
    independent: names of the independent coordinates for mde (see :func:`coordinate_names`),
    default: chosen from the Jacobian by largest pivots and re-chosen when the dependent block's
    condition number exceeds ``repartition_cond``; rtol / atol: adaptive integrator tolerances;
    unilateral: higher pairs that may open; restitution: coefficient at re-engagement;
    release_force [N] and engage_penetration [m]: contact-event hysteresis of the unilateral
    pairs: a closed pair opens only once its normal force falls below -release_force, an open one
    closes only once its gap falls below -engage_penetration (the closing impact then projects the
    state back onto the surface). Both default 0 (switch at the sign change). A band of a few
    newtons and a micrometre keeps first-order integrators (explicit and semi-implicit Euler) and
    Newmark's iterated multipliers from chattering open/closed at every step where the contact
    force passes through zero;
    output_every: keep every n-th step."""

    method: str = "ede"
    integrator: str = "rk4"
    baumgarte: tuple[float, float] | None = None
    projection: bool = False
    newmark_beta: float = 0.25
    newmark_gamma: float = 0.5
    newton_tol: float = 1e-4
    newton_max_iter: int = 30
    newmark_jacobian: str = "modified"
    independent: Sequence[str] | None = None
    repartition_cond: float = 1e8
    rtol: float = 1e-8
    atol: float = 1e-10
    unilateral: Sequence[str] = ()
    restitution: float = 0.0
    release_force: float = 0.0
    engage_penetration: float = 0.0
    output_every: int = 1


@dataclass(frozen=True, slots=True)
class ContactEvent:
    """A unilateral contact opening ('release') or closing ('engage') at time t [s]."""

    t: float
    pair: str
    kind: str


@dataclass(frozen=True, slots=True)
class SimulationResult(StatusMixin):
    """Time history. t (n,) [s]; q (n, nq); v (n, nv); kinetic / potential / energy (n,) [J]
    (``energy_J`` is None unless every load is conservative); closure_residual (n,) (max |Phi|);
    contact_forces: pair -> (n,) normal force [N] (compressive positive, 0 while open);
    newton_iterations (steps,) for newmark; events; steps; function_evaluations; wall_time_s [s]
    (the simulation alone: building compiled functions, ``build_time_s`` [s], excluded);
    element_forces / element_lengths: two-point element (spring, ligament, damper) -> (n,)
    tension [N] and length [m]; backend: what ran ("python", "compiled-vm", "compiled-c"),
    backend_message: why the requested backend did not run as asked ("" if it did)."""

    t: FloatArray
    q: FloatArray
    v: FloatArray
    kinetic_J: FloatArray
    potential_J: FloatArray
    energy_J: FloatArray | None
    closure_residual: FloatArray
    contact_forces: Mapping[str, FloatArray]
    newton_iterations: NDArray[np.int64]
    events: tuple[ContactEvent, ...]
    method: str
    integrator: str
    steps: int
    function_evaluations: int
    wall_time_s: float
    status: SolverStatus
    message: str = ""
    model: Model | None = field(default=None, repr=False, compare=False)
    element_forces: Mapping[str, FloatArray] = field(default_factory=dict)
    element_lengths: Mapping[str, FloatArray] = field(default_factory=dict)
    backend: str = "python"
    build_time_s: float = 0.0
    backend_message: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, "t", "q", "v", "kinetic_J", "potential_J", "energy_J", "closure_residual",
                      "newton_iterations", "contact_forces", "element_forces", "element_lengths")

    @property
    def max_closure_residual(self) -> float:
        return float(np.max(self.closure_residual)) if self.closure_residual.size else 0.0

    def joints(self) -> dict[str, FloatArray]:
        """Each joint's variables over time, (n, dof) [rad | m]."""
        assert self.model is not None
        out: dict[str, list[FloatArray]] = {}
        data = self.model.create_data()
        for qq in self.q:
            for n, x in joint_values(self.model, qq, data).items():
                out.setdefault(n, []).append(x)
        return {n: np.array(v) for n, v in out.items()}


def coordinate_names(model: Model) -> list[str]:
    """Names of the nv tangent coordinates: a tree joint's variable ('A', 'U[1]') where the
    tangent coordinate is that variable, else 'joint.v0'...; contact parameters
    'pair.s1[0]', 'pair.s2[1]', ... (surface coordinates on body 1 / body 2)."""
    names = [""] * model.nv
    for r in model.records:
        if not r.is_tree or r.pin_joint < 0:
            continue
        nv_j = model.tree.joint_index(r.pin_joint)[3]
        for k in range(nv_j):
            if r.linear_in_q:
                kk = (nv_j - 1 - k) if (r.reversed and r.type.value == "universal") else k
                names[r.idx_v + k] = r.name if nv_j == 1 else f"{r.name}[{kk}]"
            else:
                names[r.idx_v + k] = f"{r.name}.v{k}"
    for p in model.pair_records:
        k = int(p.pair.surface1.n_params)
        for i in range(k):
            names[p.iv + i] = f"{p.name}.s1[{i}]"
            names[p.iv + k + i] = f"{p.name}.s2[{i}]"
    return names


# ====================================================================== dynamics core
#: A state's record: kinetic [J], potential [J], max |Phi|, normal force of every higher pair
#: [N], tension [N] and length [m] of every two-point element.
StateRecord = tuple[float, float, float, FloatArray, FloatArray, FloatArray]


def _two_point_names(model: Model) -> list[str]:
    return [e.name for e in model.linkage.elements if isinstance(e, (PointSpring, Ligament, PointDamper))]


class _Evaluation:
    """What one acceleration evaluation computed at (q, v, t) in a contact mode; reused by the
    recorder and the event checks when they ask about the same state (same array objects)."""

    __slots__ = ("q", "v", "t", "released", "M", "potential", "Phi", "J", "lam", "tensions", "lengths")

    def __init__(self, q: FloatArray, v: FloatArray, t: float, released: frozenset[str], M: FloatArray,
                 potential: float, Phi: FloatArray, J: FloatArray, lam: FloatArray, tensions: FloatArray,
                 lengths: FloatArray) -> None:
        self.q, self.v, self.t, self.released = q, v, t, released
        self.M, self.potential, self.Phi, self.J, self.lam = M, potential, Phi, J, lam
        self.tensions, self.lengths = tensions, lengths


class _Dynamics:
    """The Python backend: evaluates accelerations and multipliers with numpy and Pinocchio,
    advances steps, answers the event checks and the recorder; counts evaluations; keeps the
    last evaluation."""

    backend = "python"

    def __init__(self, model: Model, opts: SimulationOptions, data: Data) -> None:
        self.model = model
        self.data = data
        self.opts = opts
        self._released: frozenset[str] = frozenset()
        self.evaluations = 0
        self.col_s = column_scale(model)
        g = np.asarray(model.linkage.gravity, dtype=float)
        self.gravity_potential = bool(np.any(g != 0) and any(b.mass for b in model.linkage.bodies))
        self.last: _Evaluation | None = None
        self._contact_memo: list[tuple[FloatArray, FloatArray, frozenset[str], dict[str, float]]] = []
        self._potential = 0.0
        self._elements: tuple[FloatArray, FloatArray] = (np.zeros(0), np.zeros(0))
        self._two_point = set(_two_point_names(model))
        self.multiplier_tolerance = 0.0      # [N] accuracy of the last Newton multipliers (newmark)

    @property
    def released(self) -> frozenset[str]:
        """The unilateral pairs that are open (the contact mode)."""
        return self._released

    @released.setter
    def released(self, value: frozenset[str]) -> None:
        self._released = frozenset(value)

    def forces(self, q: FloatArray, v: FloatArray, t: float) -> tuple[FloatArray, FloatArray]:
        """M (nv, nv) and F = Q_elements - b (nv,)."""
        m = self.model
        loads = evaluate_loads(m, q, v, gravity=False, wrenches=False, t=t, data=self.data)
        self._potential = loads.potential
        tp = [e for e in loads.elements if e.name in self._two_point]
        self._elements = (np.array([float(e.force) for e in tp]),           # type: ignore[arg-type]
                          np.array([float(e.length) for e in tp]))          # type: ignore[arg-type]
        b, _ = m.tree.rnea(q, v, np.zeros(m.nv), [], with_forces=False, data=self.data.pin)
        return m.tree.mass_matrix(q, self.data.pin), loads.Q - b

    def accel(self, q: FloatArray, v: FloatArray, t: float, baumgarte: bool = True
              ) -> tuple[FloatArray, FloatArray]:
        self.evaluations += 1
        M, F = self.forces(q, v, t)
        Phi, J, gamma = constraints_with_modes(self.model, q, v, self.released, self.data)
        assert gamma is not None
        if baumgarte and self.opts.baumgarte is not None:
            al, be = self.opts.baumgarte
            gamma = gamma + 2.0 * al * (J @ v) + be * be * Phi
        x, lam = solve_constrained(M, F, J, -gamma)
        self.last = _Evaluation(q, v, t, self.released, M, self._potential, Phi, J, lam, *self._elements)
        return x, lam

    def advance(self, part: "_Partition | None", q: FloatArray, v: FloatArray, a: FloatArray, lam: FloatArray,
                t: float, h: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
        """One step of length h from (q, v) at t (a, lam: acceleration and multipliers there):
        (q1, v1, a1, lam1, Newton iterations)."""
        opts = self.opts
        if opts.method == "newmark":
            return _step_newmark(self, q, v, a, lam, t, h)
        rk4 = opts.integrator == "rk4"
        semi = opts.integrator == "semi_implicit_euler"
        if opts.method == "mde":
            assert part is not None
            q1, v1 = _step_mde(self, part, q, v, t, h, rk4, a, semi)
        else:
            q1, v1 = _step_explicit(self, q, v, t, h, rk4, a, semi)
        a1, lam1 = self.accel(q1, v1, t + h, baumgarte=opts.method == "ede")
        return q1, v1, a1, lam1, 0

    def _matches(self, q: FloatArray, v: FloatArray | None = None) -> _Evaluation | None:
        ev = self.last
        if ev is not None and ev.q is q and (v is None or ev.v is v) and ev.released == self.released:
            return ev
        return None

    def jacobian(self, q: FloatArray) -> FloatArray:
        """Phi_q at q in the current contact mode (from the last evaluation when it was at q)."""
        ev = self._matches(q)
        return ev.J if ev is not None else constraints_with_modes(self.model, q, None, self.released, self.data)[1]

    def partition_ok(self, part: "_Partition", q: FloatArray) -> bool:
        """Whether the mde partition may be kept at q (see :meth:`_Partition.consistent`)."""
        return part.consistent(self.jacobian(q), self.opts.repartition_cond)

    def contact_forces(self, q: FloatArray, lam: FloatArray) -> dict[str, float]:
        """Normal force of every higher pair at (q, lam) in the current mode, memoised for the
        last few states asked about (the event check asks about each state twice)."""
        for mq, ml, rel, out in self._contact_memo:
            if mq is q and ml is lam and rel == self.released:
                return out
        out = contact_normal_forces(self.model, q, lam, self.released, self.data)
        self._contact_memo = [(q, lam, self.released, out)] + self._contact_memo[:2]
        return out

    def gaps(self, q: FloatArray) -> dict[str, float]:
        """Signed normal gap [m] of every higher pair at q."""
        return contact_gaps(self.model, q, self.data)

    def no_event(self, q: FloatArray, lam: FloatArray, unilateral: Sequence[str]) -> bool:
        """True when every closed unilateral contact pushes (normal force >= 0) and every open
        one is apart (gap >= 0) at (q, lam): no contact event in the step that ended there (NaN
        counts as an event, so that the event check looks at it)."""
        released = self.released
        forces = self.contact_forces(q, lam)
        if not all(forces[n] >= 0.0 for n in unilateral if n not in released):
            return False
        if not any(n in released for n in unilateral):
            return True
        gaps = self.gaps(q)
        return all(gaps[n] >= 0.0 for n in unilateral if n in released)

    def record_into(self, recorder: "_Recorder", t: float, q: FloatArray, v: FloatArray, lam: FloatArray) -> None:
        """Add the state (t, q, v, lam) and its record to the recorder."""
        recorder.add(t, q, v, self.state_record(t, q, v, lam))

    def state_record(self, t: float, q: FloatArray, v: FloatArray, lam: FloatArray) -> StateRecord:
        """The record of a state, from the last evaluation when it was made at that state."""
        m = self.model
        ev = self._matches(q, v)
        if ev is not None and ev.lam is lam and ev.t == t:
            M, V, Phi, tensions, lengths = ev.M, ev.potential, ev.Phi, ev.tensions, ev.lengths
        else:
            M = m.tree.mass_matrix(q, self.data.pin)
            loads = evaluate_loads(m, q, v, gravity=False, wrenches=False, t=t, data=self.data)
            V = loads.potential
            tp = [e for e in loads.elements if e.name in self._two_point]
            tensions = np.array([float(e.force) for e in tp])               # type: ignore[arg-type]
            lengths = np.array([float(e.length) for e in tp])               # type: ignore[arg-type]
            Phi = constraints_with_modes(m, q, None, self.released, self.data)[0]
        if self.gravity_potential:
            V += m.tree.potential_energy(q, self.data.pin)
        forces = self.contact_forces(q, lam) if m.pair_records else {}
        normals = np.array([forces[p.name] for p in m.pair_records])
        return (0.5 * float(v @ M @ v), float(V), float(np.max(np.abs(Phi))) if Phi.size else 0.0, normals,
                tensions, lengths)


class _CompiledDynamics(_Dynamics):
    """The compiled backend: the same interface on the compiled functions of the model
    (:mod:`linkage.compiled_fns.functions`), bound to the run's Data. Each result of a compiled
    evaluation is memoised by the identity of its state arrays for the recorder and the event
    checks. Falls back to the Python path (:class:`_Dynamics`) for a step the compiled functions
    refuse (a completion that does not close, a linear solve whose static pivots went bad)."""

    #: largest relative residual of a compiled linear solve that is accepted
    SOLVE_TOL = 1e-8

    def __init__(self, model: Model, opts: SimulationOptions, data: Data, execution: str,
                 costs: BuildCosts | None) -> None:
        from ..compiled_fns import functions as fns
        from ..compiled_fns.runtime import FUNCTION_CACHE
        super().__init__(model, opts, data)
        self.backend = "compiled-" + execution
        self._fns = fns
        self.execution = execution
        self.costs = costs
        self.cm = FUNCTION_CACHE.get(model, costs)
        self.layout = fns.record_layout(self.cm)
        self._p = np.zeros(2)
        if opts.baumgarte is not None:
            self._p[:] = opts.baumgarte
        self._no_p = np.zeros(2)
        self._newmark_c = np.array([opts.newmark_beta, opts.newmark_gamma, opts.newton_tol])
        #: recent states: [q, lam, record, kappa, normal forces (dict), gaps (dict)] (identity of q, lam)
        self._memo: list[list[Any]] = []
        self._pair_names = [p.name for p in model.pair_records]
        self._mode_key: tuple[str, ...] = ()
        #: bound step functions of this run, by mode (and partition); False: that partition steps in Python
        self._steps: dict[object, BoundFunction | bool] = {}
        #: (mode key, dependent-coordinate array, step function) of the last step (most steps)
        self._last_step: tuple[tuple[str, ...], Any, BoundFunction | None] | None = None
        self._evaluations_per_step = 4 if opts.integrator == "rk4" else 1
        self._margin_row = self.layout.margin
        #: record-vector rows of the event check, by (released pairs, unilateral pairs)
        self._event_rows: dict[tuple[frozenset[str], tuple[str, ...]], tuple[int, ...]] = {}
        #: Newmark plans by mode: (selected closure rows, iteration, finish, number of closure rows)
        self._newmark_plans: dict[tuple[str, ...], tuple[NDArray[np.int64], BoundFunction, BoundFunction, int]] = {}
        self.fallback_steps = 0

    # ------------------------------------------------------------------ plumbing
    def _mode(self) -> tuple[str, ...]:
        return self._mode_key

    def _bound(self, spec: tuple[Any, Builder]) -> BoundFunction:
        from ..compiled_fns.runtime import bound
        key, builder = spec
        return bound(self.data, key, builder, self.execution, self.costs)

    def _remember(self, q: FloatArray, lam: FloatArray | None, rec: FloatArray, kappa: float = 1.0) -> None:
        self._memo = [[q, lam, rec, kappa, None, None]] + self._memo[:3]

    def _recall(self, q: FloatArray, lam: FloatArray | None = None) -> list[Any] | None:
        for entry in self._memo:
            if entry[0] is q and (lam is None or entry[1] is lam):
                return entry
        return None

    @_Dynamics.released.setter  # type: ignore[attr-defined, untyped-decorator]
    def released(self, value: frozenset[str]) -> None:
        self._released = frozenset(value)
        self._mode_key = self._fns.mode_key(self._released)
        self._memo = []

    def _record_of(self, q: FloatArray, v: FloatArray, lam: FloatArray, t: float) -> FloatArray:
        hit = self._recall(q, lam)
        if hit is not None:
            return hit[2]  # type: ignore[no-any-return]
        fn = self._bound(self._fns.record_function(self._mode()))
        out = fn(q, v, lam, t)
        rec: FloatArray = out[0].copy()
        self._remember(q, lam, rec)
        return rec

    def _check_domain(self, rec: FloatArray, q: FloatArray) -> None:
        if rec[self.layout.margin] < 0.0:
            # the Python rows raise the error that names the pair and the surface
            constraints_with_modes(self.model, q, None, self.released, self.data)
            raise SurfaceDomainError("a contact parameter left its surface's domain")

    # ------------------------------------------------------------------ evaluations
    def accel(self, q: FloatArray, v: FloatArray, t: float, baumgarte: bool = True
              ) -> tuple[FloatArray, FloatArray]:
        self.evaluations += 1
        fn = self._bound(self._fns.accel(self._mode(), (q, v, t)))
        out = fn(q, v, t, self._p if baumgarte else self._no_p)
        if not out[3][0] <= self.SOLVE_TOL:                       # (also NaN)
            return super().accel(q, v, t, baumgarte)
        a, lam, rec = out[0].copy(), out[1].copy(), out[2].copy()
        self._check_domain(rec, q)
        self._remember(q, lam, rec)
        return a, lam

    def _step_function(self, part: "_Partition | None", sample: tuple[FloatArray, FloatArray, float]
                       ) -> BoundFunction | None:
        opts = self.opts
        key = (self._mode_key, id(part.D) if part is not None else None)
        fn = self._steps.get(key)
        if fn is None:
            if opts.method == "mde":
                assert part is not None
                spec = self._fns.mde_step(self._mode_key, tuple(int(i) for i in part.D), opts.integrator, sample)
                try:
                    fn = self._bound(spec)
                except self._fns.PartitionMismatch:
                    fn = False                     # this partition steps on the Python path
            else:
                fn = self._bound(self._fns.explicit_step(self._mode_key, opts.integrator, sample))
                fn.args[5][:] = self._p
            self._steps[key] = fn
        return None if isinstance(fn, bool) else fn

    def advance(self, part: "_Partition | None", q: FloatArray, v: FloatArray, a: FloatArray, lam: FloatArray,
                t: float, h: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
        opts = self.opts
        if opts.method == "newmark":
            return self._newmark(q, v, a, lam, t, h)
        if opts.integrator == "adaptive":
            return super().advance(part, q, v, a, lam, t, h)
        last = self._last_step
        D = part.D if part is not None else None             # (a new array when re-partitioned)
        if last is not None and last[0] is self._mode_key and last[1] is D:
            fn = last[2]
        else:
            fn = self._step_function(part, (q, v, t))
            self._last_step = (self._mode_key, D, fn)
        if fn is None:
            self.fallback_steps += 1
            return super().advance(part, q, v, a, lam, t, h)
        args, out = fn.args, fn.out
        args[0][:] = q
        args[1][:] = v
        args[2][:] = a
        args[3][0] = t
        args[4][0] = h
        fn.run()
        if opts.method == "mde":
            ok = out[5][0] <= self.SOLVE_TOL and out[6][0] < 1e-12       # (NaN fails both)
            kappa = float(out[7][0])
        else:
            ok = out[5][0] <= self.SOLVE_TOL
            kappa = 1.0
        if not ok:
            self.fallback_steps += 1
            return super().advance(part, q, v, a, lam, t, h)
        self.evaluations += self._evaluations_per_step
        q1, v1, a1, lam1, rec = out[0].copy(), out[1].copy(), out[2].copy(), out[3].copy(), out[4].copy()
        if rec[self._margin_row] < 0.0:
            self._check_domain(rec, q1)
        memo = self._memo
        self._memo = [[q1, lam1, rec, kappa, None, None], *memo[:3]]
        return q1, v1, a1, lam1, 0

    def _newmark(self, q: FloatArray, v: FloatArray, a: FloatArray, lam: FloatArray, t: float, h: float
                 ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
        mode = self._mode()
        plan = self._newmark_plans.get(mode)
        if plan is None:
            sel = np.array(self._fns.selected_rows(self.cm, mode, q), dtype=np.int64)
            it_fn = self._bound(self._fns.newmark_iteration(mode, (q, v, t), self.opts.newmark_jacobian == "exact"))
            fin = self._bound(self._fns.newmark_finish(mode))
            plan = self._newmark_plans[mode] = (sel, it_fn, fin, self.layout_rows(mode))
        sel, it_fn, fin, n_rows = plan
        lam_sel = lam[sel] if lam.size == n_rows else np.zeros(sel.size)
        args = it_fn.args
        args[0][:] = q
        args[1][:] = v
        args[2][:] = a
        args[3][:] = a
        args[4][:] = lam_sel
        args[5][0] = t
        args[6][0] = h
        args[7][:] = self._newmark_c
        out = it_fn.out
        for it in range(1, self.opts.newton_max_iter + 1):
            self.evaluations += 1
            it_fn.run()
            if not out[4][0] <= self.SOLVE_TOL:                      # (also NaN)
                self.fallback_steps += 1
                return _step_newmark(self, q, v, a, lam, t, h)
            args[3][:] = out[0]
            args[4][:] = out[1]
            if out[2][0] > 0.5:
                self.multiplier_tolerance = float(out[3][0])
                for k, arg in enumerate(fin.args):
                    arg[:] = args[k]
                fin.run()
                a_new = args[3].copy()
                q1, v1, lam_all, rec = (x.copy() for x in fin.out)
                self._check_domain(rec, q1)
                self._remember(q1, lam_all, rec)
                return q1, v1, a_new, lam_all, it
        raise SingularConfigurationError(
            f"newmark: Newton-Raphson did not converge in {self.opts.newton_max_iter} iterations at t = {t + h:.6g} s")

    def layout_rows(self, mode: tuple[str, ...]) -> int:
        """Number of closure rows of a contact mode."""
        from ..constraints import pair_row_count
        return sum(r.type.constraint_rows for r in self.model.cut_records) + pair_row_count(self.model, frozenset(mode))

    # ------------------------------------------------------------------ questions about a state
    def jacobian(self, q: FloatArray) -> FloatArray:
        return constraints_with_modes(self.model, q, None, self.released, self.data)[1]

    def partition_ok(self, part: "_Partition", q: FloatArray) -> bool:
        hit = self._recall(q)
        if hit is not None and self.opts.method == "mde" and self.opts.integrator != "adaptive":
            return bool(hit[3] <= self.opts.repartition_cond)
        return super().partition_ok(part, q)

    def contact_forces(self, q: FloatArray, lam: FloatArray) -> dict[str, float]:
        hit = self._recall(q, lam)
        if hit is None:
            return super().contact_forces(q, lam)
        if hit[4] is None:
            hit[4] = dict(zip(self._pair_names, hit[2][self.layout.normals].tolist()))
        return hit[4]  # type: ignore[no-any-return]

    def gaps(self, q: FloatArray) -> dict[str, float]:
        hit = self._recall(q)
        if hit is None:
            return super().gaps(q)
        if hit[5] is None:
            hit[5] = dict(zip(self._pair_names, hit[2][self.layout.gaps].tolist()))
        return hit[5]  # type: ignore[no-any-return]

    def record_into(self, recorder: "_Recorder", t: float, q: FloatArray, v: FloatArray, lam: FloatArray) -> None:
        recorder.add_raw(t, q, v, self._record_of(q, v, lam, t))

    def no_event(self, q: FloatArray, lam: FloatArray, unilateral: Sequence[str]) -> bool:
        hit = self._recall(q, lam)
        if hit is None:
            return super().no_event(q, lam, unilateral)
        key = (self._released, tuple(unilateral))
        idx = self._event_rows.get(key)
        if idx is None:
            L = self.layout
            pair = {n: k for k, n in enumerate(self._pair_names)}
            closed = [L.normals.start + pair[n] for n in unilateral if n not in self._released]
            apart = [L.gaps.start + pair[n] for n in unilateral if n in self._released]
            idx = self._event_rows[key] = tuple(closed + apart)
        rec = hit[2]
        for i in idx:                          # (a handful of pairs: cheaper than a numpy reduction)
            if not rec[i] >= 0.0:
                return False
        return True

    def state_record(self, t: float, q: FloatArray, v: FloatArray, lam: FloatArray) -> StateRecord:
        rec = self._record_of(q, v, lam, t)
        L = self.layout
        return (float(rec[L.kinetic]), float(rec[L.potential]), float(rec[L.max_phi]), rec[L.normals],
                rec[L.tensions], rec[L.lengths])


class _Recorder:
    """The time history, in preallocated arrays (grown when contact events add steps). The
    Python dynamics add :data:`StateRecord` tuples; the compiled dynamics add their record
    vectors whole (``layout``: :class:`linkage.compiled_fns.functions.RecordLayout`), split into
    columns once, by :meth:`columns`."""

    def __init__(self, model: Model, capacity: int, layout: Any = None) -> None:
        self.n = 0
        n_p, n_tp = len(model.pair_records), len(_two_point_names(model))
        cap = max(capacity, 2)
        self.layout = layout
        self.t = np.empty(cap)
        self.q = np.empty((cap, model.nq))
        self.v = np.empty((cap, model.nv))
        if layout is None:
            self._names: tuple[str, ...] = ("t", "q", "v", "scalars", "normals", "tensions", "lengths")
            self.scalars = np.empty((cap, 3))                 # kinetic, potential, max |Phi|
            self.normals = np.empty((cap, n_p))
            self.tensions = np.empty((cap, n_tp))
            self.lengths = np.empty((cap, n_tp))
        else:
            self._names = ("t", "q", "v", "raw")
            self.raw = np.empty((cap, layout.size))

    def _grow(self) -> None:
        for name in self._names:
            arr = getattr(self, name)
            new = np.empty((2 * arr.shape[0],) + arr.shape[1:])
            new[:self.n] = arr[:self.n]
            setattr(self, name, new)

    def _next_row(self, t: float, q: FloatArray, v: FloatArray) -> int:
        """Row of a new state, with its t, q and v written (the count advanced)."""
        if self.n == self.t.shape[0]:
            self._grow()
        k = self.n
        self.t[k] = t
        self.q[k] = q
        self.v[k] = v
        self.n = k + 1
        return k

    def add(self, t: float, q: FloatArray, v: FloatArray, record: StateRecord) -> None:
        k = self._next_row(t, q, v)
        self.scalars[k, 0], self.scalars[k, 1], self.scalars[k, 2] = record[0], record[1], record[2]
        self.normals[k] = record[3]
        self.tensions[k] = record[4]
        self.lengths[k] = record[5]

    def add_raw(self, t: float, q: FloatArray, v: FloatArray, record: FloatArray) -> None:
        """Add a state with its compiled record vector (see the class docstring)."""
        k = self._next_row(t, q, v)           # (first: it may grow self.raw)
        self.raw[k] = record

    def columns(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(scalars (n, 3): kinetic, potential, max |Phi|; normals (n, n_pairs); tensions and
        lengths (n, n_two_point)) of the recorded states."""
        n = self.n
        if self.layout is None:
            return self.scalars[:n], self.normals[:n], self.tensions[:n], self.lengths[:n]
        L, raw = self.layout, self.raw[:n]
        return (raw[:, [L.kinetic, L.potential, L.max_phi]], raw[:, L.normals], raw[:, L.tensions],
                raw[:, L.lengths])


def solve_constrained(M: FloatArray, F: FloatArray, J: FloatArray, rhs: FloatArray
                      ) -> tuple[FloatArray, FloatArray]:
    """Solve M x = F + J^T lam, J x = rhs by the null-space method; returns (x, lam).

    Raises SingularConfigurationError if the mass matrix is singular on the admissible motions
    (a free motion that carries no mass)."""
    nv = M.shape[0]
    mc = J.shape[0]
    if mc:
        U, s, Vt = np.linalg.svd(J)
        r = int(np.sum(s > 1e-10 * max(1.0, float(s[0]))))
        Vr, Nn = Vt[:r].T, Vt[r:].T
        x_p = Vr @ ((U[:, :r].T @ rhs) / s[:r])
    else:
        Nn, x_p = np.eye(nv), np.zeros(nv)
    if Nn.shape[1]:
        Mr = Nn.T @ M @ Nn
        try:
            np.linalg.cholesky(Mr)
            x = x_p + Nn @ np.linalg.solve(Mr, Nn.T @ (F - M @ x_p))
        except np.linalg.LinAlgError:
            if not (np.all(np.isfinite(Mr)) and np.all(np.isfinite(F)) and np.all(np.isfinite(x_p))):
                raise SingularConfigurationError(
                    "non-finite mass matrix, forces or constraint terms (the state left the model's "
                    "domain)") from None
            raise SingularConfigurationError(
                "the mass matrix is singular on the admissible motions: a free motion carries no "
                "mass (give the moving links masses, or hold that freedom; with a contact open, its "
                "closest-point conditions no longer fix the contact parameters)") from None
    else:
        x = x_p
    if not mc:
        return x, np.zeros(0)
    # least-squares multipliers of J^T lam = M x - F from the same SVD (lstsq's cut-off)
    k = int(np.sum(s > np.finfo(float).eps * max(J.shape) * float(s[0]))) if s.size else 0
    lam = U[:, :k] @ ((Vt[:k] @ (M @ x - F)) / s[:k])
    return x, lam


def contact_normal_forces(model: Model, q: FloatArray, lam: FloatArray, released: frozenset[str],
                          data: Data | None = None) -> dict[str, float]:
    """Normal force [N] (compressive positive) of every higher pair from the multipliers."""
    out = {}
    row = sum(r.type.constraint_rows for r in model.cut_records)
    for rec in model.pair_records:
        n_rows = rec.pair.n_rows - (1 if rec.name in released else 0)
        if rec.name in released:
            out[rec.name] = 0.0
            row += n_rows
            continue
        hp = rec.pair
        if hp.planar:
            # rows (P1 - P2) . x1, (P1 - P2) . y1: the multipliers are the force on body 1 in its
            # curve frame, whose outward normal there is (-f', 1) / |.| (no frame pose needed)
            f1 = hp.surface1.derivatives(float(q[rec.iq]))[1]
            out[rec.name] = float(hp.surface1.outward * (f1 * lam[row] - lam[row + 1]) / math.sqrt(1.0 + f1 * f1))
            row += n_rows
            continue
        k1 = int(hp.surface1.n_params)
        e1 = hp.surface1.evaluate(q[rec.iq:rec.iq + k1])
        _, R = model.tree.frame_poses(q, [rec.frame1], workspace(model, data).pin)
        n_out1 = hp.surface1.outward * (R[0] @ e1.nu) / np.linalg.norm(e1.nu)
        out[rec.name] = float(-lam[row:row + 3] @ n_out1)
        row += n_rows
    return out


# ====================================================================== steppers
def _project(model: Model, q: FloatArray, v: FloatArray, released: frozenset[str], data: Data, iters: int = 5
             ) -> tuple[FloatArray, FloatArray]:
    for _ in range(iters):
        Phi, J, _ = constraints_with_modes(model, q, None, released, data)
        if not Phi.size or np.max(np.abs(Phi)) < 1e-13:
            break
        q = model.integrate(q, -np.asarray(np.linalg.lstsq(J, Phi, rcond=None)[0], dtype=float))
    _, J, _ = constraints_with_modes(model, q, None, released, data)
    if J.shape[0]:
        v = v - np.linalg.lstsq(J, J @ v, rcond=None)[0]
    return q, v


def _step_explicit(dyn: _Dynamics, q: FloatArray, v: FloatArray, t: float, dt: float, rk4: bool,
                   a1: FloatArray, semi_implicit: bool = False) -> tuple[FloatArray, FloatArray]:
    """One explicit step; ``a1`` is the acceleration at (q, v, t) (computed at the end of the
    previous step)."""
    m = dyn.model
    if semi_implicit:
        v1 = v + dt * a1
        return m.integrate(q, dt * v1), v1
    if not rk4:
        return m.integrate(q, dt * v), v + dt * a1
    q2, v2 = m.integrate(q, 0.5 * dt * v), v + 0.5 * dt * a1
    a2, _ = dyn.accel(q2, v2, t + 0.5 * dt)
    q3, v3 = m.integrate(q, 0.5 * dt * v2), v + 0.5 * dt * a2
    a3, _ = dyn.accel(q3, v3, t + 0.5 * dt)
    q4, v4 = m.integrate(q, dt * v3), v + dt * a3
    a4, _ = dyn.accel(q4, v4, t + dt)
    return (m.integrate(q, dt / 6.0 * (v + 2 * v2 + 2 * v3 + v4)),
            v + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4))


class _Partition:
    """MDE coordinate partitioning: dependent (D) and independent (I) tangent coordinates."""

    def __init__(self, model: Model, names: Sequence[str] | None) -> None:
        self.model = model
        self.fixed = names is not None
        self.all_names = coordinate_names(model)
        if names is not None:
            unknown = [n for n in names if n not in self.all_names]
            if unknown:
                raise ModelError(f"mde: unknown independent coordinates {unknown}; known: {self.all_names}")
            self.user = {self.all_names.index(n) for n in names}
        else:
            self.user = set()
        self.I = np.array(sorted(self.user), dtype=int)
        self.D = np.zeros(0, dtype=int)
        self.repartitions = 0
        self.col_s = column_scale(model)

    def choose(self, J: FloatArray, initial: bool = False) -> None:
        """Dependent coordinates: the largest pivots of a column-pivoted QR of the unit-free
        Jacobian, among all coordinates (or, with user-named independent coordinates, among the
        others: extra freedoms, e.g. after a contact opens, become independent too)."""
        import scipy.linalg
        nv = self.model.nv
        col_s = column_scale(self.model)
        candidates = np.array([i for i in range(nv) if not (self.fixed and i in self.user)], dtype=int)
        Js = (J * col_s[None, :])[:, candidates]
        if Js.size == 0:
            self.D = np.zeros(0, dtype=int)
        else:
            _, R, piv = scipy.linalg.qr(Js, pivoting=True)
            diag = np.abs(np.diag(R))
            r = int(np.sum(diag > 1e-10 * max(1.0, float(diag[0]) if diag.size else 1.0)))
            full_rank = int(np.linalg.matrix_rank(J * col_s[None, :], tol=1e-10 * max(1.0, float(np.abs(J).max()))))
            if self.fixed and r < full_rank:
                named = sorted(self.all_names[i] for i in self.user)
                if initial:
                    raise ModelError(f"mde: the named independent coordinates {named} leave the closure "
                                     "equations singular; name others")
                raise SingularConfigurationError(
                    f"mde: the named independent coordinates {named} became singular for the closure "
                    "equations during the run (e.g. after a contact opened); name others or let mde choose")
            self.D = np.sort(candidates[piv[:r]])
        self.I = np.array([i for i in range(nv) if i not in set(self.D.tolist())], dtype=int)
        self.repartitions += 1

    def consistent(self, J: FloatArray, max_cond: float) -> bool:
        """True while the dependent block is square in the rank of J and well conditioned."""
        if not J.size:
            return self.D.size == 0
        s = np.linalg.svd(J * self.col_s[None, :], compute_uv=False)
        rank = int(np.sum(s > 1e-10 * max(1.0, float(np.abs(J).max()))))
        return rank == self.D.size and self.condition(J) <= max_cond

    def condition(self, J: FloatArray) -> float:
        JD = J[:, self.D]
        if JD.size == 0:
            return 1.0
        s = np.linalg.svd(JD, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else np.inf

    def complete(self, q_base: FloatArray, dI: FloatArray, vI: FloatArray, released: frozenset[str], data: Data,
                 tol: float = 1e-12, J_base: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
        """Move the independent coordinates by dI from q_base, solve the closure for the
        dependent ones, and the dependent velocities from vI. ``J_base`` (Phi_q at q_base, if
        known) predicts the dependent displacement to first order, which saves a Newton step."""
        m = self.model
        step = np.zeros(m.nv)
        step[self.I] = dI
        if J_base is not None and self.D.size and J_base.shape[0]:
            step[self.D] = np.linalg.lstsq(J_base[:, self.D], -(J_base[:, self.I] @ dI), rcond=None)[0]
        q = m.integrate(q_base, step)
        polished = False
        for _ in range(30):
            Phi, J, _ = constraints_with_modes(m, q, None, released, data)
            if not Phi.size:
                break
            worst = float(np.max(np.abs(Phi)))
            if worst < tol:
                # once within tol, one more correction takes the closure to round-off (unless it
                # is there already), so that the result does not depend on where tol cut the iteration
                if polished or worst < 1e-15:
                    break
                polished = True
            dD = np.linalg.lstsq(J[:, self.D], -Phi, rcond=None)[0]
            corr = np.zeros(m.nv)
            corr[self.D] = dD
            q = m.integrate(q, corr)
        else:
            Phi, J, _ = constraints_with_modes(m, q, None, released, data)
            if Phi.size and not float(np.max(np.abs(Phi))) <= 1e-8 * m.length_scale:
                raise SingularConfigurationError(
                    f"mde: the closure for the dependent coordinates did not converge in 30 Newton "
                    f"steps (max |Phi| = {float(np.max(np.abs(Phi))):.3g}); the partition or the step is unsuitable here")
        v = np.zeros(m.nv)
        v[self.I] = vI
        if self.D.size:
            v[self.D] = np.linalg.lstsq(J[:, self.D], -J[:, self.I] @ vI, rcond=None)[0]
        return q, v


def _step_mde(dyn: _Dynamics, part: _Partition, q: FloatArray, v: FloatArray, t: float, dt: float, rk4: bool,
              a1: FloatArray, semi_implicit: bool = False) -> tuple[FloatArray, FloatArray]:
    I = part.I
    rel = dyn.released
    Jq = dyn.jacobian(q)

    def complete(dI: FloatArray, vI: FloatArray) -> tuple[FloatArray, FloatArray]:
        return part.complete(q, dI, vI, rel, dyn.data, J_base=Jq)
    if semi_implicit:
        vI = v[I] + dt * a1[I]
        return complete(dt * vI, vI)
    if not rk4:
        return complete(dt * v[I], v[I] + dt * a1[I])
    q2, v2 = complete(0.5 * dt * v[I], v[I] + 0.5 * dt * a1[I])
    a2, _ = dyn.accel(q2, v2, t + 0.5 * dt, baumgarte=False)
    q3, v3 = complete(0.5 * dt * v2[I], v[I] + 0.5 * dt * a2[I])
    a3, _ = dyn.accel(q3, v3, t + 0.5 * dt, baumgarte=False)
    q4, v4 = complete(dt * v3[I], v[I] + dt * a3[I])
    a4, _ = dyn.accel(q4, v4, t + dt, baumgarte=False)
    return complete(dt / 6.0 * (v[I] + 2 * v2[I] + 2 * v3[I] + v4[I]),
                    v[I] + dt / 6.0 * (a1[I] + 2 * a2[I] + 2 * a3[I] + a4[I]))


def _step_newmark(dyn: _Dynamics, q: FloatArray, v: FloatArray, a: FloatArray, lam: FloatArray, t: float,
                  dt: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
    """One Newmark step: Newton-Raphson on (a_{n+1}, lambda_{n+1}) of
    M a - F - Phi_q^T lam = 0 and Phi(q_{n+1}) = 0, with
    q_{n+1} = q (+) [dt v + dt^2 ((1/2 - beta) a_n + beta a)], v_{n+1} = v + dt ((1 - g) a_n + g a);
    iteration matrix [[M, -Phi_q^T], [Phi_q, 0]] (tangent stiffness and damping neglected)."""
    m = dyn.model
    beta, gam = dyn.opts.newmark_beta, dyn.opts.newmark_gamma
    tol = dyn.opts.newton_tol
    a_new = a.copy()
    lam_new = lam.copy()
    for it in range(1, dyn.opts.newton_max_iter + 1):
        q1 = m.integrate(q, dt * v + dt * dt * ((0.5 - beta) * a + beta * a_new))
        v1 = v + dt * ((1.0 - gam) * a + gam * a_new)
        dyn.evaluations += 1
        M, F = dyn.forces(q1, v1, t + dt)
        Phi, J, _ = constraints_with_modes(m, q1, None, dyn.released, dyn.data)
        if lam_new.size != J.shape[0]:
            lam_new = np.zeros(J.shape[0])
        R1 = M @ a_new - F - J.T @ lam_new
        R2 = Phi / (beta * dt * dt)
        nv, mc = m.nv, J.shape[0]
        K = np.block([[M, -J.T], [J, np.zeros((mc, mc))]])
        dx = np.linalg.lstsq(K, -np.concatenate([R1, R2]), rcond=None)[0]
        da, dl = dx[:nv], dx[nv:]
        a_new = a_new + da
        lam_new = lam_new + dl
        # relative tolerance on each block; multipliers measured against the forces in play
        a_scale = max(1.0, float(np.max(np.abs(a_new))))
        f_scale = max(1.0, float(np.max(np.abs(F))), float(np.max(np.abs(M @ a_new))))
        l_scale = max(f_scale, float(np.max(np.abs(lam_new)))) if lam_new.size else 1.0
        increments_small = np.max(np.abs(da)) <= tol * a_scale and (not dl.size or np.max(np.abs(dl)) <= tol * l_scale)
        # residuals at the level of round-off also end the iteration (tiny event-located steps
        # amplify round-off in Phi / (beta dt^2))
        residuals_small = (float(np.max(np.abs(R1))) <= 1e-7 * f_scale
                           and (not Phi.size or float(np.max(np.abs(Phi))) <= 1e-10 * m.length_scale))
        if increments_small or residuals_small:
            dyn.multiplier_tolerance = tol * l_scale
            q1 = m.integrate(q, dt * v + dt * dt * ((0.5 - beta) * a + beta * a_new))
            v1 = v + dt * ((1.0 - gam) * a + gam * a_new)
            return q1, v1, a_new, lam_new, it
    raise SingularConfigurationError(
        f"newmark: Newton-Raphson did not converge in {dyn.opts.newton_max_iter} iterations at t = {t + dt:.6g} s")


# ====================================================================== driver
def simulate(model: Model, q0: FloatArray, v0: FloatArray | None, t_end: float, dt: float,
             options: SimulationOptions | None = None,
             progress: Callable[[int, int], None] | None = None, *, data: Data | None = None,
             backend: str = "auto") -> SimulationResult:
    """Simulate the linkage from (q0, v0) to ``t_end`` [s] with step ``dt`` [s].

    Parameters
    ----------
    model : Model (masses, elements, gravity from its Linkage)
    q0 : ndarray, shape (nq,); should satisfy the closure (it is projected onto it)
    v0 : ndarray, shape (nv,) or None (rest); projected onto the admissible velocities
    options : SimulationOptions (method, integrator, stabilisation, contacts)
    data : Data, optional
        Workspace (:meth:`Model.create_data`); a new one when omitted.
    backend : {"auto", "python", "compiled", "compiled-c"}
        See :mod:`linkage.compiled_fns.backend` and the module docstring (default: the compiled
        functions where the tracer covers the model).

    Returns
    -------
    SimulationResult
        status CONVERGED; SINGULAR_JACOBIAN (a singular or non-converging step), STOPPED (a contact
        left the domain of its surface) or MAX_ITER, each with the history up to the failure.
    """
    from ..compiled_fns.runtime import BuildCosts
    opts = options or SimulationOptions()
    if opts.method not in METHODS:
        raise ModelError(f"unknown method {opts.method!r}; known: {list(METHODS)}")
    if opts.method != "newmark" and opts.integrator not in INTEGRATORS:
        raise ModelError(f"unknown integrator {opts.integrator!r}; known: {list(INTEGRATORS)}")
    if not (np.isfinite(t_end) and np.isfinite(dt)) or dt <= 0 or t_end <= 0:
        raise ModelError(f"simulate: t_end and dt must be positive, got {t_end!r}, {dt!r}")
    for name in ("release_force", "engage_penetration"):
        band = getattr(opts, name)
        if not (np.isfinite(band) and band >= 0.0):
            raise ModelError(f"simulate: {name} must be finite and >= 0, got {band!r}")
    if opts.newmark_jacobian not in ("modified", "exact"):
        raise ModelError(f"unknown newmark_jacobian {opts.newmark_jacobian!r}; known: ['modified', 'exact']")
    pair_names = [p.name for p in model.pair_records]
    for n in opts.unilateral:
        if n not in pair_names:
            raise ModelError(f"unilateral: unknown higher pair {n!r}; known: {pair_names}")
    t_wall = _time.perf_counter()
    q = model.check_configuration(q0, "q0")
    v = np.zeros(model.nv) if v0 is None else model.check_velocity(v0, "v0")
    data = workspace(model, data)
    exact_newmark = opts.method == "newmark" and opts.newmark_jacobian == "exact"
    signature = ("simulate", opts.method, opts.integrator, opts.newmark_jacobian, tuple(opts.unilateral))
    be = resolve_backend(model, backend, signature=signature)
    if exact_newmark and be.execution is None:
        raise ModelError("newmark_jacobian='exact' needs the compiled backend (automatic differentiation)"
                         + (f": {be.message}" if be.message else ""))
    costs = BuildCosts()
    dyn: _Dynamics = (_CompiledDynamics(model, opts, data, be.execution, costs) if be.execution is not None
                      else _Dynamics(model, opts, data))
    q, v = _project(model, q, v, dyn.released, data)
    n_steps = int(np.ceil(t_end / dt - 1e-9))
    part = None
    if opts.method == "mde":
        part = _Partition(model, opts.independent)
        part.choose(constraints_with_modes(model, q, None, frozenset(), data)[1], initial=True)
    first_loads = evaluate_loads(model, q, v, wrenches=False, data=data)
    conservative = first_loads.conservative and not first_loads.dissipative
    rec = _Recorder(model, n_steps // max(1, opts.output_every) + 2,
                    dyn.layout if isinstance(dyn, _CompiledDynamics) else None)
    its: list[int] = []
    events: list[ContactEvent] = []

    def record(tt: float, qq: FloatArray, vv: FloatArray, ll: FloatArray) -> None:
        dyn.record_into(rec, tt, qq, vv, ll)

    status, msg = SolverStatus.CONVERGED, "completed"
    t = 0.0
    try:
        a, lam = dyn.accel(q, v, 0.0, baumgarte=opts.method == "ede")
        record(0.0, q, v, lam)
        if opts.method != "newmark" and opts.integrator == "adaptive":
            q, v, t = _run_adaptive(dyn, part, q, v, t_end, dt, opts, record, progress, n_steps)
        else:
            k = 0
            max_steps = 4 * n_steps + 1000          # event steps shorten some steps
            t_eps = 1e-12 * max(1.0, t_end)
            while t < t_end - t_eps:
                if k >= max_steps:
                    status, msg = SolverStatus.MAX_ITER, (f"stopped at t = {t:.6g} s: more than {max_steps} "
                                                          "steps (contact events at one instant?)")
                    break
                h = min(dt, t_end - t)
                state = (q, v, a, lam)
                q, v, a, lam, it = dyn.advance(part, q, v, a, lam, t, h)
                its.append(it)
                q, v, a, lam, t_new = _handle_events(dyn, part, state, q, v, a, lam, t, h, opts, events)
                t = t_new
                k += 1
                if opts.method == "ede" and opts.projection:
                    q, v = _project(model, q, v, dyn.released, data)
                    a, lam = dyn.accel(q, v, t)
                if part is not None and not dyn.partition_ok(part, q):
                    part.choose(dyn.jacobian(q))
                if not math.isfinite(q.dot(q) + v.dot(v)):
                    raise SingularConfigurationError(f"non-finite state at t = {t:.6g} s")
                if k % opts.output_every == 0 or t >= t_end - t_eps:
                    record(t, q, v, lam)
                if progress is not None:
                    progress(min(int(round(t / dt)), n_steps), n_steps)
    except SingularConfigurationError as exc:
        status, msg = SolverStatus.SINGULAR_JACOBIAN, str(exc)
    except SurfaceDomainError as exc:
        status, msg = SolverStatus.STOPPED, f"stopped at t = {t:.6g} s: a contact left its surface: {exc}"
    wall = _time.perf_counter() - t_wall - costs.total_s
    if be.execution == "vm":
        add_vm_time(model, signature, wall)
    n_out = rec.n
    scalars, normals, tensions, lengths = rec.columns()
    T_arr, V_arr = scalars[:, 0].copy(), scalars[:, 1].copy()
    n_done = len(its) if its else n_out - 1
    tp_names = _two_point_names(model)
    return SimulationResult(
        rec.t[:n_out].copy(), rec.q[:n_out].copy(), rec.v[:n_out].copy(), T_arr, V_arr,
        (T_arr + V_arr) if conservative else None, scalars[:, 2].copy(),
        {p: normals[:, k].copy() for k, p in enumerate(pair_names)}, np.array(its, dtype=np.int64),
        tuple(events), opts.method, "newmark" if opts.method == "newmark" else opts.integrator, n_done,
        dyn.evaluations, wall, status, msg, model,
        {e: tensions[:, k].copy() for k, e in enumerate(tp_names)},
        {e: lengths[:, k].copy() for k, e in enumerate(tp_names)}, dyn.backend, costs.total_s,
        be.message)


def _handle_events(dyn: _Dynamics, part: _Partition | None, state: tuple[FloatArray, ...], q: FloatArray,
                   v: FloatArray, a: FloatArray, lam: FloatArray, t: float, h: float, opts: SimulationOptions,
                   events: list[ContactEvent]) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]:
    """Open a unilateral contact whose normal force turned tensile, close one whose gap closed;
    the event time is located by linear interpolation within the step, the step is redone to it,
    and a closing contact gets the impact of :func:`linkage.impact` (restitution)."""
    if not opts.unilateral:
        return q, v, a, lam, t + h
    model = dyn.model
    q0, v0, a0, lam0 = state
    # the usual step: every closed contact pushes and no open one touches (both tolerances are >= 0)
    if dyn.no_event(q, lam, opts.unilateral):
        return q, v, a, lam, t + h
    f1 = dyn.contact_forces(q, lam)
    f0 = dyn.contact_forces(q0, lam0)
    if any(n in dyn.released for n in opts.unilateral):
        g0, g1 = dyn.gaps(q0), dyn.gaps(q)
    else:
        g0 = g1 = {}
    candidates = []
    last = {e.pair: e for e in events}
    force_tol = 1e-9 * max(1.0, max((abs(x) for x in list(f0.values()) + list(f1.values())), default=1.0))
    # Newmark's multipliers are only as good as its Newton tolerance: a normal force inside that
    # band is not a sign to act on (it made a resting contact chatter open/closed)
    force_tol = max(force_tol, dyn.multiplier_tolerance, opts.release_force)
    gap_tol = max(1e-12 * model.length_scale, opts.engage_penetration)
    for n in opts.unilateral:
        # the event time interpolates the crossing of the hysteresis threshold (0 without one)
        if n not in dyn.released and f1[n] < -force_tol:
            band = opts.release_force
            frac = (f0[n] + band) / (f0[n] - f1[n]) if f0[n] > -band else 0.0
            kind = "release"
        elif n in dyn.released and g1[n] < -gap_tol:
            band = opts.engage_penetration
            frac = (g0[n] + band) / (g0[n] - g1[n]) if g0[n] > -band else 0.0
            kind = "engage"
        else:
            continue
        previous = last.get(n)
        banded = opts.release_force > 0.0 if kind == "release" else opts.engage_penetration > 0.0
        if (frac <= 0.0 and previous is not None and previous.t >= t - 1e-15 and previous.kind != kind
                and not banded):
            # the opposite switch at the very instant of the last one: numerical chatter of a
            # grazing contact; keep the mode for this step. With a hysteresis band the switch is
            # real (a re-contact whose force pulls beyond the band opens again at once; the band
            # keeps it from closing again at the same instant)
            continue
        candidates.append((frac, n, kind))
    if not candidates:
        return q, v, a, lam, t + h
    frac, name, kind = min(candidates)
    h_event = max(frac, 0.0) * h
    if h_event > 1e-15:
        q, v, a, lam, _ = dyn.advance(part, q0, v0, a0, lam0, t, h_event)
    else:
        q, v = q0, v0
    if kind == "release":
        dyn.released = dyn.released | {name}
    else:
        dyn.released = dyn.released - {name}
        from .impact import _impact_solve
        v = _impact_solve(model, q, v, None, opts.restitution, dyn.released, restitution_pairs={name},
                          data=dyn.data)[0]
    q, v = _project(model, q, v, dyn.released, dyn.data)
    if part is not None:
        part.choose(constraints_with_modes(model, q, None, dyn.released, dyn.data)[1])
    a, lam = dyn.accel(q, v, t + h_event, baumgarte=opts.method == "ede")
    events.append(ContactEvent(t + h_event, name, kind))
    return q, v, a, lam, t + h_event


def _run_adaptive(dyn: _Dynamics, part: _Partition | None, q: FloatArray, v: FloatArray, t_end: float, dt: float,
                  opts: SimulationOptions, record: Callable[..., None], progress: Callable[[int, int], None] | None,
                  n_out: int) -> tuple[FloatArray, FloatArray, float]:
    """scipy solve_ivp (DOP853) in a local chart q = q_ref (+) delta, re-centred at every output
    time dt; mde integrates the independent coordinates only and completes the rest."""
    from scipy.integrate import solve_ivp
    model = dyn.model
    t = 0.0
    for k in range(n_out):
        h = min(dt, t_end - t)
        q_ref = q.copy()
        if part is None:
            def rhs(tt: float, y: FloatArray) -> FloatArray:
                d, vv = y[:model.nv], y[model.nv:]
                qq = model.integrate(q_ref, d)
                aa, _ = dyn.accel(qq, vv, tt)
                dd = np.linalg.solve(model.tree.dintegrate_dv(q_ref, d), vv)
                return np.concatenate([dd, aa])
            sol = solve_ivp(rhs, (t, t + h), np.concatenate([np.zeros(model.nv), v]), method="DOP853",
                            rtol=opts.rtol, atol=opts.atol)
            if not sol.success:
                raise SingularConfigurationError(f"adaptive integrator failed at t = {t:.6g} s: {sol.message}")
            y = sol.y[:, -1]
            q, v = model.integrate(q_ref, y[:model.nv]), y[model.nv:]
            if opts.projection:
                q, v = _project(model, q, v, dyn.released, dyn.data)
        else:
            I = part.I
            v_ref = v.copy()

            def rhs(tt: float, y: FloatArray) -> FloatArray:
                dI, vI = y[:I.size], y[I.size:]
                qq, vv = part.complete(q_ref, dI, vI, dyn.released, dyn.data)
                aa, _ = dyn.accel(qq, vv, tt, baumgarte=False)
                return np.concatenate([vI, aa[I]])
            sol = solve_ivp(rhs, (t, t + h), np.concatenate([np.zeros(I.size), v_ref[I]]), method="DOP853",
                            rtol=opts.rtol, atol=opts.atol)
            if not sol.success:
                raise SingularConfigurationError(f"adaptive integrator failed at t = {t:.6g} s: {sol.message}")
            y = sol.y[:, -1]
            q, v = part.complete(q_ref, y[:I.size], y[I.size:], dyn.released, dyn.data)
            J = constraints_with_modes(model, q, None, dyn.released, dyn.data)[1]
            if not part.consistent(J, opts.repartition_cond):
                part.choose(J)
        t += h
        a, lam = dyn.accel(q, v, t)
        if (k + 1) % opts.output_every == 0 or k == n_out - 1:
            record(t, q, v, lam)
        if progress is not None:
            progress(k + 1, n_out)
    return q, v, t


__all__ = ["SimulationOptions", "SimulationResult", "ContactEvent", "simulate", "coordinate_names",
           "solve_constrained", "contact_normal_forces", "METHODS", "INTEGRATORS"]
