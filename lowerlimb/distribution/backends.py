"""Solver backends of the muscle-force distribution, on one scaled internal form.

* :func:`solve_conic` - Clarabel (interior point for conic programs): the cubic criterion through
  one power cone per muscle (``t_i >= x_i^3`` as ``(t_i, 1, x_i) in K_pow(1/3)``), quadratic
  criteria through its quadratic objective, linear ones directly, and every shear cone of eq 36
  as an exact second-order cone. A primal infeasibility certificate proves a frame infeasible.
  The interior point's solution is then polished by Newton on its active set
  (:func:`polish_on_active_set`): its forces are otherwise good to 1e-5 .. 1e-4 only.
* :func:`solve_sqp` - sequential quadratic programming for the cubic criterion (one QP for the
  quadratic criteria), the QP subproblems through :func:`qpsolvers.solve_problem`; shear cones
  as inscribed pyramids.
* :func:`solve_lp` - HiGHS (``scipy.optimize.linprog(method="highs")``) for the linear criteria.
* :func:`min_slack` and :func:`diagnose` - HiGHS LPs (and one Clarabel SOCP) that explain an
  infeasible frame: which rows cannot be met, what blocks (equations, stress bounds, other
  inequalities or the shear cone), and the smallest shear-to-normal ratios that the frame
  could reach.

Unknowns are normalised stresses ``x = f / (A * 1e6 Pa)`` (plus reserve actuators and the
min-max variable when asked for), every row is divided by its largest coefficient.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Final

import numpy as np
import qpsolvers
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.optimize import linprog

from linkage.exceptions import ConvergenceError, ModelError
from linkage.results import SolverStatus

from .problem import MAX_MUSCLE_STRESS_PA, DistributionOptions, DistributionProblem, ShearCone

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

__all__ = ["ScaledProblem", "scale_problem", "solve_conic", "solve_sqp", "solve_lp",
           "min_slack", "diagnose", "BackendResult", "MinSlack", "Polish", "polish_on_active_set"]

FloatArray = NDArray[np.float64]
_EMPTY = np.zeros(0)
#: OSQP iteration cap per subproblem (a thin or empty feasible sliver makes ADMM crawl).
_OSQP_MAX_ITER: Final = 4000
#: qpsolvers / backend statuses accepted as an exact QP solution.
_QP_OK: Final = ("found", "solved", "optimal", "1")
#: Floor of the SQP model curvature 6 x of the cubic, so that the QP stays strictly convex [-].
_SQP_CURVATURE_FLOOR: Final = 1e-6
#: Contact force unit of the scaled cone rows [N].
_CONE_FORCE_SCALE_N: Final = 1000.0


@dataclass(slots=True)
class ScaledCone:
    """One shear cone in the scaled variables: |T z + t0| <= mu (n z + n0)."""

    label: str
    normal_row: FloatArray
    normal_offset: float
    tangent_rows: FloatArray
    tangent_offsets: FloatArray
    mu: float
    tangent_labels: tuple[str, ...]


@dataclass(slots=True)
class ScaledProblem:
    """min sum cubic z^3 + 0.5 quadratic z^2 + linear z  s.t. eq_matrix z = eq_rhs,
    ineq_matrix z <= ineq_rhs, lower <= z <= upper, and the shear cones.

    z = [x (n) normalised stresses f/(A sigma_ref), reserves r+ (m), r- (m), s (0|1)].
    """

    n: int
    force_per_unit_N: FloatArray        # f = force_per_unit_N * x
    eq_matrix: FloatArray
    eq_rhs: FloatArray
    eq_scale: FloatArray                # row k scaled = original / eq_scale[k]
    ineq_matrix: FloatArray
    ineq_rhs: FloatArray
    ineq_scale: FloatArray
    lower: FloatArray
    upper: FloatArray
    cubic: FloatArray
    quadratic: FloatArray
    linear: FloatArray
    var_labels: list[str]
    ineq_labels: list[str]
    cones: list[ScaledCone] = field(default_factory=list)
    n_reserve: int = 0
    reserve_scale: float = 1.0

    @property
    def nz(self) -> int:
        return int(self.lower.size)

    def value(self, z: FloatArray) -> float:
        return float(np.sum(self.cubic * np.abs(z) ** 3) + 0.5 * np.sum(self.quadratic * z * z)
                     + self.linear @ z)

    def gradient(self, z: FloatArray) -> FloatArray:
        return np.asarray(3.0 * self.cubic * z * np.abs(z) + self.quadratic * z + self.linear)

    def forces(self, z: FloatArray) -> FloatArray:
        return np.asarray(self.force_per_unit_N * z[: self.n])

    def reserve(self, z: FloatArray) -> FloatArray:
        m = self.n_reserve
        if m == 0:
            return np.zeros(0)
        return self.reserve_scale * (z[self.n: self.n + m] - z[self.n + m: self.n + 2 * m])

    def append_variables(self, eq_cols: FloatArray, ineq_cols: FloatArray, lower: FloatArray,
                         upper: FloatArray, linear: FloatArray, labels: list[str]) -> None:
        k = lower.size
        self.eq_matrix = np.hstack([self.eq_matrix, eq_cols])
        self.ineq_matrix = np.hstack([self.ineq_matrix, ineq_cols])
        self.lower = np.concatenate([self.lower, lower])
        self.upper = np.concatenate([self.upper, upper])
        self.cubic = np.concatenate([self.cubic, np.zeros(k)])
        self.quadratic = np.concatenate([self.quadratic, np.zeros(k)])
        self.linear = np.concatenate([self.linear, linear])
        self.var_labels = self.var_labels + labels
        for c in self.cones:
            c.normal_row = np.concatenate([c.normal_row, np.zeros(k)])
            c.tangent_rows = np.hstack([c.tangent_rows, np.zeros((c.tangent_rows.shape[0], k))])

    def append_rows(self, rows: FloatArray, rhs: FloatArray, labels: list[str]) -> None:
        """Append already scaled inequality rows (unit scale)."""
        self.ineq_matrix = np.vstack([self.ineq_matrix, rows])
        self.ineq_rhs = np.concatenate([self.ineq_rhs, rhs])
        self.ineq_scale = np.concatenate([self.ineq_scale, np.ones(rows.shape[0])])
        self.ineq_labels = self.ineq_labels + labels

    def pyramid_rows(self, n_facets: int, *, inscribed: bool) -> tuple[FloatArray, FloatArray,
                                                                       list[str]]:
        """Every cone as a pyramid: rows, right-hand sides, labels ``"<cone>[k]"``."""
        rows, rhs, labels = [], [], []
        for c in self.cones:
            if c.tangent_rows.shape[0] == 1:
                dirs = [np.array([1.0]), np.array([-1.0])]
                mu_eff = c.mu
            else:
                ang = 2.0 * np.pi * np.arange(n_facets) / n_facets
                dirs = [np.array([math.cos(a), math.sin(a)]) for a in ang]
                mu_eff = c.mu * math.cos(math.pi / n_facets) if inscribed else c.mu
            for k, d in enumerate(dirs):
                rows.append(d @ c.tangent_rows - mu_eff * c.normal_row)
                rhs.append(mu_eff * c.normal_offset - float(d @ c.tangent_offsets))
                labels.append(f"{c.label}[{k}]")
        if not rows:
            return np.zeros((0, self.nz)), np.zeros(0), []
        return np.array(rows), np.array(rhs), labels


def _row_norms(M: FloatArray) -> FloatArray:
    s = np.max(np.abs(M), axis=1) if M.size else np.zeros(M.shape[0])
    return np.asarray(np.where(s > 0.0, s, 1.0))


def scale_problem(p: DistributionProblem, upper_N: FloatArray, opts: DistributionOptions,
                  cones: tuple[ShearCone, ...]) -> ScaledProblem:
    """The scaled internal form of ``p`` with upper bounds ``upper_N`` and the given cones
    (already carrying any explicit shear-ratio relaxation)."""
    n = p.n_muscles
    D = p.pcsa_m2 * MAX_MUSCLE_STRESS_PA
    A = p.A_eq * D
    es = _row_norms(A)
    G = p.G * D
    gs = _row_norms(G)
    zero = np.zeros(n)
    sc = ScaledProblem(n=n, force_per_unit_N=D, eq_matrix=A / es[:, None], eq_rhs=p.b_eq / es,
                       eq_scale=es, ineq_matrix=G / gs[:, None], ineq_rhs=p.h / gs,
                       ineq_scale=gs, lower=p.lower_N / D, upper=upper_N / D, cubic=zero.copy(),
                       quadratic=zero.copy(), linear=zero.copy(), var_labels=list(p.muscle_names),
                       ineq_labels=list(p.ineq_labels))
    for c in cones:
        CD = c.C_N * D / _CONE_FORCE_SCALE_N
        sc.cones.append(ScaledCone(
            label=c.label, normal_row=c.normal @ CD,
            normal_offset=float(c.normal @ c.c0_N) / _CONE_FORCE_SCALE_N,
            tangent_rows=c.tangents @ CD, tangent_offsets=c.tangents @ c.c0_N / _CONE_FORCE_SCALE_N,
            mu=c.friction_coefficient, tangent_labels=tuple(c.tangent_labels)))
    m = p.n_eq if opts.reserve_actuators else 0
    if m:
        I = np.diag(opts.reserve_scale / es)
        sc.append_variables(np.hstack([I, -I]), np.zeros((p.n_ineq, 2 * m)), np.zeros(2 * m),
                            np.full(2 * m, opts.reserve_max / opts.reserve_scale),
                            np.full(2 * m, opts.reserve_weight),
                            [f"reserve+:{s}" for s in p.eq_labels]
                            + [f"reserve-:{s}" for s in p.eq_labels])
        sc.n_reserve = m
        sc.reserve_scale = opts.reserve_scale
    return sc


def set_criterion(sc: ScaledProblem, p: DistributionProblem, criterion: str) -> None:
    """Fill the cost coefficients of the muscle variables for ``criterion`` (in place)."""
    n = sc.n
    D = sc.force_per_unit_N
    cubic, quadratic = np.zeros(sc.nz), np.zeros(sc.nz)
    linear = sc.linear.copy()
    linear[:n] = 0.0
    if criterion == "cubic_stress":
        cubic[:n] = 1.0                              # sum x^3 = sum (f/A)^3 / sigma_ref^3
    elif criterion in ("sum_force", "minmax_two_stage"):
        linear[:n] = D / D.max()
    elif criterion == "sum_stress":
        linear[:n] = 1.0
    elif criterion == "sum_force_squared":
        quadratic[:n] = 2.0 * (D / D.max()) ** 2
    elif criterion == "sum_stress_squared":
        quadratic[:n] = 2.0
    elif criterion == "sum_relative_force_squared":
        if p.fmax_N is None:
            raise ModelError("criterion 'sum_relative_force_squared' needs problem.fmax_N [N]")
        w = (D / p.fmax_N) ** 2
        quadratic[:n] = 2.0 * w / w.max()
    elif criterion != "minmax_stress":  # pragma: no cover - checked by the caller
        raise AssertionError(criterion)
    sc.cubic, sc.quadratic, sc.linear = cubic, quadratic, linear


def add_minmax_variable(sc: ScaledProblem) -> None:
    """Append s >= 0 with rows x_i - s <= 0 and cost s (An 1984)."""
    n = sc.n
    sc.append_variables(np.zeros((sc.eq_matrix.shape[0], 1)), np.zeros((sc.ineq_matrix.shape[0], 1)),
                        np.zeros(1), np.full(1, np.inf), np.ones(1), ["max_stress"])
    rows = np.zeros((n, sc.nz))
    rows[:, :n] = np.eye(n)
    rows[:, -1] = -1.0
    sc.append_rows(rows, np.zeros(n), [f"max_stress:{s}" for s in sc.var_labels[:n]])


@dataclass(slots=True)
class BackendResult:
    """What a backend returns: point (or None), status, counts, message, dual residual."""

    z: FloatArray | None
    status: SolverStatus
    iterations: int
    qp_solves: int
    message: str
    dual_residual: float = math.nan


# --------------------------------------------------------------------------------------------
# Clarabel
# --------------------------------------------------------------------------------------------
def _clarabel_settings(opts: DistributionOptions) -> object:
    import clarabel
    s = clarabel.DefaultSettings()
    s.verbose = False
    tol = max(0.1 * opts.kkt_tol, 1e-11)     # the interior point's gap is on sum x^3, not x
    s.tol_feas = tol
    s.tol_gap_rel = tol
    # the cubic sum can be small (low stresses): judge the gap relatively, not absolutely
    s.tol_gap_abs = 1e-14
    s.max_iter = opts.ipm_max_iter
    return s


_CLARABEL_STATUS: Final = {
    "Solved": SolverStatus.CONVERGED,
    "PrimalInfeasible": SolverStatus.INFEASIBLE,
    "AlmostPrimalInfeasible": SolverStatus.INFEASIBLE,
    "MaxIterations": SolverStatus.MAX_ITER,
    "MaxTime": SolverStatus.MAX_ITER,
    "InsufficientProgress": SolverStatus.MAX_ITER,
    # solved to Clarabel's reduced tolerances: accepted only if the driver's own residual check
    # passes, and said so in the message
    "AlmostSolved": SolverStatus.CONVERGED,
}


def _conic_rows(sc: ScaledProblem, n_extra: int
                ) -> tuple[list[FloatArray], list[FloatArray], list[object]]:
    """Clarabel rows A, b and cones for the constraints of ``sc`` (variables z then
    ``n_extra`` further columns)."""
    import clarabel
    nz, nv = sc.nz, sc.nz + n_extra
    A_rows: list[FloatArray] = []
    b_rows: list[FloatArray] = []
    cones: list[object] = []

    def pad(M: FloatArray) -> FloatArray:
        return np.hstack([M, np.zeros((M.shape[0], n_extra))])

    if sc.eq_matrix.shape[0]:
        A_rows.append(pad(sc.eq_matrix))
        b_rows.append(sc.eq_rhs)
        cones.append(clarabel.ZeroConeT(sc.eq_matrix.shape[0]))
    I = np.eye(nz, nv)
    fin_hi = np.isfinite(sc.upper)
    fin_lo = np.isfinite(sc.lower)
    lin = [pad(sc.ineq_matrix) if sc.ineq_matrix.shape[0] else np.zeros((0, nv)),
           I[fin_hi], -I[fin_lo]]
    lin_rhs = [sc.ineq_rhs, sc.upper[fin_hi], -sc.lower[fin_lo]]
    n_lin = sum(r.shape[0] for r in lin)
    if n_lin:
        A_rows += lin
        b_rows += lin_rhs
        cones.append(clarabel.NonnegativeConeT(n_lin))
    for c in sc.cones:
        k = c.tangent_rows.shape[0]
        M = np.vstack([c.mu * c.normal_row, c.tangent_rows])
        m0 = np.concatenate([[c.mu * c.normal_offset], c.tangent_offsets])
        A_rows.append(-pad(M))
        b_rows.append(m0)
        cones.append(clarabel.SecondOrderConeT(k + 1))
    return A_rows, b_rows, cones


def solve_conic(sc: ScaledProblem, opts: DistributionOptions) -> BackendResult:
    """Solve ``sc`` with Clarabel (exact power and second-order cones)."""
    import clarabel
    nz = sc.nz
    cubic_idx = np.flatnonzero(sc.cubic > 0.0)
    n_t = int(cubic_idx.size)
    nv = nz + n_t
    A_rows, b_rows, cones = _conic_rows(sc, n_t)
    for j, i in enumerate(cubic_idx):            # (t_j, 1, z_i) in K_pow(1/3): t_j >= |z_i|^3
        r = np.zeros((3, nv))
        r[0, nz + j] = -1.0
        r[2, i] = -1.0
        A_rows.append(r)
        b_rows.append(np.array([0.0, 1.0, 0.0]))
        cones.append(clarabel.PowerConeT(1.0 / 3.0))
    q = np.concatenate([sc.linear, sc.cubic[cubic_idx]])
    P = sp.diags(np.concatenate([sc.quadratic, np.zeros(n_t)]), format="csc")   # diagonal = triu
    A = sp.csc_matrix(np.vstack(A_rows))
    b = np.concatenate(b_rows)
    try:
        sol = clarabel.DefaultSolver(P, q, A, b, cones, _clarabel_settings(opts)).solve()
    except Exception as e:  # noqa: BLE001 - third-party failures are wrapped here
        raise ConvergenceError(f"Clarabel raised: {e}") from e
    name = str(sol.status)
    status = _CLARABEL_STATUS.get(name, SolverStatus.DIVERGED)
    if name == "AlmostSolved":
        name = "AlmostSolved (reduced accuracy)"
    z = np.asarray(sol.x, dtype=np.float64)[:nz] if status is SolverStatus.CONVERGED else None
    message, dual = f"Clarabel: {name}", float(sol.r_dual)
    if z is not None and (np.any(sc.cubic > 0.0) or np.any(sc.quadratic > 0.0)):
        polish = polish_on_active_set(sc, z)
        if polish.z is not None:
            z, dual = polish.z, polish.residual_after
            message += (f"; polished on its active set by Newton ({polish.iterations} iterations, KKT "
                        f"residual {polish.residual_before:.1e} -> {polish.residual_after:.1e})")
        else:
            message += f"; not polished: {polish.reason}"
    return BackendResult(z, status, int(sol.iterations), 0, message, dual)


# --------------------------------------------------------------------------------------------
# Newton polish of an interior-point solution on its active set
# --------------------------------------------------------------------------------------------
#: distance [scaled units] within which Clarabel's point is taken to lie on a bound, row or cone
_ACTIVE_TOL: Final = 1e-6
#: Newton iterations of the polish
_POLISH_MAX_ITER: Final = 20


@dataclass(slots=True)
class Polish:
    """Outcome of :func:`polish_on_active_set`: the polished point (None: not taken), the KKT
    residual before and after [scaled units], the Newton iterations and why it was not taken."""

    z: FloatArray | None
    residual_before: float
    residual_after: float
    iterations: int
    reason: str = ""


def polish_on_active_set(sc: ScaledProblem, z0: FloatArray) -> Polish:
    """Newton's method on the KKT conditions of ``sc`` with the constraints that are active at
    ``z0`` (an interior-point solution) held as equalities: the bounds within
    :data:`_ACTIVE_TOL` fixed at their values, the active inequality rows and shear cones
    (``|T z + t0| - mu (n z + n0) = 0``, smooth away from its apex) kept, every other
    constraint dropped.

    An interior point stops where the gap of the objective is within its tolerance; where the
    objective is flat (the cubic criterion at its optimum) that fixes the forces only to about
    the square root of the gap (1e-11 -> 3e-5 relative, measured). Newton on the active set
    converges quadratically from there. The polished point is taken only if it keeps every
    dropped constraint, every free variable inside its bounds, the multipliers of the kept
    inequalities and the bound forces of the fixed variables of the right sign, and an
    objective no worse than ``z0``'s; else ``z`` is None with the reason."""
    nz = sc.nz
    lo, hi = sc.lower, sc.upper
    cubic, quad = sc.cubic, sc.quadratic
    at_lo = np.isfinite(lo) & (z0 - lo <= _ACTIVE_TOL)
    at_hi = np.isfinite(hi) & (hi - z0 <= _ACTIVE_TOL) & ~at_lo
    free = ~(at_lo | at_hi)
    z = z0.copy()
    z[at_lo] = lo[at_lo]
    z[at_hi] = hi[at_hi]
    G, h = sc.ineq_matrix, sc.ineq_rhs
    rows_G = np.flatnonzero(h - G @ z0 <= _ACTIVE_TOL) if G.shape[0] else np.zeros(0, dtype=np.int64)
    kept_cones, dropped_cones = [], []
    for c in sc.cones:
        normal = float(c.normal_row @ z0 + c.normal_offset)
        tangent = float(np.linalg.norm(c.tangent_rows @ z0 + c.tangent_offsets))
        if c.mu * normal - tangent <= _ACTIVE_TOL * max(1.0, abs(normal)):
            if tangent < 1e-9:
                return Polish(None, math.nan, math.nan, 0, f"shear cone {c.label!r} active at its apex")
            kept_cones.append(c)
        else:
            dropped_cones.append(c)
    E, e = sc.eq_matrix, sc.eq_rhs
    n_lin = E.shape[0] + rows_G.size
    n_con = n_lin + len(kept_cones)
    F = np.flatnonzero(free)
    nf = F.size

    def constraints(zz: FloatArray) -> tuple[FloatArray, FloatArray]:
        """c(z) (n_con,) and its Jacobian (n_con, nz)."""
        values = [E @ zz - e, G[rows_G] @ zz - h[rows_G]]
        jac = [E, G[rows_G]]
        for cone in kept_cones:
            u = cone.tangent_rows @ zz + cone.tangent_offsets
            nu = float(np.linalg.norm(u))
            values.append(np.array([nu - cone.mu * (cone.normal_row @ zz + cone.normal_offset)]))
            jac.append(((u @ cone.tangent_rows) / nu - cone.mu * cone.normal_row)[None, :])
        return np.concatenate(values), np.vstack(jac)

    def cone_hessian(zz: FloatArray, y_cones: FloatArray) -> FloatArray:
        H = np.zeros((nz, nz))
        for cone, y in zip(kept_cones, y_cones):
            T = cone.tangent_rows
            u = T @ zz + cone.tangent_offsets
            nu = float(np.linalg.norm(u))
            H += y * (T.T @ ((np.eye(u.size) - np.outer(u, u) / nu ** 2) / nu) @ T)
        return H

    def kkt(zz: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        cval, A = constraints(zz)
        grad = sc.gradient(zz)
        return grad + A.T @ y, cval, A

    cval, A = constraints(z)
    grad = sc.gradient(z)
    if nf == 0:
        return Polish(None, math.nan, math.nan, 0, "every variable on a bound")
    y: FloatArray = (np.asarray(np.linalg.lstsq(A[:, F].T, -grad[F], rcond=None)[0], dtype=np.float64)
                     if n_con else np.zeros(0))
    stat, cval, A = kkt(z, y)

    def size(stat_: FloatArray, cval_: FloatArray) -> float:
        return float(max(np.max(np.abs(stat_[F])), np.max(np.abs(cval_), initial=0.0)))
    before = size(stat, cval)
    it = 0
    for it in range(1, _POLISH_MAX_ITER + 1):
        H: FloatArray = np.diag(6.0 * cubic * np.abs(z) + quad)
        if kept_cones:
            H = H + cone_hessian(z, y[n_lin:])
        K = np.block([[H[np.ix_(F, F)], A[:, F].T], [A[:, F], np.zeros((n_con, n_con))]])
        rhs = -np.concatenate([stat[F], cval])
        try:
            step = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:
            # dependent active constraints (more active rows than free variables, or a row
            # repeated): their multipliers are not unique, the least-squares step still is
            step = np.linalg.lstsq(K, rhs, rcond=None)[0]
        if not np.all(np.isfinite(step)):
            return Polish(None, before, math.nan, it, "non-finite Newton step")
        z = z.copy()
        z[F] += step[:nf]
        y = np.asarray(y + step[nf:], dtype=np.float64)
        stat, cval, A = kkt(z, y)
        if size(stat, cval) <= 1e-13 * max(1.0, float(np.max(np.abs(grad)))):
            break
    after = size(stat, cval)
    scale_z = max(1.0, float(np.max(np.abs(z0))))
    tol = 1e-9 * scale_z
    if not after < before:
        return Polish(None, before, after, it, "Newton did not lower the KKT residual")
    if np.any(z[F] < lo[F] - tol) or np.any(z[F] > hi[F] + tol):
        return Polish(None, before, after, it, "a free variable crossed its bound")
    dropped_rows = np.setdiff1d(np.arange(G.shape[0]), rows_G)
    if dropped_rows.size and np.any(G[dropped_rows] @ z - h[dropped_rows] > tol):
        return Polish(None, before, after, it, "an inactive inequality became violated")
    for cone in dropped_cones:
        normal = float(cone.normal_row @ z + cone.normal_offset)
        if np.linalg.norm(cone.tangent_rows @ z + cone.tangent_offsets) - cone.mu * normal > tol * max(1.0, abs(normal)):
            return Polish(None, before, after, it, f"the inactive shear cone {cone.label!r} became violated")
    y_scale = max(1.0, float(np.max(np.abs(y), initial=0.0)))
    if np.any(y[E.shape[0]:] < -1e-9 * y_scale):
        return Polish(None, before, after, it, "an active inequality or cone pulls (negative multiplier)")
    bound_force = stat                   # at a fixed variable: grad + A^T y = the bound's multiplier
    if np.any(bound_force[at_lo] < -1e-9 * y_scale) or np.any(bound_force[at_hi] > 1e-9 * y_scale):
        return Polish(None, before, after, it, "a bound would be left (its multiplier has the wrong sign)")
    if sc.value(z) > sc.value(z0) + 1e-12 * max(1.0, abs(sc.value(z0))):
        return Polish(None, before, after, it, "the objective rose")
    return Polish(z, before, after, it)


# --------------------------------------------------------------------------------------------
# SQP through qpsolvers
# --------------------------------------------------------------------------------------------
def _qp(sc: ScaledProblem, H: FloatArray, q: FloatArray, solver: str, opts: DistributionOptions,
        z_init: FloatArray | None) -> tuple[FloatArray | None, str, float]:
    """min 0.5 z'diag(H)z + q'z on the linear constraints of ``sc``; (z or None, status, dual)."""
    dense = solver in qpsolvers.dense_solvers and solver not in qpsolvers.sparse_solvers
    has_g = sc.ineq_matrix.shape[0] > 0
    has_a = sc.eq_matrix.shape[0] > 0
    if dense:
        P: NDArray[np.float64] | sp.csc_matrix = np.diag(H)
        A: NDArray[np.float64] | sp.csc_matrix = sc.eq_matrix
        G: NDArray[np.float64] | sp.csc_matrix | None = sc.ineq_matrix if has_g else None
    else:
        P = sp.diags(H, format="csc")
        A = sp.csc_matrix(sc.eq_matrix)
        G = sp.csc_matrix(sc.ineq_matrix) if has_g else None
    prob = qpsolvers.Problem(P, q, G, sc.ineq_rhs if has_g else None, A if has_a else None,
                             sc.eq_rhs if has_a else None, sc.lower, np.minimum(sc.upper, 1e20))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # OSQP warns on non-optimal status; we report it
        try:
            if solver == "osqp":
                sol = qpsolvers.solve_problem(prob, solver=solver, initvals=z_init,
                                              eps_abs=opts.qp_eps, eps_rel=opts.qp_eps,
                                              polishing=True, max_iter=_OSQP_MAX_ITER)
            elif solver == "proxqp":
                sol = qpsolvers.solve_problem(prob, solver=solver, initvals=z_init,
                                              eps_abs=opts.qp_eps, eps_rel=0.0)
            else:
                sol = qpsolvers.solve_problem(prob, solver=solver, initvals=z_init)
        except Exception as e:  # noqa: BLE001 - third-party failures are wrapped below
            raise ConvergenceError(f"QP backend {solver!r} raised: {e}") from e
    status = "found" if sol.found else "not_found"
    info = sol.extras.get("info") if isinstance(sol.extras, dict) else None
    if info is not None and hasattr(info, "status"):
        status = str(info.status)
    x = sol.x
    if x is None or not np.all(np.isfinite(x)) or "infeasible" in status.lower():
        return None, status, math.nan
    try:
        dual = float(sol.dual_residual())
    except Exception:  # noqa: BLE001 - some backends return no multipliers
        dual = math.nan
    return np.asarray(x, dtype=np.float64), status, dual


def _qp_status_ok(status: str) -> bool:
    st = status.lower().strip()
    return st in _QP_OK or st.endswith("_solved")


def solve_sqp(sc: ScaledProblem, solver: str, opts: DistributionOptions,
              z_start: FloatArray | None) -> BackendResult:
    """Sequential QP on the cubic criterion (one QP when it is quadratic).

    Each subproblem keeps the linear constraints exactly and the exact diagonal Hessian
    ``6 x`` (floored); a backtracking line search on the cubic accepts the step. Between two
    feasible points every intermediate point is feasible (the constraints are linear), so the
    iteration ends when the step is below ``opts.kkt_tol``: there the QP's optimality
    conditions are those of the cubic problem. ``z_start`` (e.g. the previous frame's
    solution) is only the first linearisation point; it need not be feasible.
    """
    cubic = bool(np.any(sc.cubic > 0.0))
    z = None if z_start is None else np.clip(z_start, sc.lower, np.minimum(sc.upper, 1e20))
    nqp = 0
    dual = math.nan
    for k in range(opts.max_iter):
        if z is None:
            H = 6.0 * sc.cubic * 0.1 + sc.quadratic
            q = sc.gradient(np.full(sc.nz, 0.1)) - H * 0.1
        else:
            H = 6.0 * sc.cubic * np.maximum(np.abs(z), _SQP_CURVATURE_FLOOR) + sc.quadratic
            q = sc.gradient(z) - H * z
        H = H + 1e-9 * (float(H.max()) if H.size else 1.0)          # strictly convex
        zq, st, dual = _qp(sc, H, q, solver, opts, z)
        nqp += 1
        if zq is None or not _qp_status_ok(st):
            return BackendResult(None, SolverStatus.INFEASIBLE if "infeasible" in st.lower()
                                 else SolverStatus.MAX_ITER, k + 1, nqp,
                                 f"QP backend {solver!r} returned status {st!r} at SQP iteration "
                                 f"{k + 1}", dual)
        if not cubic:
            return BackendResult(zq, SolverStatus.CONVERGED, 1, nqp,
                                 f"converged: one QP ({solver})", dual)
        if k == 0 or z is None:
            z = zq       # the start (e.g. the previous frame) need not be feasible: take the QP point
            continue
        dz = zq - z
        step = float(np.max(np.abs(dz)))
        if step <= opts.kkt_tol:
            return BackendResult(zq, SolverStatus.CONVERGED, k + 1, nqp,
                                 f"converged: SQP, {nqp} QP subproblem(s), last step {step:.2g}",
                                 dual)
        f0 = sc.value(z)
        slope = float(sc.gradient(z) @ dz)
        if slope >= -1e-12 * max(abs(f0), 1e-300):
            # the QP finds no descent direction left (its solution is only as exact as the
            # backend): z is first-order optimal to the backend's precision
            return BackendResult(z, SolverStatus.CONVERGED, k + 1, nqp,
                                 f"converged: SQP, {nqp} QP subproblem(s), no descent left "
                                 f"(step {step:.2g}, directional derivative {slope:.2g})", dual)
        t = 1.0
        while t > 1e-10 and sc.value(z + t * dz) > f0 + 1e-4 * t * slope + 1e-16:
            t *= 0.5
        z = np.clip(z + t * dz, sc.lower, sc.upper)
    return BackendResult(None, SolverStatus.MAX_ITER, opts.max_iter, nqp,
                         f"SQP stopped after {opts.max_iter} iterations ({solver})", dual)


# --------------------------------------------------------------------------------------------
# HiGHS
# --------------------------------------------------------------------------------------------
def _linprog(c: FloatArray, A_ub: FloatArray, b_ub: FloatArray, A_eq: FloatArray,
             b_eq: FloatArray, lower: FloatArray, upper: FloatArray) -> "OptimizeResult":
    bounds = [(float(lo), float(hi)) for lo, hi in zip(np.where(np.isfinite(lower), lower, -np.inf),
                                                       np.where(np.isfinite(upper), upper, np.inf))]
    return linprog(c, A_ub=A_ub if A_ub.shape[0] else None, b_ub=b_ub if A_ub.shape[0] else None,
                   A_eq=A_eq if A_eq.shape[0] else None, b_eq=b_eq if A_eq.shape[0] else None,
                   bounds=bounds, method="highs")


def solve_lp(sc: ScaledProblem, cost: FloatArray) -> BackendResult:
    """HiGHS on the linear constraints of ``sc`` (cones must already be pyramid rows)."""
    res = _linprog(cost, sc.ineq_matrix, sc.ineq_rhs, sc.eq_matrix, sc.eq_rhs, sc.lower, sc.upper)
    if res.status == 2:
        return BackendResult(None, SolverStatus.INFEASIBLE, 1, 0, f"HiGHS: {res.message}")
    if res.status != 0 or res.x is None:
        return BackendResult(None, SolverStatus.DIVERGED, 1, 0, f"HiGHS: {res.message}")
    return BackendResult(np.asarray(res.x, dtype=np.float64), SolverStatus.CONVERGED, 1, 0,
                         f"HiGHS: {res.message}", 0.0)


@dataclass(slots=True)
class MinSlack:
    """Min-L1-slack LP: is the frame infeasible, by how much, and where."""

    infeasible: bool
    z: FloatArray
    slack_eq: FloatArray      # signed, scaled
    slack_in: FloatArray      # scaled, >= 0 (inequality rows, then cone pyramid rows)
    in_labels: list[str]
    blocking_bounds: list[str]
    total: float


def min_slack(sc: ScaledProblem, tol: float, *, cone_facets: int) -> MinSlack:
    """min sum(s+ + s- + t) s.t. A z + s+ - s- = b, G z - t <= h, with every shear cone as its
    circumscribed pyramid (an outer approximation: a positive slack proves infeasibility)."""
    Gc, hc, lc = sc.pyramid_rows(cone_facets, inscribed=False)
    G = np.vstack([sc.ineq_matrix, Gc])
    h = np.concatenate([sc.ineq_rhs, hc])
    labels = sc.ineq_labels + lc
    nz, me, mi = sc.nz, sc.eq_matrix.shape[0], G.shape[0]
    A_eq = np.hstack([sc.eq_matrix, np.eye(me), -np.eye(me), np.zeros((me, mi))])
    A_ub = np.hstack([G, np.zeros((mi, 2 * me)), -np.eye(mi)])
    c = np.concatenate([np.zeros(nz), np.ones(2 * me + mi)])
    lo = np.concatenate([sc.lower, np.zeros(2 * me + mi)])
    hi = np.concatenate([sc.upper, np.full(2 * me + mi, np.inf)])
    res = _linprog(c, A_ub, h, A_eq, sc.eq_rhs, lo, hi)
    if res.status != 0:
        raise ConvergenceError(f"min-slack LP (HiGHS) failed: {res.message}")
    x = np.asarray(res.x)
    blocking: list[str] = []
    marg = getattr(res, "upper", None)
    if marg is not None and getattr(marg, "marginals", None) is not None:
        mu = np.asarray(marg.marginals)[: sc.n]
        blocking += [f"upper:{sc.var_labels[i]}" for i in np.flatnonzero(mu < -1e-9)]
    return MinSlack(infeasible=bool(res.fun > tol), z=x[:nz],
                    slack_eq=x[nz: nz + me] - x[nz + me: nz + 2 * me], slack_in=x[nz + 2 * me:],
                    in_labels=labels, blocking_bounds=blocking, total=float(res.fun))


def _feasible(sc: ScaledProblem, upper: FloatArray, with_ineq: bool) -> bool:
    G = sc.ineq_matrix if with_ineq else np.zeros((0, sc.nz))
    h = sc.ineq_rhs if with_ineq else np.zeros(0)
    res = _linprog(np.zeros(sc.nz), G, h, sc.eq_matrix, sc.eq_rhs, sc.lower, upper)
    return bool(res.status == 0)


def _min_tangent_over_normal(sc: ScaledProblem, cone: ScaledCone, k: int) -> float:
    """Charnes-Cooper LP: min |T_k F| / (n . F) over the linear constraints (y = w z)."""
    nz = sc.nz
    # variables: y (nz), w, u;  minimise u
    nv = nz + 2
    rows_ub, rhs_ub = [], []
    t_row = np.concatenate([cone.tangent_rows[k], [cone.tangent_offsets[k], -1.0]])
    rows_ub += [t_row, np.concatenate([-cone.tangent_rows[k], [-cone.tangent_offsets[k], -1.0]])]
    rhs_ub += [0.0, 0.0]
    if sc.ineq_matrix.shape[0]:
        rows_ub += list(np.hstack([sc.ineq_matrix, -sc.ineq_rhs[:, None],
                                   np.zeros((sc.ineq_matrix.shape[0], 1))]))
        rhs_ub += [0.0] * sc.ineq_matrix.shape[0]
    fin_hi = np.flatnonzero(np.isfinite(sc.upper))
    for i in fin_hi:                                     # y_i <= upper_i w
        r = np.zeros(nv)
        r[i], r[nz] = 1.0, -sc.upper[i]
        rows_ub.append(r)
        rhs_ub.append(0.0)
    for i in np.flatnonzero(np.isfinite(sc.lower) & (sc.lower != 0.0)):
        r = np.zeros(nv)
        r[i], r[nz] = -1.0, sc.lower[i]
        rows_ub.append(r)
        rhs_ub.append(0.0)
    A_eq = [np.concatenate([cone.normal_row, [cone.normal_offset, 0.0]])]
    b_eq = [1.0]
    if sc.eq_matrix.shape[0]:
        A_eq += list(np.hstack([sc.eq_matrix, -sc.eq_rhs[:, None],
                                np.zeros((sc.eq_matrix.shape[0], 1))]))
        b_eq += [0.0] * sc.eq_matrix.shape[0]
    lower = np.concatenate([np.where(sc.lower == 0.0, 0.0, -np.inf), [0.0, 0.0]])
    upper = np.full(nv, np.inf)
    c = np.zeros(nv)
    c[-1] = 1.0
    res = _linprog(c, np.array(rows_ub), np.array(rhs_ub), np.array(A_eq), np.array(b_eq),
                   lower, upper)
    return float(res.fun) if res.status == 0 else math.nan


def _min_total_shear_over_normal(sc: ScaledProblem, cone: ScaledCone,
                                 opts: DistributionOptions) -> float:
    """Exact cone version (Clarabel SOCP): min |T F| / (n . F)."""
    import clarabel
    nz = sc.nz
    nv = nz + 2                                        # y, w, u
    A_rows, b_rows, cones = [], [], []
    eq = [np.concatenate([cone.normal_row, [cone.normal_offset, 0.0]])]
    eq_b = [1.0]
    if sc.eq_matrix.shape[0]:
        eq += list(np.hstack([sc.eq_matrix, -sc.eq_rhs[:, None], np.zeros((sc.eq_matrix.shape[0], 1))]))
        eq_b += [0.0] * sc.eq_matrix.shape[0]
    A_rows.append(np.array(eq))
    b_rows.append(np.array(eq_b))
    cones.append(clarabel.ZeroConeT(len(eq)))
    lin = []
    if sc.ineq_matrix.shape[0]:
        lin += list(np.hstack([sc.ineq_matrix, -sc.ineq_rhs[:, None],
                               np.zeros((sc.ineq_matrix.shape[0], 1))]))
    for i in range(nz):
        if np.isfinite(sc.upper[i]):
            r = np.zeros(nv)
            r[i], r[nz] = 1.0, -sc.upper[i]
            lin.append(r)
        if np.isfinite(sc.lower[i]):
            r = np.zeros(nv)
            r[i], r[nz] = -1.0, sc.lower[i]
            lin.append(r)
    r = np.zeros(nv)
    r[nz] = -1.0                                        # w >= 0
    lin.append(r)
    A_rows.append(np.array(lin))
    b_rows.append(np.zeros(len(lin)))
    cones.append(clarabel.NonnegativeConeT(len(lin)))
    k = cone.tangent_rows.shape[0]
    M = np.zeros((k + 1, nv))
    M[0, -1] = 1.0
    M[1:, :nz] = cone.tangent_rows
    M[1:, nz] = cone.tangent_offsets
    A_rows.append(-M)
    b_rows.append(np.zeros(k + 1))
    cones.append(clarabel.SecondOrderConeT(k + 1))
    c = np.zeros(nv)
    c[-1] = 1.0
    sol = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), c, sp.csc_matrix(np.vstack(A_rows)),
                                 np.concatenate(b_rows), cones, _clarabel_settings(opts)).solve()
    return float(sol.obj_val) if str(sol.status) == "Solved" else math.nan


@dataclass(slots=True)
class Diagnosis:
    blocking: str
    min_shear_to_normal: dict[str, dict[str, float]]


def diagnose(sc: ScaledProblem, opts: DistributionOptions) -> Diagnosis:
    """Classify what blocks an infeasible frame and the smallest shear ratios it could reach."""
    if _feasible(sc, sc.upper, True):
        blocking = "shear"
    elif _feasible(sc, np.full(sc.nz, np.inf), True):
        blocking = "stress_bound"
    elif sc.ineq_matrix.shape[0] and _feasible(sc, np.full(sc.nz, np.inf), False):
        blocking = "inequality"
    else:
        blocking = "equations"
    shear: dict[str, dict[str, float]] = {}
    for c in sc.cones:
        d = {lab: _min_tangent_over_normal(sc, c, k) for k, lab in enumerate(c.tangent_labels)}
        d["total"] = _min_total_shear_over_normal(sc, c, opts) if c.tangent_rows.shape[0] > 1 \
            else d[c.tangent_labels[0]]
        shear[c.label] = d
    return Diagnosis(blocking, shear)
