"""Position closure (damped Gauss-Newton on the stacked closure + input residual, tangent-space
updates) and branch-tracking sweeps of one input."""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import Data, Model, workspace
from ..compiled_fns.backend import resolve_backend, resolve_backend_in
from ..compiled_fns.runtime import BuildCosts, add_vm_time
from ..constraints import joint_values, scaled
from ..exceptions import ClosureError, ConvergenceError, ModelError, SurfaceDomainError
from ..results import SolverStatus, StatusMixin, freeze_arrays
from ._common import column_scale, driver_rows, normalise_inputs, split_by_joint, stacked

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class ClosureOptions:
    """Knobs of :func:`close_loops`.

    tol: convergence tolerance on the unit-free residual (length rows divided by the model's
    length scale), infinity norm. max_iter: Newton iterations. min_step: smallest line-search
    fraction before the Levenberg-Marquardt fallback. rank_rtol: relative singular-value
    tolerance used to flag a singular Jacobian.
    """

    tol: float = 1e-10
    max_iter: int = 50
    min_step: float = 1.0 / 1024.0
    rank_rtol: float = 1e-9


@dataclass(frozen=True, slots=True)
class ClosureResult(StatusMixin):
    """Position closure. q: shape (nq,); residual: Phi(q) at return, shape (n_constraints,)
    [m | -]; residual_norm: unit-free infinity norm of closure and input residuals;
    worst_loop: the cut joint (loop) with the largest closure residual; backend: what ran
    ("python", "compiled-vm", "compiled-c"), build_time_s [s]: time this call spent building
    compiled functions (0 when cached), wall_time_s [s]: the analysis alone (build excluded),
    backend_message: why the requested backend did not run as asked ("" if it did)."""

    failure_error: ClassVar[type[ConvergenceError]] = ClosureError

    q: FloatArray
    status: SolverStatus
    iterations: int
    residual: FloatArray
    residual_norm: float
    inputs: Mapping[str, FloatArray]
    worst_loop: str | None
    message: str = ""
    model: Model | None = field(default=None, repr=False, compare=False)
    backend: str = "python"
    build_time_s: float = 0.0
    wall_time_s: float = 0.0
    backend_message: str = ""

    def __post_init__(self) -> None:
        self.q.setflags(write=False)              # (the fields freeze_arrays would walk, directly:
        self.residual.setflags(write=False)       # a closure in a loop pays this every call)
        for x in self.inputs.values():
            x.setflags(write=False)

    @property
    def joints(self) -> dict[str, FloatArray]:
        """Every joint's variables at q [rad | m] (see :func:`linkage.joint_values`)."""
        assert self.model is not None
        return joint_values(self.model, self.q)


def _step(JFs: FloatArray, Fs: FloatArray) -> FloatArray:
    """Gauss-Newton step: LU solve for a square system, minimum-norm least squares otherwise."""
    if JFs.shape[0] == JFs.shape[1]:
        try:
            dx = np.asarray(np.linalg.solve(JFs, -Fs), dtype=float)
        except np.linalg.LinAlgError:      # exactly singular: the least-squares step below
            dx = np.full(JFs.shape[1], np.nan)
        if np.all(np.isfinite(dx)):
            return dx
    return np.asarray(np.linalg.lstsq(JFs, -Fs, rcond=None)[0], dtype=float)


def _newton(model: Model, q: FloatArray, names: list[str], targets: FloatArray,
            opts: ClosureOptions, data: Data) -> tuple[FloatArray, SolverStatus, int, float, str]:
    q, status, it, norm, msg, _ = _newton_full(model, q, names, targets, opts, data)
    return q, status, it, norm, msg


