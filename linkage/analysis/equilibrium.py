"""Spring-restrained equilibrium (seed 003, after Livermore 1967: Newton on the free
generalised coordinates, [K]{dq} = {dF}) on the closure manifold, with a trust region and a
line search on the total potential energy, and a stability verdict from the reduced stiffness."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.linalg.lapack
from numpy.typing import NDArray

from ..compiled import Data, Model, workspace
from ..compiled_fns.backend import resolve_backend_in
from ..compiled_fns.runtime import add_vm_time
from ..constraints import joint_values, joint_variable_rows, residual_and_jacobian
from ..compiled_fns.support import unsupported_reason
from ..exceptions import SurfaceDomainError, UnsupportedModelError
from ..forces import BodyTorque, Ligament, PointDamper, PointForce, PointSpring
from ..loads import ElementState, build_loads_plan, evaluate_loads, loads_are_conservative
from ..results import SolverStatus, StatusMixin, freeze_arrays
from ._common import column_scale, normalise_inputs
from .position import ClosureOptions, close_loops

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class EquilibriumOptions:
    """force_tol: convergence on the reduced generalised force [N | N m] (scaled by the largest
    applied generalised force); max_iter: Newton iterations (IMP ZERO(EQUILIB) default 25);
    trust_radius: initial largest step in unit-free tangent coordinates; fd_step: step of the
    finite-difference reduced stiffness, used only for a model whose force elements the tracer
    does not cover (the stiffness is otherwise exact, :func:`reduced_stiffness`; with forward
    differences, once a full Newton step has cut the reduced force tenfold, the previous
    stiffness is carried to the new free basis instead of being recomputed);
    stability_tol: relative eigenvalue tolerance."""

    force_tol: float = 1e-9
    max_iter: int = 50
    trust_radius: float = 1.0
    fd_step: float = 1e-6
    stability_tol: float = 1e-8
    closure: ClosureOptions = field(default_factory=lambda: ClosureOptions(tol=1e-11))


@dataclass(frozen=True, slots=True)
class EquilibriumResult(StatusMixin):
    """Equilibrium: q (nq,); reduced_stiffness (f, f) [N/m | N m/rad] in the free coordinates
    ``free_basis`` (nv, f); residual: max |reduced generalised force|; stability: 'stable'
    (reduced stiffness positive definite), 'neutral' (singular), 'unstable' (a negative
    eigenvalue), or 'rigid' (no free coordinate); potential [J]; elements: element states;
    backend, build_time_s [s], wall_time_s [s] (the analysis alone), backend_message: as in
    :class:`linkage.ClosureResult`."""

    q: FloatArray
    status: SolverStatus
    iterations: int
    residual: float
    reduced_stiffness: FloatArray
    free_basis: FloatArray
    stiffness_eigenvalues: FloatArray
    stability: str
    potential: float
    elements: tuple[ElementState, ...]
    message: str = ""
    model: Model | None = field(default=None, repr=False, compare=False)
    backend: str = "python"
    build_time_s: float = 0.0
    wall_time_s: float = 0.0
    backend_message: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, "q", "reduced_stiffness", "free_basis", "stiffness_eigenvalues")

    @property
    def joints(self) -> dict[str, FloatArray]:
        assert self.model is not None
        return joint_values(self.model, self.q)

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status.value, "iterations": self.iterations, "residual": self.residual,
                "stability": self.stability, "potential_J": self.potential,
                "reduced_stiffness": self.reduced_stiffness.tolist(),
                "elements": {e.name: {"kind": e.kind, "force": e.force if not isinstance(e.force, tuple)
                                      else list(e.force), "length": e.length, "slack": e.slack}
                             for e in self.elements},
                "message": self.message}


def _free_basis(model: Model, q: FloatArray, names: list[str], data: Data) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Basis (nv, f) of the admissible motions (closure rows and held inputs fixed), in
    tangent coordinates, orthonormal in unit-free coordinates; also Phi_q and D."""
    _, J = residual_and_jacobian(model, q, data)
    D = joint_variable_rows(model, q, names, data)[1] if names else np.zeros((0, model.nv))
    return _basis(model, J, D), J, D