def _newton_full(model: Model, q: FloatArray, names: list[str], targets: FloatArray,
                 opts: ClosureOptions, data: Data) -> tuple[FloatArray, SolverStatus, int, float, str,
                                                            tuple[FloatArray, FloatArray]]:
    """Damped Gauss-Newton; also returns the stacked residual F (SI) and the unit-free stacked
    Jacobian at the returned q."""
    col_s = column_scale(model)
    F, JF, Fs, JFs = stacked(model, q, names, targets, data)
    norm = float(np.max(np.abs(Fs))) if Fs.size else 0.0
    it = 0
    mu = 0.0
    while norm > opts.tol:
        if it >= opts.max_iter:
            return q, SolverStatus.MAX_ITER, it, norm, f"no convergence in {it} iterations", (F, JFs)
        it += 1
        if mu == 0.0:
            dx = _step(JFs, Fs)
        else:
            n = JFs.shape[1]
            dx = np.asarray(np.linalg.solve(JFs.T @ JFs + mu * np.eye(n), -JFs.T @ Fs), dtype=float)
        step = 1.0
        accepted = False
        while step >= opts.min_step:
            q_try = model.integrate(q, step * dx * col_s)
            try:
                F_t, JF_t, Fs_t, JFs_t = stacked(model, q_try, names, targets, data)
            except SurfaceDomainError:
                step *= 0.5          # the step left a contact surface's domain: shorten it
                continue
            norm_t = float(np.max(np.abs(Fs_t)))
            if norm_t < (1.0 - 1e-4 * step) * norm or norm_t <= opts.tol:
                accepted = True
                break
            step *= 0.5
        if accepted:
            q, F, JF, Fs, JFs, norm = q_try, F_t, JF_t, Fs_t, JFs_t, norm_t
            mu = 0.0 if step == 1.0 else mu
            continue
        # Gauss-Newton direction failed: Levenberg-Marquardt damping, growing.
        sig = float(np.linalg.norm(JFs, 2)) if JFs.size else 1.0
        mu = max(10.0 * mu, 1e-6 * sig * sig)
        if mu > 1e6 * sig * sig:
            return (q, SolverStatus.DIVERGED, it, norm, "residual cannot be reduced (no descent direction)",
                    (F, JFs))
    return q, SolverStatus.CONVERGED, it, norm, "converged", (F, JFs)


class _CompiledClosure:
    """The compiled closure of one set of inputs (linkage.compiled_fns), bound to a Data:
    ``__call__(q)`` is one Gauss-Newton step (F [SI], unit-free norm, q (+) dx, domain margin);
    :meth:`solve` takes three steps in one call. The one-step function is bound on first use
    (most closures end in :meth:`solve`); ``costs`` is the current analysis's, set by
    :func:`_compiled_closure`."""

    def __init__(self, data: Data, names: list[str], targets: FloatArray, execution: str, costs: Any) -> None:
        from ..compiled_fns.functions import closure_solve
        from ..compiled_fns.runtime import bound
        self.data, self.names, self.execution, self.costs = data, names, execution, costs
        self.targets = targets.copy()
        self._step: Any = None
        self.solver = bound(data, *closure_solve(names, calls=execution == "c"), execution=execution, costs=costs)
        self.solver.args[1][:] = targets

    def aim(self, targets: FloatArray, costs: Any) -> None:
        """Hold the inputs at ``targets``; charge builds to ``costs``."""
        self.costs = costs
        if targets.size:
            self.targets[:] = targets
            self.solver.args[1][:] = targets
            if self._step is not None:
                self._step.args[1][:] = targets

    def solve(self, q: FloatArray, tol: float) -> tuple[FloatArray, FloatArray, float, int] | None:
        """(q, F, norm, iterations) after three compiled Gauss-Newton steps from q, or None when
        they did not converge within ``tol`` with every step descending (or met a surface's
        domain edge, or a refused solve)."""
        fn = self.solver
        fn.args[0][:] = q
        fn.args[2][0] = tol
        fn.run()
        out = fn.out
        norm, iterations, descended, margin = out[2].item(), out[3].item(), out[4].item(), out[5].item()
        if norm <= tol and descended > 0.5 and margin >= 0.0:
            return out[0].copy(), out[1].copy(), norm, int(iterations)
        return None

    def __call__(self, q: FloatArray) -> tuple[FloatArray, float, FloatArray, float]:
        fn = self._step
        if fn is None:
            from ..compiled_fns.functions import closure_newton
            from ..compiled_fns.runtime import bound
            fn = self._step = bound(self.data, *closure_newton(self.names), execution=self.execution,
                                    costs=self.costs)
            fn.args[1][:] = self.targets
        fn.args[0][:] = q
        fn.run()
        out = fn.out
        return out[0].copy(), float(out[1][0]), out[3].copy(), float(out[4][0])