def _svd_vt(A: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Singular values and V^T (n, n) of A (m, n): LAPACK's dgesdd as numpy.linalg.svd calls it
    (the same results), without numpy's wrapper (half the time of a small SVD)."""
    _, sv, Vt, info = scipy.linalg.lapack.dgesdd(A, compute_uv=1, full_matrices=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"SVD did not converge (dgesdd info {info})")
    return sv, Vt


def _eigh(K: FloatArray, vectors: bool = True) -> tuple[FloatArray, FloatArray]:
    """Eigenvalues (ascending) and eigenvectors of the symmetric K from its lower triangle:
    LAPACK's dsyevd as numpy.linalg.eigh / eigvalsh call it (the same results), without numpy's
    wrapper (eigenvectors: an empty array when ``vectors`` is False)."""
    w, U, info = scipy.linalg.lapack.dsyevd(K, compute_v=1 if vectors else 0, lower=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"eigenvalues did not converge (dsyevd info {info})")
    return w, U


def _lagrangian_gradient(model: Model, q: FloatArray, lam: FloatArray, tau: FloatArray, names: list[str],
                         data: Data, elements: Sequence[Any] | None = None) -> FloatArray:
    """-(Q + Phi_q^T lam + D^T tau) at q with the multipliers held."""
    Q = evaluate_loads(model, q, elements=elements, wrenches=False, data=data).Q
    _, J = residual_and_jacobian(model, q, data)
    g = Q + J.T @ lam
    if names:
        g = g + joint_variable_rows(model, q, names, data)[1].T @ tau
    return -g


def reduced_stiffness(model: Model, q: FloatArray, names: list[str], N: FloatArray, h: float = 1e-6,
                      scheme: str = "central", known: tuple[Any, FloatArray, FloatArray] | None = None,
                      data: Data | None = None, elements: Sequence[Any] | None = None
                      ) -> tuple[FloatArray, FloatArray]:
    """Reduced stiffness K_r = N^T (d^2 L / dq^2) N (f, f) of the Lagrangian
    L = V - lambda . Phi - tau . (x - x_held) on the admissible directions N (multipliers from the
    least-squares balance at q), and the reduced generalised force N^T Q (f,).

    The Hessian is exact: the derivative, along the configuration manifold, of the traced
    generalised force -(Q + Phi_q^T lambda + D^T tau) (automatic differentiation,
    :mod:`linkage.compiled_fns`; for non-conservative loads its symmetric part). Only for a
    model whose elements the tracer does not cover, central (``scheme="forward"``: forward,
    half the cost, relative error ~1e-6) differences of that force with step ``h``.
    ``known`` = (loads, Phi_q, D) already evaluated at q. ``elements``: the force elements (default:
    the linkage's), traced like the linkage's own where the tracer covers them."""
    data = workspace(model, data)
    if known is None:
        loads = evaluate_loads(model, q, elements=elements, wrenches=False, data=data)
        _, J = residual_and_jacobian(model, q, data)
        D = joint_variable_rows(model, q, names, data)[1] if names else np.zeros((0, model.nv))
    else:
        loads, J, D = known
    A = np.hstack([J.T, D.T])
    x: FloatArray = np.asarray(np.linalg.lstsq(A, -loads.Q, rcond=None)[0], dtype=float) if A.shape[1] else np.zeros(0)
    lam, tau = x[:J.shape[0]], x[J.shape[0]:]
    H = _lagrangian_hessian(model, q, names, lam, tau, data, elements)
    if H is not None:
        K = N.T @ H @ N
        return 0.5 * (K + K.T), N.T @ loads.Q
    f = N.shape[1]
    HN = np.zeros((model.nv, f))
    g0 = -(loads.Q + J.T @ lam + (D.T @ tau if names else 0.0)) if scheme == "forward" else None
    for j in range(f):
        gp = _lagrangian_gradient(model, model.integrate(q, h * N[:, j]), lam, tau, names, data, elements)
        if g0 is not None:
            HN[:, j] = (gp - g0) / h
        else:
            gm = _lagrangian_gradient(model, model.integrate(q, -h * N[:, j]), lam, tau, names, data, elements)
            HN[:, j] = (gp - gm) / (2.0 * h)
    K = N.T @ HN
    return 0.5 * (K + K.T), N.T @ loads.Q


def _lagrangian_hessian(model: Model, q: FloatArray, names: list[str], lam: FloatArray, tau: FloatArray,
                        data: Data, elements: Sequence[Any] | None = None) -> FloatArray | None:
    """-d(Q + Phi_q^T lam + D^T tau)/dq (nv, nv) from the traced model, None if the tracer does
    not cover it (or the given elements)."""
    from ..compiled_fns.functions import lagrangian_jacobian
    from ..compiled_fns.runtime import bound
    try:
        fn = bound(data, *lagrangian_jacobian(names, elements))
    except UnsupportedModelError:
        return None
    return -np.array(fn(q, lam, tau)[0])


def _verdict(eigs: FloatArray, tol: float) -> str:
    if eigs.size == 0:
        return "rigid"
    scale = max(1e-300, float(np.max(np.abs(eigs))))
    if np.min(eigs) < -tol * scale:
        return "unstable"
    if np.min(eigs) <= tol * scale:
        return "neutral"
    return "stable"


class _State:
    """What an equilibrium iteration needs at q: generalised force Q (nv,), potential V [J],
    Phi_q, the held inputs' rows D, and (compiled backend) the Lagrangian Hessian H."""

    __slots__ = ("q", "Q", "V", "J", "D", "H", "loads", "two_point")

    def __init__(self, q: FloatArray, Q: FloatArray, V: float, J: FloatArray, D: FloatArray,
                 H: FloatArray | None, loads: Any = None,
                 two_point: tuple[FloatArray, FloatArray] | None = None) -> None:
        self.q, self.Q, self.V, self.J, self.D, self.H, self.loads = q, Q, V, J, D, H, loads
        #: (tension [N], length [m]) of every two-point element (compiled evaluations)
        self.two_point = two_point


class _PythonTerms:
    def __init__(self, model: Model, names: list[str], data: Data, elements: Sequence[Any] | None) -> None:
        self.model, self.names, self.data, self.elements = model, names, data, elements

    def __call__(self, q: FloatArray) -> _State:
        m, data = self.model, self.data
        loads = evaluate_loads(m, q, elements=self.elements, wrenches=False, data=data)
        _, J = residual_and_jacobian(m, q, data)
        D = joint_variable_rows(m, q, self.names, data)[1] if self.names else np.zeros((0, m.nv))
        return _State(q, loads.Q, loads.potential, J, D, None, loads)


class _CompiledTerms:
    """One compiled call per configuration (:func:`linkage.compiled_fns.functions.equilibrium_terms`);
    a configuration where its multipliers' solve is refused is evaluated on the Python path."""

    def __init__(self, model: Model, names: list[str], data: Data, execution: str, costs: Any,
                 elements: Sequence[Any] | None) -> None:
        from ..compiled_fns.functions import equilibrium_terms, load_inputs
        from ..compiled_fns.runtime import bound
        self.fn = bound(data, *equilibrium_terms(names, elements), execution=execution, costs=costs)
        self.fn.args[1][:] = load_inputs(elements)[2]          # (the function serves every load value)
        self.python = _PythonTerms(model, names, data, elements)

    def __call__(self, q: FloatArray) -> _State:
        self.fn.args[0][:] = q
        self.fn.run()
        out = self.fn.out
        if not out[5][0] <= 1e-8:
            return self.python(q)
        return _State(q, out[0].copy(), float(out[1][0]), out[2].copy(), out[3].copy(), out[4].copy(),
                      two_point=(out[6].copy(), out[7].copy()))


#: elements whose state at rest is known from the two-point tensions and lengths alone
_STATE_FROM_TWO_POINT = (PointSpring, Ligament, PointDamper, PointForce, BodyTorque)


def _final_loads(model: Model, state: _State, elements: Sequence[Any] | None, data: Data, loads_plan: Any
                 ) -> tuple[float, tuple[ElementState, ...]]:
    """Potential [J] and element states at the solution ``state``: those of its own evaluation
    (the Python terms' loads; the compiled terms' potential and two-point tensions and lengths
    when every element is a two-point element or a constant load), else a new evaluation.
    ``loads_plan``: :func:`linkage.loads.build_loads_plan` of the elements."""
    if state.loads is not None:
        return state.loads.potential, tuple(state.loads.elements)
    elems = model.linkage.elements if elements is None else elements
    if state.two_point is None or not all(isinstance(e, _STATE_FROM_TWO_POINT) for e in elems):
        final = evaluate_loads(model, state.q, elements=elements, wrenches=False, data=data)
        return final.potential, tuple(final.elements)
    tensions, lengths = state.two_point[0].tolist(), state.two_point[1].tolist()
    two_point = loads_plan[4]
    by_position: dict[int, ElementState] = {}
    for i, (k_e, e, kind, law) in enumerate(two_point.elements):
        T, L = tensions[i], lengths[i]
        E = 0.0 if law is None else float(law.energy(L))          # a damper at rest: no force, no energy
        by_position[k_e] = ElementState(e.name, kind, T, L, kind == "ligament" and T == 0.0, E)
    states = []
    for k_e, e in enumerate(elems):
        if k_e in by_position:
            states.append(by_position[k_e])
        elif isinstance(e, PointForce):
            states.append(ElementState(e.name, "force", float(e.magnitude_N)))
        else:
            states.append(ElementState(e.name, "torque", float(e.magnitude_Nm)))
    return state.V, tuple(states)


def _compiled_terms(model: Model, names: list[str], data: Data, execution: str, costs: Any,
                    elements: Sequence[Any] | None) -> _CompiledTerms:
    """The :class:`_CompiledTerms` of the linkage's own elements, kept in the Data (a loop of
    equilibria makes it once); with ``elements``, a new one (its loads are its inputs)."""
    if elements is not None:
        return _CompiledTerms(model, names, data, execution, costs, elements)
    key = ("equilibrium terms", tuple(names), execution)
    hit: _CompiledTerms | None = data.buffers.get(key)
    if hit is None:
        hit = data.buffers[key] = _CompiledTerms(model, names, data, execution, costs, elements)
    return hit


def _closer(model: Model, names: list[str], targets: FloatArray, opts: ClosureOptions, data: Data,
            execution: str | None, costs: Any) -> Any:
    """q -> (closed q, converged) with the inputs held (the Newton of :func:`close_loops`, without
    building its result)."""
    from .position import _compiled_closure, _newton_compiled, _newton_full
    if execution is None:
        def close_python(q: FloatArray) -> tuple[FloatArray, bool]:
            q1, status, *_ = _newton_full(model, q, names, targets, opts, data)
            return q1, status is SolverStatus.CONVERGED
        return close_python
    step = _compiled_closure(data, names, targets, execution, costs)

    def close_compiled(q: FloatArray) -> tuple[FloatArray, bool]:
        # three steps in one call first (measured: on the flexible knee of benchmarks/equilibrium.py
        # and the IMP knee every trial step closes so, in 6 calls against 15 step by step)
        q1, status, *_ = _newton_compiled(model, q, names, targets, opts, data, step)
        return q1, status is SolverStatus.CONVERGED
    return close_compiled


def _basis(model: Model, J: FloatArray, D: FloatArray, col_s: FloatArray | None = None) -> FloatArray:
    """Admissible motions (nv, f) of the rows [Phi_q; D], orthonormal in unit-free coordinates
    (``col_s``: the model's column scale, when the caller has it)."""
    if col_s is None:
        col_s = column_scale(model)
    As = (np.concatenate([J, D]) if D.shape[0] else J) * col_s
    if As.shape[0]:
        sv, Vt = _svd_vt(As)
        values = sv.tolist()            # (a handful: cheaper in Python than a numpy reduction)
        cut = 1e-9 * max(1.0, values[0]) if values else 0.0
        rank = sum(1 for s in values if s > cut)
        Ns = Vt[rank:].T
    else:
        Ns = np.eye(model.nv)
    return Ns * col_s[:, None]


_DEFAULT_OPTIONS = EquilibriumOptions()


def equilibrium(model: Model, q0: FloatArray | None = None, inputs: Mapping[str, Any] | None = None,
                options: EquilibriumOptions | None = None, *, data: Data | None = None,
                elements: Sequence[Any] | None = None, backend: str = "auto") -> EquilibriumResult:
    """Equilibrium position of the spring-restrained linkage (springs, ligaments, gravity and
    applied loads; dampers ignored), the ``inputs`` joints held at the given values [rad | m].

    Newton on the free coordinates with the reduced stiffness (exact second derivatives of the
    Lagrangian, :func:`reduced_stiffness`), each step projected back onto the closure manifold; a
    trust region (radius halved on rejection, and on a trial step that takes a contact off its
    surface's domain) and acceptance by decrease of the total potential energy when every load is
    conservative, else of the reduced force. Raises nothing on non-convergence: the status says
    so (MAX_ITER, DIVERGED), with the residual.

    ``elements``: the force elements to balance (default: the linkage's), as for
    :func:`linkage.static_forces`; e.g. ``(*model.linkage.elements, extra_load)`` applies one more
    load without rebuilding the model. Their points must be points of the model.

    ``backend`` ("auto", "python", "compiled", "compiled-c"; see
    :mod:`linkage.compiled_fns.backend`): with the compiled functions, the generalised force, the
    potential, the Jacobians and the Hessian of each iteration come from one compiled call, and
    the closures of the trial steps are compiled too.
    """
    from ..compiled_fns.runtime import BuildCosts
    opts = options or _DEFAULT_OPTIONS
    data = workspace(model, data)
    names, targets = normalise_inputs(model, inputs)
    held = dict(inputs or {})
    from ..compiled_fns.support import elements_key, elements_reason
    extra = elements_reason(elements) if elements is not None else None
    key_of_elements = None
    # (also refuses unknown points and repeated names, by name)
    loads_plan = model.plans.loads if elements is None else build_loads_plan(model, elements)
    if elements is not None and extra is None:
        from ..compiled_fns.functions import load_inputs
        try:
            key_of_elements = elements_key(load_inputs(elements)[0])    # (as the function is keyed)
        except UnsupportedModelError as exc:
            extra = str(exc)
    signature = ("equilibrium", tuple(names), key_of_elements)
    be = resolve_backend_in(data, backend, unsupported_option=None if extra is None else f"elements: {extra}",
                            signature=signature)
    costs = BuildCosts()
    t_start = time.perf_counter()
    closure_backend = "python" if be.execution is None else ("compiled-c" if be.execution == "c" else "compiled")
    close = _closer(model, names, targets, opts.closure, data, be.execution, costs)
    q_start = model.check_configuration(model.design_q if q0 is None else q0, "q0")
    q_closed, closed = close(np.array(q_start))
    if not closed:
        # the public closure, for its diagnosis of the loop that would not close
        start = close_loops(model, q0, held, opts.closure, data=data, backend=closure_backend)
        return EquilibriumResult(start.q, start.status, 0, np.inf, np.zeros((0, 0)), np.zeros((model.nv, 0)),
                                 np.zeros(0), "unknown", np.nan, (), f"initial closure failed: {start.message}", model,
                                 be.name, costs.total_s, time.perf_counter() - t_start - costs.total_s, be.message)
    terms: _PythonTerms | _CompiledTerms = (_compiled_terms(model, names, data, be.execution, costs, elements)
                                            if be.execution is not None else _PythonTerms(model, names, data, elements))
    q = q_closed
    col_s = column_scale(model)
    radius = opts.trust_radius
    it = 0
    status = SolverStatus.MAX_ITER
    msg = ""
    conservative = loads_are_conservative(model, elements)       # the kinds of element decide
    state = terms(q)
    force_scale = max(1.0, float(np.abs(state.Q).max()))
    # exact (traced) stiffness at every iteration where the tracer covers the elements
    exact = (unsupported_reason(model) is None) if elements is None else extra is None
    K_prev: FloatArray | None = None      # finite differences only: stiffness kept from the last iteration
    N_prev: FloatArray | None = None
    g_prev = np.inf
    while True:
        N = _basis(model, state.J, state.D, col_s)
        if N.shape[1] == 0:
            status, msg = SolverStatus.CONVERGED, "no free coordinate: the linkage is held rigid"
            K, g = np.zeros((0, 0)), np.zeros(0)
            break
        g = N.T @ state.Q
        gnorm = float(np.abs(g).max())
        if state.H is not None:
            K = N.T @ state.H @ N
            K = 0.5 * (K + K.T)
        elif not exact and K_prev is not None and N_prev is not None and gnorm < 0.1 * g_prev:
            # the last full Newton step cut the force tenfold: keep its stiffness, carried to the
            # new basis (both bases orthonormal in unit-free coordinates), instead of a new FD Hessian
            T = (N / col_s[:, None]).T @ (N_prev / col_s[:, None])
            K = T @ K_prev @ T.T
        else:
            loads = state.loads if state.loads is not None else evaluate_loads(model, q, elements=elements,
                                                                               wrenches=False, data=data)
            K, g = reduced_stiffness(model, q, names, N, opts.fd_step, scheme="forward",
                                     known=(loads, state.J, state.D), data=data, elements=elements)
            gnorm = float(np.abs(g).max())
        if gnorm <= opts.force_tol * force_scale:
            status, msg = SolverStatus.CONVERGED, "converged"
            break
        if it >= opts.max_iter:
            status, msg = SolverStatus.MAX_ITER, f"no equilibrium within {it} iterations; reduced force {gnorm:.3e}"
            break
        it += 1
        w, U = _eigh(K)
        # Newton on a positive-definite modification of K (eigenvalues mirrored / floored)
        w_abs = np.abs(w)
        wmod = np.maximum(w_abs, 1e-8 * max(1.0, float(w_abs.max())))
        y = U @ ((U.T @ g) / wmod)
        accepted = False
        for _ in range(30):
            unit_free = N @ y / col_s
            step_len = math.sqrt(float(unit_free @ unit_free))
            y_try = y * min(1.0, radius / step_len) if step_len > 0 else y
            try:
                q_trial, closed = close(model.integrate(q, N @ y_try))
                st = terms(q_trial) if closed else None
            except SurfaceDomainError:
                st = None               # the step carried a contact off its surface: a shorter one
            if st is not None:
                if conservative:
                    better = st.V <= state.V + 1e-12 * max(1.0, abs(state.V))
                else:
                    Nt = _basis(model, st.J, st.D, col_s)
                    better = float(np.abs(Nt.T @ st.Q).max()) < gnorm
                if better:
                    q, state = q_trial, st
                    accepted = True
                    full_step = step_len <= radius
                    K_prev, N_prev, g_prev = (K, N, gnorm) if full_step else (None, None, np.inf)
                    if full_step:
                        radius = min(2.0 * radius, 10.0 * opts.trust_radius)
                    break
            radius *= 0.5
            if radius < 1e-14:
                break
        if not accepted:
            status = SolverStatus.DIVERGED
            msg = f"no step reduces the {'potential' if conservative else 'reduced force'} (residual {gnorm:.3e})"
            break
    eigs: FloatArray = _eigh(K, vectors=False)[0] if K.size else np.zeros(0)
    residual = float(np.abs(g).max()) if g.size else 0.0
    potential, element_states = _final_loads(model, state, elements, data, loads_plan)
    wall = time.perf_counter() - t_start - costs.total_s
    if be.execution == "vm":
        add_vm_time(model, signature, wall)
    return EquilibriumResult(q, status, it, residual, K, N, eigs, _verdict(eigs, opts.stability_tol),
                             potential, element_states, msg, model, be.name, costs.total_s, wall,
                             be.message)


__all__ = ["EquilibriumOptions", "EquilibriumResult", "equilibrium", "reduced_stiffness"]