def _compiled_closure(data: Data, names: list[str], targets: FloatArray, execution: str, costs: Any
                      ) -> _CompiledClosure:
    """The :class:`_CompiledClosure` of ``names`` bound to ``data`` (kept in the Data), aimed at
    ``targets``."""
    key = ("closure", tuple(names), execution)
    hit = data.buffers.get(key)
    if hit is None:
        hit = data.buffers[key] = _CompiledClosure(data, names, targets, execution, costs)
    else:
        hit.aim(targets, costs)
    return hit


def _newton_compiled(model: Model, q: FloatArray, names: list[str], targets: FloatArray, opts: ClosureOptions,
                     data: Data, step: _CompiledClosure, one_call: bool = True
                     ) -> tuple[FloatArray, SolverStatus, int, float, str, tuple[FloatArray, FloatArray | None]]:
    """:func:`_newton_full` with compiled full Gauss-Newton steps; the first step that a full step
    does not improve (line search, Levenberg-Marquardt, a contact leaving its surface) continues
    on the Python path from there. Once converged, one more full step is taken if it lowers the
    residual (the compiled step uses an independent subset of the rows, so its iterates differ
    from the Python path's at the level of the tolerance; the polish brings both to round-off).
    With ``one_call``, first of all three steps in one compiled call: enough from a neighbouring
    configuration."""
    if one_call and opts.max_iter >= 3:
        solved = step.solve(q, opts.tol)
        if solved is not None:
            q_s, F_s, norm_s, it_s = solved
            return q_s, SolverStatus.CONVERGED, it_s, norm_s, "converged", (F_s, None)
    F, norm, q_next, margin = step(q)
    it = 0
    while margin >= 0.0 and norm > opts.tol:
        if it >= opts.max_iter:
            return q, SolverStatus.MAX_ITER, it, norm, f"no convergence in {it} iterations", (F, None)
        F_t, norm_t, q_next_t, margin_t = step(q_next)
        if margin_t < 0.0 or not (norm_t < (1.0 - 1e-4) * norm or norm_t <= opts.tol):
            break
        it += 1
        q, F, norm, q_next, margin = q_next, F_t, norm_t, q_next_t, margin_t
    else:
        if margin >= 0.0:
            if norm > 1e-14 and it < opts.max_iter:
                F_t, norm_t, _, margin_t = step(q_next)
                if margin_t >= 0.0 and norm_t < norm:
                    q, F, norm, it = q_next, F_t, norm_t, it + 1
            return q, SolverStatus.CONVERGED, it, norm, "converged", (F, None)
    rest = ClosureOptions(tol=opts.tol, max_iter=max(opts.max_iter - it, 0), min_step=opts.min_step,
                          rank_rtol=opts.rank_rtol)
    q, status, it_py, norm, msg, (F, JFs) = _newton_full(model, q, names, targets, rest, data)
    return q, status, it + it_py, norm, msg, (F, JFs)


_DEFAULT_OPTIONS = ClosureOptions()


def _worst_loop(model: Model, data: Data, residual: FloatArray) -> str | None:
    """The loop (cut joint or higher pair) of the largest unit-free closure residual (the row
    scale and the owner of each row kept in the Data)."""
    if not residual.size:
        return None
    hit: tuple[FloatArray, tuple[str, ...]] | None = data.buffers.get("closure rows")
    if hit is None:
        row_scale, _ = scaled(model, residual=np.ones(model.n_constraints))
        assert row_scale is not None
        owners = [""] * model.n_constraints
        for r in model.cut_records:
            owners[r.row_offset:r.row_offset + r.type.constraint_rows] = [r.name] * r.type.constraint_rows
        for p in model.pair_records:
            owners[p.row_offset:p.row_offset + p.pair.n_rows] = [p.name] * p.pair.n_rows
        hit = data.buffers["closure rows"] = (row_scale, tuple(owners))
    return hit[1][int(np.abs(residual * hit[0]).argmax())]


def close_loops(model: Model, q0: FloatArray | None = None, inputs: Mapping[str, Any] | None = None,
                options: ClosureOptions | None = None, *, data: Data | None = None,
                backend: str = "auto") -> ClosureResult:
    """Close every loop with the ``inputs`` joints held at the given values.

    Parameters
    ----------
    model : Model
    q0 : ndarray, shape (nq,), optional
        Starting configuration (default: the design configuration).
    inputs : mapping joint name -> value(s) [rad | m], optional
        Joint variables to hold (SI; one value per variable of the joint).
    options : ClosureOptions, optional
    data : Data, optional
        Workspace (:meth:`Model.create_data`); a new one when omitted.
    backend : {"auto", "python", "compiled", "compiled-c"}
        See :mod:`linkage.compiled_fns.backend` (default: compiled functions where supported).

    Returns
    -------
    ClosureResult
        Freedoms not fixed by the inputs take the minimum-norm correction (they stay near q0).

    Raises
    ------
    ModelError
        Unknown input joint, wrong number of values, bad q0.
    """
    opts = options or _DEFAULT_OPTIONS
    data = workspace(model, data)
    q = model.check_configuration(model.design_q if q0 is None else q0, "q0")
    names, targets = normalise_inputs(model, inputs)
    signature = ("closure", tuple(names))
    be = resolve_backend_in(data, backend, kinematics_only=True, signature=signature)
    costs = BuildCosts()
    t0 = time.perf_counter()
    if be.execution is not None:
        step = _compiled_closure(data, names, targets, be.execution, costs)
        q, status, it, norm, msg, (F, _) = _newton_compiled(model, np.array(q), names, targets, opts, data, step)
    else:
        q, status, it, norm, msg, (F, _) = _newton_full(model, np.array(q), names, targets, opts, data)
    wall = time.perf_counter() - t0 - costs.total_s
    if be.execution == "vm":
        add_vm_time(model, signature, wall)
    r = F[:model.n_constraints].copy()
    worst = _worst_loop(model, data, r)
    if status is not SolverStatus.CONVERGED:
        msg = (f"closure of {model.name!r} failed ({status.value}): {msg}; residual {norm:.3e} "
               f"(unit-free), largest in the loop cut at joint {worst!r}")
    held = split_by_joint(model, names, targets)
    return ClosureResult(q, status, it, r, norm, held, worst, msg, model, be.name, costs.total_s, wall, be.message)


# ---------------------------------------------------------------------- sweeps
@dataclass(frozen=True, slots=True)
class SweepResult(StatusMixin):
    """Closure along a sweep of one input. ``values`` are the input values reached (SI),
    ``q`` shape (n, nq), ``iterations`` Newton iterations per point (summed over sub-steps),
    ``residual_norm`` per point (unit-free). ``stopped_at`` is the first requested value that
    could not be reached on the same branch (None when the sweep completed) and ``reason`` says
    why. ``wall_time_s`` [s]: the sweep alone (building compiled functions, ``build_time_s``,
    excluded); ``backend`` / ``backend_message`` as in :class:`ClosureResult`."""

    failure_error: ClassVar[type[ConvergenceError]] = ClosureError

    joint: str
    values: FloatArray
    q: FloatArray
    iterations: NDArray[np.int64]
    residual_norm: FloatArray
    status: SolverStatus
    stopped_at: float | None
    reason: str
    wall_time_s: float
    model: Model | None = field(default=None, repr=False, compare=False)
    backend: str = "python"
    build_time_s: float = 0.0
    backend_message: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, "values", "q", "iterations", "residual_norm")

    @property
    def completed(self) -> bool:
        return self.status is SolverStatus.CONVERGED

    @property
    def joints(self) -> dict[str, FloatArray]:
        """Each joint's variables along the sweep, shape (n, dof) [rad | m]."""
        assert self.model is not None
        series: dict[str, list[FloatArray]] = {r.name: [] for r in self.model.records}
        data = self.model.create_data()
        for qq in self.q:
            for name, x in joint_values(self.model, qq, data).items():
                series[name].append(x)
        return {n: np.array(v).reshape(len(self.q), -1) for n, v in series.items()}


def _tangent(model: Model, JFs: FloatArray, is_angle: NDArray[np.bool_], k: int) -> tuple[FloatArray, float]:
    """Tangent (nv,) of the closure path per unit of input variable k, from the unit-free
    stacked Jacobian, and its conditioning (smallest / largest singular value; 0 if rank deficient)."""
    m = JFs.shape[0]
    rhs = np.zeros(m)
    rhs[m - len(is_angle) + k] = 1.0 if is_angle[k] else 1.0 / model.length_scale
    sol, _, rank, sv = np.linalg.lstsq(JFs, rhs, rcond=None)
    cond = float(sv[-1] / sv[0]) if sv.size and sv[0] > 0 and rank == min(JFs.shape) else 0.0
    return sol * column_scale(model), cond


def sweep(model: Model, joint: str, values: "ArrayLike", q0: FloatArray | None = None,
          fixed_inputs: Mapping[str, Any] | None = None, options: ClosureOptions | None = None,
          max_subdivisions: int = 8, *, data: Data | None = None, backend: str = "auto",
          progress: Callable[[int, int], None] | None = None) -> SweepResult:
    """Track one assembly branch while the (single-variable) input ``joint`` runs through
    ``values`` [rad | m], the ``fixed_inputs`` held.

    Predictor: the velocity solution (tangent of the closure path); corrector: Newton. A step
    whose corrector moves the configuration by more than half the predicted step, or that does
    not converge, is refused as a possible branch jump and subdivided; when even
    ``2**-max_subdivisions`` of the step fails, the sweep stops and reports where and why (toggle,
    branch point or the end of the assembly range) instead of jumping branch. ``backend``: see
    :func:`close_loops` (compiled: each predictor-corrector step is one compiled call, with the
    Python corrector taking over a step that does not converge in its four Newton iterations).

    ``progress(done, total)``, if given, is called after each value is reached.

    Returns
    -------
    SweepResult
        ``status`` CONVERGED when every value was reached, STOPPED otherwise (with
        ``stopped_at`` and ``reason``, its values in rad or m); the first closure's failure is
        reported the same way.
    """
    from ..compiled_fns.runtime import BuildCosts
    opts = options or ClosureOptions()
    t0 = time.perf_counter()
    data = workspace(model, data)
    rec = model.record(joint)
    if rec.type.dof != 1:
        raise ModelError(f"sweep: joint {joint!r} has {rec.type.dof} variables; sweep a 1-variable joint")
    vals = np.asarray(values, dtype=float)
    if vals.ndim != 1 or vals.size == 0 or not np.all(np.isfinite(vals)):
        raise ModelError("sweep: values must be a non-empty 1-D array of finite numbers")
    fixed = dict(fixed_inputs or {})
    if joint in fixed:
        raise ModelError(f"sweep: joint {joint!r} is both swept and fixed")
    all_inputs = {joint: vals[0], **fixed}
    names, targets = normalise_inputs(model, all_inputs)
    q_start = model.check_configuration(model.design_q if q0 is None else q0, "q0")
    k = 0
    signature = ("sweep", tuple(names))
    be = resolve_backend(model, backend, kinematics_only=True, signature=signature)
    costs = BuildCosts()
    compiled_step = None
    if be.execution is not None:
        from ..compiled_fns.functions import sweep_step
        from ..compiled_fns.runtime import bound
        newton = _compiled_closure(data, names, targets, be.execution, costs)
        q, st, it, nrm, msg, (Fs, JFs_opt) = _newton_compiled(model, np.array(q_start), names, targets, opts,
                                                               data, newton)
        compiled_step = bound(data, *sweep_step(names), execution=be.execution, costs=costs)
        compiled_step.args[3][0] = opts.tol
    else:
        q, st, it, nrm, msg, (Fs, JFs_opt) = _newton_full(model, np.array(q_start), names, targets, opts, data)

    def finish(status: SolverStatus, stopped_at: float | None, reason: str, values: FloatArray, qs: FloatArray,
               iterations: NDArray[np.int64], norms: FloatArray) -> SweepResult:
        wall = time.perf_counter() - t0 - costs.total_s
        if be.execution == "vm":
            add_vm_time(model, signature, wall)
        return SweepResult(joint, values, qs, iterations, norms, status, stopped_at, reason, wall, model, be.name,
                           costs.total_s, be.message)
    if st is not SolverStatus.CONVERGED:
        return finish(st, float(vals[0]), f"sweep of {joint!r}: the first closure failed ({msg}), residual {nrm:.3e}",
                      np.zeros(0), np.zeros((0, model.nq)), np.zeros(0, dtype=np.int64), np.zeros(0))
    is_angle = driver_rows(model, q, names, targets, data)[2]
    col_s = column_scale(model)
    corr_opts = ClosureOptions(tol=opts.tol, max_iter=min(opts.max_iter, 25), min_step=opts.min_step,
                               rank_rtol=opts.rank_rtol)
    JFs = JFs_opt          # the Python predictor's Jacobian (the compiled step makes its own)

    def correct(q: FloatArray, JFs: FloatArray | None, current: float, delta: float
                ) -> tuple[FloatArray, SolverStatus, int, float, float, float, FloatArray | None]:
        """Predictor and corrector of one (sub-)step: (q_new, status, iterations, norm,
        predictor length, corrector length, unit-free stacked Jacobian at q_new or None);
        raises SurfaceDomainError when a contact leaves its surface."""
        tgt = targets.copy()
        tgt[k] = current + delta
        if compiled_step is not None:
            fn = compiled_step
            fn.args[0][:] = q
            fn.args[1][:] = tgt
            fn.args[1][k] = current
            fn.args[2][0] = delta
            fn.run()
            if float(fn.out[5][0]) < 0.0:
                raise SurfaceDomainError("a contact left its surface's domain during the step")
            q_pred = fn.out[1].copy()
            pred_len = float(fn.out[4][0])
            if float(fn.out[2][0]) <= opts.tol:
                q_new, st, it, nrm = fn.out[0].copy(), SolverStatus.CONVERGED, int(fn.out[3][0]), float(fn.out[2][0])
                JFs_n = None
            else:
                q_new, st, it, nrm, _, (_, JFs_n) = _newton_full(model, q_pred, names, tgt, corr_opts, data)
        else:
            assert JFs is not None
            t, _ = _tangent(model, JFs, is_angle, k)
            q_pred = model.integrate(q, t * delta)
            q_new, st, it, nrm, _, (_, JFs_n) = _newton_full(model, q_pred, names, tgt, corr_opts, data)
            pred_len = float(np.max(np.abs(t * delta / col_s)))
        corr_len = float(np.max(np.abs(model.difference(q_pred, q_new) / col_s)))
        return q_new, st, it, nrm, pred_len, corr_len, JFs_n

    qs, its, norms, reached = [q], [it], [nrm], [float(vals[0])]
    status, stopped_at, reason = SolverStatus.CONVERGED, None, "completed"
    current = float(vals[0])
    for target in vals[1:]:
        total_its, sub, ok = 0, 0, True
        while current != target:
            delta = (target - current) / (2 ** sub)
            try:
                q_new, st, it, nrm, pred_len, corr_len, JFs_n = correct(q, JFs, current, delta)
            except SurfaceDomainError:
                # the predictor left a contact surface's domain: shorten the step
                sub += 1
                if sub > max_subdivisions:
                    ok = False
                    break
                continue
            total_its += it
            if st is SolverStatus.CONVERGED and corr_len <= 0.5 * pred_len + 100.0 * opts.tol:
                q, JFs = q_new, JFs_n
                current = current + delta
                if abs(current - target) <= 1e-12 * max(1.0, abs(target)):
                    current = float(target)
                sub = max(sub - 1, 0)
                continue
            sub += 1
            if sub > max_subdivisions:
                ok = False
                break
        if not ok:
            if JFs is None:
                JFs = stacked(model, q, names, _with(targets, k, current), data)[3]
            _, cond = _tangent(model, JFs, is_angle, k)
            kind = ("the stacked Jacobian is near singular there (toggle or branch point)"
                    if cond < 1e-6 else "the closure cannot follow the branch (end of the assembly range)")
            status, stopped_at = SolverStatus.STOPPED, float(target)
            unit = "m" if rec.type.variable_kinds[0] == "length" else "rad"
            reason = (f"sweep of {joint!r} stopped at {current:.6g} {unit} before reaching {target:.6g} {unit}: "
                      f"{kind}; conditioning {cond:.2e}")
            break
        qs.append(q)
        its.append(total_its)
        norms.append(nrm)
        reached.append(current)
        if progress is not None:
            progress(len(reached), vals.size)
    return finish(status, stopped_at, reason, np.array(reached), np.array(qs), np.array(its, dtype=np.int64),
                  np.array(norms))


def _with(targets: FloatArray, k: int, value: float) -> FloatArray:
    out = targets.copy()
    out[k] = value
    return out


__all__ = ["ClosureOptions", "ClosureResult", "close_loops", "SweepResult", "sweep"]
