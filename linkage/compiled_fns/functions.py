"""The compiled functions of a model, each a (key, builder) pair for :func:`runtime.bound`.

Shared SX sub-expressions (closure rows per contact mode, loads, mass and bias) are memoised on
the :class:`~.runtime.CompiledModel` so that the functions of one model reuse them.
"""
from __future__ import annotations

import math
from typing import Any, Hashable, Sequence

import casadi as ca

from .runtime import Builder, CompiledModel
from .support import elements_key
from .tracer import SX, Tracer, _dm

Mode = tuple[str, ...]


def mode_key(released: frozenset[str]) -> Mode:
    return tuple(sorted(released))


# ---------------------------------------------------------------------- shared expressions
def closure_rows(cm: CompiledModel, mode: Mode) -> SX:
    """Phi(q (+) d) of contact mode ``mode`` (the open pairs)."""
    key = ("rows", mode)
    hit = cm.memo.get(key)
    if hit is None:
        hit = cm.memo[key] = cm.tracer.closure_rows(frozenset(mode))
    return hit


def pair_rows(cm: CompiledModel, mode: Mode) -> SX:
    """The higher-pair rows of Phi(q (+) d) in contact mode ``mode``."""
    key = ("pair_rows", mode)
    hit = cm.memo.get(key)
    if hit is None:
        tr, released = cm.tracer, frozenset(mode)
        rows: list[SX] = []
        for prec in tr.model.pair_records:
            rows += tr.pair_rows(prec, prec.name in released)
        hit = cm.memo[key] = ca.vertcat(*rows) if rows else SX.zeros(0)
    return hit


def joint_rows(cm: CompiledModel, names: tuple[str, ...]) -> SX:
    """The variables of the named joints at q (+) d, stacked in order."""
    key = ("joints", names)
    hit = cm.memo.get(key)
    if hit is None:
        tr = cm.tracer
        rows: list[SX] = []
        for n in names:
            rows += tr.joint_variables(tr.model.record(n))
        hit = cm.memo[key] = ca.vertcat(*rows) if rows else SX.zeros(0)
    return hit


def static_loads(cm: CompiledModel, elements: Sequence[Any] | None = None,
                 load_inputs: tuple[SX, tuple[tuple[int, int], ...]] | None = None) -> dict[str, SX]:
    """Loads with gravity at rest and t = 0 (what the equilibrium analyses use) of the linkage's
    elements or of ``elements``; ``load_inputs``: (symbol vector, (position in ``elements``,
    size) of each point force and body torque that is an input, :func:`load_inputs`)."""
    key = ("static_loads", elements_key(elements), None if load_inputs is None else load_inputs[1])
    hit = cm.memo.get(key)
    if hit is None:
        tr = cm.tracer
        given = None
        if load_inputs is not None:
            symbols, layout = load_inputs
            given, offset = {}, 0
            for position, size in layout:
                given[position] = symbols[offset] if size == 1 else symbols[offset:offset + size]
                offset += size
        out = tr.loads(SX(0.0), gravity=True, elements=elements, magnitudes=given)
        zero_v = SX.zeros(tr.nv)
        hit = cm.memo[key] = {k: ca.substitute(e, tr.v, zero_v) for k, e in out.items()}
    return hit


def load_inputs(elements: Sequence[Any] | None
                ) -> tuple[tuple[Any, ...] | None, tuple[tuple[int, int], ...], tuple[float, ...]]:
    """The point forces and body torques of ``elements`` as inputs of a compiled function: (the
    elements with those loads made unit and along x, the (position, size) of each, the input
    values). A load of fixed direction or axis is its vector [N | N m] (3 values); one along a
    line of points its magnitude (1 value). One function then serves every value of the loads:
    a drawer curve, its directions at every flexion, a load sweep."""
    from dataclasses import replace

    import numpy as np

    from ..forces import BodyTorque, PointForce
    if elements is None:
        return None, (), ()
    unit: list[Any] = []
    layout: list[tuple[int, int]] = []
    values: list[float] = []
    for k, e in enumerate(elements):
        if isinstance(e, PointForce) and e.direction is not None:
            d = np.asarray(e.direction, dtype=float)
            layout.append((k, 3))
            values.extend((float(e.magnitude_N) * d / np.linalg.norm(d)).tolist())
            unit.append(replace(e, magnitude_N=1.0, direction=(1.0, 0.0, 0.0)))
        elif isinstance(e, BodyTorque) and e.axis is not None:
            d = np.asarray(e.axis, dtype=float)
            layout.append((k, 3))
            values.extend((float(e.magnitude_Nm) * d / np.linalg.norm(d)).tolist())
            unit.append(replace(e, magnitude_Nm=1.0, axis=(1.0, 0.0, 0.0)))
        elif isinstance(e, PointForce):
            layout.append((k, 1))
            values.append(float(e.magnitude_N))
            unit.append(replace(e, magnitude_N=1.0))
        elif isinstance(e, BodyTorque):
            layout.append((k, 1))
            values.append(float(e.magnitude_Nm))
            unit.append(replace(e, magnitude_Nm=1.0))
        else:
            unit.append(e)
    return tuple(unit), tuple(layout), tuple(values)


def drift_of(tr: Tracer, e: SX) -> SX:
    """d^2/dt^2 e(q(t)) at zero acceleration: the second derivative along v at d = 0."""
    return tr.at0([tr.rate(tr.rate(e))])[0]


# ---------------------------------------------------------------------- functions
def pair_drift(released: frozenset[str]) -> tuple[Hashable, Builder]:
    """(q, v) -> gamma of the higher-pair rows of contact mode ``released``."""
    mode = mode_key(released)

    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        return ca.Function("pair_drift", [tr.q, tr.v], [ca.densify(drift_of(tr, pair_rows(cm, mode)))])
    return ("pair_drift", mode), build


def joint_drift(names: Sequence[str]) -> tuple[Hashable, Builder]:
    """(q, v) -> d(D)/dt v of the variables of the named joints."""
    key_names = tuple(names)

    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        return ca.Function("joint_drift", [tr.q, tr.v], [ca.densify(drift_of(tr, joint_rows(cm, key_names)))])
    return ("joint_drift", key_names), build


def lagrangian_jacobian(names: Sequence[str], elements: Sequence[Any] | None = None) -> tuple[Hashable, Builder]:
    """(q, lambda, tau) -> dG/dq (nv, nv) in tangent coordinates, G(q) = Q(q) + Phi_q^T lambda +
    D^T tau (Q: the linkage's elements and gravity at rest, t = 0; D: the named joints' rows):
    minus the Hessian of the Lagrangian of the spring-restrained equilibrium."""
    key_names = tuple(names)

    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        Phi = closure_rows(cm, ())
        x = joint_rows(cm, key_names)
        lam = SX.sym("lam", Phi.numel())
        tau = SX.sym("tau", x.numel())
        J, D = tr.at0([tr.jac(Phi), tr.jac(x)])
        G = static_loads(cm, elements)["Q"] + ca.mtimes(J.T, lam) + ca.mtimes(D.T, tau)
        G_of_q = ca.Function("G", [tr.q, lam, tau], [G])
        e = SX.sym("e", tr.nv)
        G_e = G_of_q(tr.integrate(tr.q, e), lam, tau)
        K = ca.substitute(ca.jacobian(G_e, e), e, SX.zeros(tr.nv))
        return ca.Function("lagrangian_jacobian", [tr.q, lam, tau], [ca.densify(K)], ["q", "lam", "tau"], ["dG_mat"])
    return ("lagrangian_jacobian", key_names, elements_key(elements)), build


def damping_matrix() -> tuple[Hashable, Builder]:
    """(q, v) -> C = -dQ/dv (nv, nv) of the linkage's elements (t = 0)."""
    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        Q = tr.loads(SX(0.0), gravity=False)["Q"]
        return ca.Function("damping", [tr.q, tr.v], [ca.densify(-ca.jacobian(Q, tr.v))], ["q", "v"], ["C_mat"])
    return ("damping",), build


__all__ = ["mode_key", "pair_drift", "joint_drift", "lagrangian_jacobian", "damping_matrix", "closure_rows",
           "pair_rows", "joint_rows", "static_loads", "drift_of"]


# ---------------------------------------------------------------------- closure (close_loops, sweep)
def selected_rows(cm: CompiledModel, mode: Mode, q_sample: Any = None) -> tuple[int, ...]:
    """An independent subset of the closure rows of ``mode`` (pivoted QR of the unit-free
    Jacobian at ``q_sample``, default the design configuration; rows that are identically or
    structurally redundant, e.g. the out-of-plane rows of a planar loop, are left out).
    Memoised per model and mode: the first caller's sample decides (a configuration where those
    rows are not independent makes the compiled solves fail their residual check, and the
    analyses then use the Python path)."""
    key = ("selected_rows", mode)
    hit = cm.memo.get(key)
    if hit is None:
        import numpy as np
        import scipy.linalg
        from ..constraints import constraints_with_modes
        model = cm.tracer.model
        q = model.design_q if q_sample is None else q_sample
        _, J, _ = constraints_with_modes(model, q, None, frozenset(mode))
        col_s = np.where(model.col_is_length, model.length_scale, 1.0)
        if J.shape[0] == 0:
            hit = ()
        else:
            Js = J * col_s[None, :]
            _, R, piv = scipy.linalg.qr(Js.T, pivoting=True, mode="economic")
            diag = np.abs(np.diag(R))
            rank = int(np.sum(diag > 1e-9 * max(1.0, float(diag[0]) if diag.size else 1.0)))
            hit = tuple(sorted(int(p) for p in piv[:rank]))
        cm.memo[key] = hit
    return hit


def _wrap(r: SX) -> SX:
    """Angle wrapped to (-pi, pi] (numpy's floored modulo, as linkage.spatial.wrap_angle)."""
    two_pi = 2.0 * math.pi
    x = math.pi - r
    return math.pi - (x - two_pi * ca.floor(x / two_pi))


def lu_solve(A: SX, b: SX, A0: Any) -> tuple[SX, SX]:
    """x with A x = b (b a vector or a matrix) by sparse Gaussian elimination whose pivot sequence
    is chosen, at build time, on the numerical sample ``A0`` of A: at each stage, among the
    largest entries of the remaining columns (partial pivoting, as stable at the sample), the
    one of least Markowitz cost (row count - 1) (column count - 1), so that the elimination
    fills in little (the 22x22 closure Jacobian of the 14-link knee: ~1k operations, against
    ~2.5k in natural column order and ~24k for CasADi's symbolic QR). Also returns a refusal
    measure: the relative residual max |A x - b| / max(1, max |b|, max |A| max |x|), or +inf
    where a pivot is below 1e-12 of the largest entry of A (a singular system, or static pivots
    that went bad at this state), so that the caller can fall back to a numerical solve."""
    import numpy as np
    n = A.shape[0]
    if n == 0:
        return SX.zeros(0, b.shape[1]), SX(0.0)
    rows: list[dict[int, SX]] = [{} for _ in range(n)]        # remaining entries of each row
    col_rows: list[set[int]] = [set() for _ in range(n)]      # rows with an entry in each column
    for r, c in zip(*A.sparsity().get_triplet()):
        entry = A[r, c]
        if not entry.is_zero():                   # a structural entry that is an exact zero
            rows[r][c] = entry
            col_rows[c].add(r)
    rhs = [b[i, :] for i in range(n)]
    N = np.array(A0, dtype=float).reshape(n, n).copy()
    open_cols = set(range(n))
    order: list[tuple[int, int]] = []             # (pivot row, pivot column) of each stage
    for _ in range(n):
        best: tuple[tuple[bool, int, float], int, int] | None = None
        for c in sorted(open_cols):
            rows_c = sorted(col_rows[c])
            if not rows_c:
                continue
            r = max(rows_c, key=lambda i: abs(N[i, c]))
            # a column whose entries vanish at the sample comes last (its pivot is refused at
            # states where it is small)
            key = (N[r, c] == 0.0, (len(rows[r]) - 1) * (len(rows_c) - 1), -abs(N[r, c]))
            if best is None or key < best[0]:
                best = (key, r, c)
        if best is None:                          # structurally singular: always refused
            return SX.zeros(n, b.shape[1]) + math.nan, SX(math.inf)
        _, r, c = best
        pivot_row = rows[r]
        pivot = pivot_row[c]
        for i in sorted(col_rows[c] - {r}):
            factor = rows[i].pop(c) / pivot
            f_num = N[i, c] / N[r, c] if N[r, c] != 0.0 else 0.0
            for j, urj in pivot_row.items():
                if j == c:
                    continue
                eij = rows[i].get(j)
                rows[i][j] = -factor * urj if eij is None else eij - factor * urj
                col_rows[j].add(i)
                N[i, j] -= f_num * N[r, j]
            N[i, c] = 0.0
            rhs[i] = rhs[i] - factor * rhs[r]
        for j in pivot_row:
            col_rows[j].discard(r)
        open_cols.discard(c)
        order.append((r, c))
    xs: list[SX] = [SX.zeros(1, b.shape[1])] * n
    pivots: list[SX] = []
    for r, c in reversed(order):
        acc = rhs[r]
        for j, urj in rows[r].items():
            if j != c:
                acc = acc - urj * xs[j]
        pivots.append(rows[r][c])
        xs[c] = acc / rows[r][c]
    x = ca.vertcat(*xs)
    # max |A_ij| without the non-finite guard of _max_abs: a NaN or inf in A reaches x and the
    # residual below, whose guarded norm refuses the solve
    a_max: SX = SX(0.0)
    for k in range(A.nnz()):
        a_max = ca.fmax(a_max, ca.fabs(A.nz[k]))
    smallest: SX = ca.fabs(pivots[0])
    for pv in pivots[1:]:
        smallest = ca.fmin(smallest, ca.fabs(pv))
    scale = ca.fmax(1.0, ca.fmax(_max_abs(ca.vec(b)), a_max * _max_abs(ca.vec(x))))
    res = _max_abs(ca.vec(ca.mtimes(A, x) - b)) / scale
    return x, ca.if_else(smallest > 1e-12 * a_max, res, math.inf)


def _sample(cm: CompiledModel, expr: SX, inputs: Sequence[SX], values: Sequence[Any]) -> Any:
    """Numerical value of ``expr`` (a function of ``inputs``) at ``values``."""
    import numpy as np
    return np.array(ca.Function("sample", list(inputs), [ca.densify(expr)])(*values))


def _least_norm_step(A: SX, b: SX, A0: Any) -> tuple[SX, SX]:
    """Solution of A x = b (A of full rank): the square solve, the minimum-norm one (fewer rows
    than columns) or the least-squares one (more rows); with the solve's relative residual."""
    m, n = A.shape
    if m == n:
        return lu_solve(A, b, A0)
    if m < n:
        y, res = lu_solve(ca.mtimes(A, A.T), b, A0 @ A0.T)
        return ca.mtimes(A.T, y), res
    return lu_solve(ca.mtimes(A.T, A), ca.mtimes(A.T, b), A0.T @ A0)


def stacked_system(cm: CompiledModel, names: tuple[str, ...]) -> dict[str, Any]:
    """Closure rows (all, engaged) and driver rows of the named inputs, unit-free: the symbolic
    pieces of the compiled Newton steps (functions of q, targets), memoised."""
    key = ("stacked", names)
    hit = cm.memo.get(key)
    if hit is not None:
        return hit  # type: ignore[no-any-return]
    import numpy as np
    tr = cm.tracer
    model = tr.model
    L = model.length_scale
    Phi = closure_rows(cm, ())
    x = joint_rows(cm, names)
    targets = SX.sym("targets", x.numel())
    kinds = [k for n in names for k in model.record(n).type.variable_kinds]
    r_drv = ca.vertcat(*[_wrap(x[i] - targets[i]) if kinds[i] == "angle" else x[i] - targets[i]
                         for i in range(x.numel())]) if x.numel() else SX.zeros(0)
    Phi0, J, r0, D = tr.at0([Phi, tr.jac(Phi), r_drv, tr.jac(x)])
    row_s = np.concatenate([np.where(model.row_is_length, 1.0 / L, 1.0),
                            np.array([1.0 if k == "angle" else 1.0 / L for k in kinds])])
    col_s = np.where(model.col_is_length, L, 1.0)
    rows = selected_rows(cm, ())
    m = Phi0.numel()
    sel = list(rows) + [m + i for i in range(x.numel())]
    F = ca.vertcat(Phi0, r0)
    JF = ca.vertcat(J, D)
    Fs = F * _dm(row_s)
    JFs = JF * ca.repmat(_dm(row_s), 1, tr.nv) * ca.repmat(_dm(col_s).T, JF.shape[0], 1)
    # numerical sample of the selected rows at the design configuration (pivot order of lu_solve)
    x_design = _sample(cm, tr.at0([x])[0], [tr.q], [model.design_q]).ravel()
    JFs0 = _sample(cm, JFs[sel, :], [tr.q, targets], [model.design_q, x_design])
    hit = {"targets": targets, "F": F, "Fs": Fs, "JFs": JFs, "sel": sel, "col_s": col_s, "JFs0": JFs0,
           "margin": tr.at0([tr.domain_margin()])[0], "is_angle": [k == "angle" for k in kinds]}
    cm.memo[key] = hit
    return hit


def _segment(x: SX, start: int, stop: int) -> SX:
    """Entries start..stop-1 of a column vector, as a column (0 x 1 when empty)."""
    return ca.vertcat(*[x[i] for i in range(start, stop)]) if stop > start else SX.zeros(0, 1)


def _max_abs(e: SX) -> SX:
    """max |e_i|, and +inf if any entry is NaN or infinite (fmax alone would drop a NaN)."""
    out: SX = SX(0.0)
    if e.numel() == 0:
        return out
    total: SX = SX(0.0)
    for i in range(e.numel()):
        out = ca.fmax(out, ca.fabs(e[i]))
        total = total + e[i]
    return ca.if_else(ca.logic_and(total > -1e308, total < 1e308), out, math.inf)


def closure_newton(names: Sequence[str]) -> tuple[Hashable, Builder]:
    """(q, targets) -> F (SI: closure rows, then input rows), norm (unit-free max |F|), the
    Gauss-Newton step dx (nv,) [tangent, SI] on the independent rows, q (+) dx, and the smallest
    domain margin of the contact surfaces at q."""
    key_names = tuple(names)

    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        s = stacked_system(cm, key_names)
        A = s["JFs"][s["sel"], :]
        b = -s["Fs"][s["sel"]]
        step, solve_res = _least_norm_step(A, b, s["JFs0"])
        dx = step * _dm(s["col_s"])
        q_next = tr.integrate(tr.q, dx)
        # a solve whose static pivots failed at this state reports an infinite margin breach
        margin = ca.if_else(solve_res > 1e-8, -1.0, s["margin"])
        return ca.Function("closure_newton", [tr.q, s["targets"]],
                           [ca.densify(e) for e in (s["F"], _max_abs(s["Fs"]), dx, q_next, margin)],
                           ["q", "targets"], ["F", "norm", "dx", "q_next", "margin"])
    return ("closure_newton", key_names), build


def sweep_step(names: Sequence[str], iterations: int = 4) -> tuple[Hashable, Builder]:
    """One predictor-corrector step of a sweep of ``names[0]``: (q, targets, delta) -> q_new,
    q_pred, norm (unit-free max |F| at q_new), Newton iterations used (those that started from a
    norm above ``tol``), pred_len (unit-free length of the predictor), the smallest domain margin
    met; ``tol`` is an input. ``iterations`` Newton steps are always taken."""
    key_names = tuple(names)

    def build(cm: CompiledModel) -> ca.Function:
        import numpy as np
        tr = cm.tracer
        model = tr.model
        s = stacked_system(cm, key_names)
        sel = s["sel"]
        col_s = _dm(s["col_s"])
        targets = s["targets"]
        delta = SX.sym("delta")
        tol = SX.sym("tol")
        fn = ca.Function("stacked", [tr.q, targets], [s["Fs"], s["JFs"], s["margin"]])
        Fs0, JFs0, m0 = fn(tr.q, targets)
        rhs = np.zeros(len(sel))
        rhs[len(sel) - len(s["is_angle"])] = 1.0 if s["is_angle"][0] else 1.0 / model.length_scale
        tangent_s, res0 = _least_norm_step(JFs0[sel, :], _dm(rhs), s["JFs0"])
        tangent = tangent_s * col_s
        solve_res: SX = res0
        q_pred = tr.integrate(tr.q, tangent * delta)
        tgt = ca.vertcat(*([targets[0] + delta] + [targets[i] for i in range(1, targets.numel())]))
        qk = q_pred
        used: SX = SX(0.0)
        margin: SX = m0
        for _ in range(iterations):
            Fs, JFs, mk = fn(qk, tgt)
            used = used + ca.if_else(_max_abs(Fs) > tol, 1.0, 0.0)
            margin = ca.fmin(margin, mk)
            step, res_k = _least_norm_step(JFs[sel, :], -Fs[sel], s["JFs0"])
            solve_res = ca.fmax(solve_res, res_k)
            qk = tr.integrate(qk, step * col_s)
        Fs, _, mk = fn(qk, tgt)
        margin = ca.fmin(margin, mk)
        pred_len = _max_abs(tangent * delta / col_s)
        margin = ca.if_else(solve_res > 1e-8, -1.0, margin)
        return ca.Function("sweep_step", [tr.q, targets, delta, tol],
                           [ca.densify(e) for e in (qk, q_pred, _max_abs(Fs), used, pred_len, margin)],
                           ["q", "targets", "delta", "tol"], ["q_new", "q_pred", "norm", "iterations",
                                                               "pred_len", "margin"])
    return ("sweep_step", key_names, iterations), build


# ---------------------------------------------------------------------- dynamics (simulate)
Sample = tuple[Any, Any, float]          # (q, v, t) where the pivot order of lu_solve is chosen


class RecordLayout:
    """Offsets of the record vector of the dynamics functions: kinetic [J], potential [J],
    max |Phi| of the mode's rows, normal force [N] and gap [m] of every higher pair, the
    smallest surface-domain margin, then the tension [N] and the length [m] of every two-point
    element (in the order of the linkage's elements)."""

    def __init__(self, n_pairs: int, n_two_point: int) -> None:
        self.kinetic, self.potential, self.max_phi = 0, 1, 2
        self.normals = slice(3, 3 + n_pairs)
        self.gaps = slice(3 + n_pairs, 3 + 2 * n_pairs)
        self.margin = 3 + 2 * n_pairs
        self.tensions = slice(self.margin + 1, self.margin + 1 + n_two_point)
        self.lengths = slice(self.margin + 1 + n_two_point, self.margin + 1 + 2 * n_two_point)
        self.size = self.margin + 1 + 2 * n_two_point


def record_layout(cm: CompiledModel) -> RecordLayout:
    from ..forces import Ligament, PointDamper, PointSpring
    model = cm.tracer.model
    n_tp = sum(isinstance(e, (PointSpring, Ligament, PointDamper)) for e in model.linkage.elements)
    return RecordLayout(len(model.pair_records), n_tp)


def _dynamics_terms(cm: CompiledModel) -> dict[str, SX]:
    """M (nv, nv), F = Q - b (nv,), element tensions / lengths and potential at (q, v, t)."""
    hit = cm.memo.get("dynamics_terms")
    if hit is None:
        tr = cm.tracer
        M, b = tr.mass_and_bias()
        loads = tr.loads(gravity=False)
        hit = cm.memo["dynamics_terms"] = {"M": M, "F": loads["Q"] - b, "T": loads["T"], "L": loads["L"],
                                           "V": loads["V"] + tr.gravity_potential()}
    return hit


def _mode_rows(cm: CompiledModel, mode: Mode) -> dict[str, SX]:
    """Phi, Phi_q, gamma of all rows of ``mode`` at q (v for gamma), memoised."""
    key = ("mode_rows", mode)
    hit = cm.memo.get(key)
    if hit is None:
        tr = cm.tracer
        Phi = closure_rows(cm, mode)
        Phi0, J, gam, gaps, margin = tr.at0([Phi, tr.jac(Phi), tr.rate(tr.rate(Phi)), tr.gaps(), tr.domain_margin()])
        hit = cm.memo[key] = {"Phi": Phi0, "J": J, "gamma": gam, "gaps": gaps, "margin": margin}
    return hit


def _record(cm: CompiledModel, mode: Mode, lam: SX) -> SX:
    tr = cm.tracer
    dyn = _dynamics_terms(cm)
    rows = _mode_rows(cm, mode)
    normals = tr.at0([tr.normal_forces(lam, frozenset(mode))])[0]
    kinetic = 0.5 * ca.dot(tr.v, ca.mtimes(dyn["M"], tr.v))
    return ca.vertcat(kinetic, dyn["V"], _max_abs(rows["Phi"]), normals, rows["gaps"], rows["margin"],
                      dyn["T"], dyn["L"])


def _expand(cm: CompiledModel, mode: Mode, lam_sel: SX) -> SX:
    """Multipliers of the independent rows placed among all rows of the mode (0 elsewhere)."""
    rows = selected_rows(cm, mode)
    m = _mode_rows(cm, mode)["Phi"].numel()
    out = [SX(0.0)] * m
    for k, r in enumerate(rows):
        out[r] = lam_sel[k]
    return ca.vertcat(*out) if out else SX.zeros(0)


def accel_function(cm: CompiledModel, mode: Mode, sample: Sample) -> ca.Function:
    """(q, v, t, p) -> a (nv,), lambda (all rows of the mode), record, solve residual:
    M a + b = Q + Phi_q^T lambda, Phi_q a + gamma + 2 p0 Phi_q v + p1^2 Phi = 0 on the
    independent rows (p: Baumgarte's alpha, beta [1/s]; zeros for none)."""
    key = ("accel_fn", mode)
    hit = cm.memo.get(key)
    if hit is not None:
        return hit  # type: ignore[no-any-return]
    tr = cm.tracer
    dyn = _dynamics_terms(cm)
    rows_all = _mode_rows(cm, mode)
    sel = list(selected_rows(cm, mode, sample[0]))
    p = SX.sym("p", 2)
    J = rows_all["J"][sel, :]
    gamma = rows_all["gamma"][sel] + 2.0 * p[0] * ca.mtimes(J, tr.v) + p[1] * p[1] * rows_all["Phi"][sel]
    m = len(sel)
    K = ca.vertcat(ca.horzcat(dyn["M"], -J.T), ca.horzcat(J, SX.zeros(m, m)))
    rhs = ca.vertcat(dyn["F"], -gamma)
    q0, v0, t0 = sample
    K0 = _sample(cm, K, [tr.q, tr.v, tr.t], [q0, v0, t0])
    x, res = lu_solve(K, rhs, K0)
    a = _segment(x, 0, tr.nv)
    lam = _expand(cm, mode, _segment(x, tr.nv, tr.nv + m))
    rec = _record(cm, mode, lam)
    fn = ca.Function("accel", [tr.q, tr.v, tr.t, p], [ca.densify(e) for e in (a, lam, rec, res)],
                     ["q", "v", "t", "p"], ["a", "lam", "rec", "solve_res"])
    cm.memo[key] = fn
    return fn


def record_function(mode: Mode) -> tuple[Hashable, Builder]:
    """(q, v, lambda, t) -> record (see :class:`RecordLayout`) with the given multipliers."""
    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        lam = SX.sym("lam", _mode_rows(cm, mode)["Phi"].numel())
        return ca.Function("record", [tr.q, tr.v, lam, tr.t], [ca.densify(_record(cm, mode, lam))],
                           ["q", "v", "lam", "t"], ["rec"])
    return ("record", mode), build


def accel(mode: Mode, sample: Sample) -> tuple[Hashable, Builder]:
    def build(cm: CompiledModel) -> ca.Function:
        return accel_function(cm, mode, sample)
    return ("accel", mode), build


def explicit_step(mode: Mode, integrator: str, sample: Sample) -> tuple[Hashable, Builder]:
    """One ede step (explicit Euler, semi-implicit Euler or RK4; Baumgarte p in every stage):
    (q, v, a, t, h, p) -> q1, v1, a1, lambda1, record1, solve residual, with a the acceleration at
    the start and a1, lambda1, record1 at the end."""
    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        f = accel_function(cm, mode, sample)
        q, v, a1 = tr.q, tr.v, SX.sym("a", tr.nv)
        t, h, p = tr.t, SX.sym("h"), SX.sym("p", 2)
        res: SX = SX(0.0)
        if integrator == "semi_implicit_euler":
            v1 = v + h * a1
            q1 = tr.integrate(q, h * v1)
        elif integrator == "euler":
            q1, v1 = tr.integrate(q, h * v), v + h * a1
        else:
            q2, v2 = tr.integrate(q, 0.5 * h * v), v + 0.5 * h * a1
            a2, _, _, r2 = f(q2, v2, t + 0.5 * h, p)
            q3, v3 = tr.integrate(q, 0.5 * h * v2), v + 0.5 * h * a2
            a3, _, _, r3 = f(q3, v3, t + 0.5 * h, p)
            q4, v4 = tr.integrate(q, h * v3), v + h * a3
            a4, _, _, r4 = f(q4, v4, t + h, p)
            q1 = tr.integrate(q, h / 6.0 * (v + 2 * v2 + 2 * v3 + v4))
            v1 = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
            res = ca.fmax(ca.fmax(r2, r3), r4)
        a_end, lam_end, rec_end, r_end = f(q1, v1, t + h, p)
        return ca.Function(f"ede_{integrator}", [q, v, a1, t, h, p],
                           [ca.densify(e) for e in (q1, v1, a_end, lam_end, rec_end, ca.fmax(res, r_end))],
                           ["q", "v", "a", "t", "h", "p"], ["q1", "v1", "a1", "lam1", "rec1", "solve_res"])
    return ("ede_step", mode, integrator), build


class PartitionMismatch(ValueError):
    """The mde partition has not one dependent coordinate per independent row (the analysis
    then steps on the Python path)."""


#: Newton corrections of the dependent coordinates in each compiled mde completion
MDE_NEWTON_STEPS = 2


def mde_step(mode: Mode, dependent: tuple[int, ...], integrator: str, sample: Sample) -> tuple[Hashable, Builder]:
    """One mde step (coordinate partitioning, dependent tangent coordinates ``dependent``):
    (q, v, a, t, h) -> q1, v1, a1, lambda1, record1, solve residual, the largest closure
    residual left by a completion, and the condition estimate ||J_D||_F ||J_D^-1||_F at q1.
    Each completion moves the independent coordinates, predicts the dependent ones to first
    order from the step's Jacobian, then takes MDE_NEWTON_STEPS Newton corrections."""
    def build(cm: CompiledModel) -> ca.Function:
        import numpy as np
        tr = cm.tracer
        nv = tr.nv
        f = accel_function(cm, mode, sample)
        sel = list(selected_rows(cm, mode, sample[0]))
        rows_all = _mode_rows(cm, mode)
        cl = ca.Function("closure", [tr.q], [rows_all["Phi"][sel], rows_all["J"][sel, :]])
        D = list(dependent)
        if len(D) != len(sel):
            raise PartitionMismatch(f"{len(D)} dependent coordinates for {len(sel)} independent rows")
        I = [i for i in range(nv) if i not in set(D)]
        J0 = np.array(cl(sample[0])[1])
        JD0 = J0[:, D]
        q, v, a1 = tr.q, tr.v, SX.sym("a", nv)
        t, h = tr.t, SX.sym("h")
        zero_p = SX.zeros(2)
        worst: list[SX] = [SX(0.0)]
        solves: list[SX] = [SX(0.0)]

        def scatter(idx: list[int], x: SX) -> SX:
            out = [SX(0.0)] * nv
            for k, i in enumerate(idx):
                out[i] = x[k]
            return ca.vertcat(*out)

        def solve_D(J: SX, rhs: SX) -> SX:
            x, r = lu_solve(J[:, D], rhs, JD0)
            solves[0] = ca.fmax(solves[0], r)
            return x

        _, J_base = cl(q)

        def complete(dI: SX, vI: SX) -> tuple[SX, SX]:
            step = scatter(I, dI) + scatter(D, solve_D(J_base, -ca.mtimes(J_base[:, I], dI)))
            qc = tr.integrate(q, step)
            for _ in range(MDE_NEWTON_STEPS):
                Phi, J = cl(qc)
                qc = tr.integrate(qc, scatter(D, solve_D(J, -Phi)))
            Phi, J = cl(qc)
            worst[0] = ca.fmax(worst[0], _max_abs(Phi))
            vc = scatter(I, vI) + scatter(D, solve_D(J, -ca.mtimes(J[:, I], vI)))
            return qc, vc

        vI, aI1 = v[I], a1[I]
        if integrator == "semi_implicit_euler":
            vI1 = vI + h * aI1
            q1, v1 = complete(h * vI1, vI1)
        elif integrator == "euler":
            q1, v1 = complete(h * vI, vI + h * aI1)
        else:
            q2, v2 = complete(0.5 * h * vI, vI + 0.5 * h * aI1)
            a2, _, _, r2 = f(q2, v2, t + 0.5 * h, zero_p)
            q3, v3 = complete(0.5 * h * v2[I], vI + 0.5 * h * a2[I])
            a3, _, _, r3 = f(q3, v3, t + 0.5 * h, zero_p)
            q4, v4 = complete(h * v3[I], vI + h * a3[I])
            a4, _, _, r4 = f(q4, v4, t + h, zero_p)
            q1, v1 = complete(h / 6.0 * (vI + 2 * v2[I] + 2 * v3[I] + v4[I]),
                              vI + h / 6.0 * (aI1 + 2 * a2[I] + 2 * a3[I] + a4[I]))
            solves[0] = ca.fmax(solves[0], ca.fmax(ca.fmax(r2, r3), r4))
        a_end, lam_end, rec_end, r_end = f(q1, v1, t + h, zero_p)
        _, J1 = cl(q1)
        JD1 = J1[:, D]
        JD1_inv, _ = lu_solve(JD1, SX.eye(len(D)), JD0) if D else (SX.zeros(0, 0), SX(0.0))
        kappa = ca.norm_fro(JD1) * ca.norm_fro(JD1_inv) if D else SX(1.0)
        return ca.Function(f"mde_{integrator}", [q, v, a1, t, h],
                           [ca.densify(e) for e in (q1, v1, a_end, lam_end, rec_end, ca.fmax(solves[0], r_end),
                                                    worst[0], kappa)],
                           ["q", "v", "a", "t", "h"], ["q1", "v1", "a1", "lam1", "rec1", "solve_res",
                                                       "closure_res", "kappa"])
    return ("mde_step", mode, dependent, integrator), build


def newmark_iteration(mode: Mode, sample: Sample, exact: bool = False) -> tuple[Hashable, Builder]:
    """One Newton-Raphson iteration of the Newmark step on (a_new, lambda) for the residual
    R = [M a_new - F - Phi_q^T lambda; Phi / (beta h^2)] at
    q1 = q (+) [h v + h^2 ((1/2 - beta) a + beta a_new)], v1 = v + h ((1 - gamma) a + gamma a_new),
    with the iteration matrix of the Python path [[M, -Phi_q^T], [Phi_q, 0]] at q1 (tangent
    stiffness and damping neglected), or with ``exact`` the exact Jacobian dR/d(a_new, lambda):
    (q, v, a, a_new, lambda_sel, t, h, c = (beta, gamma, tol)) -> a_new', lambda_sel', done (1/0,
    the convergence test of the Python path), the multiplier tolerance, solve residual."""
    def build(cm: CompiledModel) -> ca.Function:
        import numpy as np
        tr = cm.tracer
        nv = tr.nv
        dyn = _dynamics_terms(cm)
        rows_all = _mode_rows(cm, mode)
        sel = list(selected_rows(cm, mode, sample[0]))
        m = len(sel)
        MF = ca.Function("MF", [tr.q, tr.v, tr.t], [dyn["M"], dyn["F"]])
        cl = ca.Function("closure", [tr.q], [rows_all["Phi"][sel], rows_all["J"][sel, :]])
        q, v, t = tr.q, tr.v, tr.t
        a, a_new, lam = SX.sym("a", nv), SX.sym("a_new", nv), SX.sym("lam", m)
        h, c = SX.sym("h"), SX.sym("c", 3)
        beta, gam, tol = c[0], c[1], c[2]
        q1 = tr.integrate(q, h * v + h * h * ((0.5 - beta) * a + beta * a_new))
        v1 = v + h * ((1.0 - gam) * a + gam * a_new)
        M, F = MF(q1, v1, t + h)
        Phi, J = cl(q1)
        R1 = ca.mtimes(M, a_new) - F - ca.mtimes(J.T, lam)
        R2 = Phi / (beta * h * h)
        R = ca.vertcat(R1, R2)
        X = ca.vertcat(a_new, lam)
        K = ca.jacobian(R, X) if exact else ca.vertcat(ca.horzcat(M, -J.T), ca.horzcat(J, SX.zeros(m, m)))
        q0, v0, t0 = sample
        M0, _ = MF(q0, v0, t0)
        Jn = np.array(cl(q0)[1])
        K0 = np.block([[np.array(M0), -Jn.T], [Jn, np.zeros((m, m))]])
        dx, res = lu_solve(K, -R, K0)
        da, dl = _segment(dx, 0, nv), _segment(dx, nv, nv + m)
        a_n, lam_n = a_new + da, lam + dl
        a_scale = ca.fmax(1.0, _max_abs(a_n))
        f_scale = ca.fmax(ca.fmax(1.0, _max_abs(F)), _max_abs(ca.mtimes(M, a_n)))
        l_scale = ca.fmax(f_scale, _max_abs(lam_n)) if m else SX(1.0)
        inc_small = ca.logic_and(_max_abs(da) <= tol * a_scale, _max_abs(dl) <= tol * l_scale) if m else \
            _max_abs(da) <= tol * a_scale
        res_small = ca.logic_and(_max_abs(R1) <= 1e-7 * f_scale, _max_abs(Phi) <= 1e-10 * tr.model.length_scale)
        done = ca.if_else(ca.logic_or(inc_small, res_small), 1.0, 0.0)
        return ca.Function("newmark_iteration", [q, v, a, a_new, lam, t, h, c],
                           [ca.densify(e) for e in (a_n, lam_n, done, tol * l_scale, res)],
                           ["q", "v", "a", "a_new", "lam", "t", "h", "c"],
                           ["a_next", "lam_next", "done", "multiplier_tol", "solve_res"])
    return ("newmark_iteration", mode, exact), build


def newmark_finish(mode: Mode) -> tuple[Hashable, Builder]:
    """(q, v, a, a_new, lambda_sel, t, h, c) -> q1, v1, lambda (all rows), record at (q1, v1)."""
    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        nv = tr.nv
        m = len(selected_rows(cm, mode))
        lam_all_sym = SX.sym("lam_all", _mode_rows(cm, mode)["Phi"].numel())
        rec_fn = ca.Function("record", [tr.q, tr.v, lam_all_sym, tr.t], [_record(cm, mode, lam_all_sym)])
        q, v, t = tr.q, tr.v, tr.t
        a, a_new, lam = SX.sym("a", nv), SX.sym("a_new", nv), SX.sym("lam", m)
        h, c = SX.sym("h"), SX.sym("c", 3)
        beta, gam = c[0], c[1]
        q1 = tr.integrate(q, h * v + h * h * ((0.5 - beta) * a + beta * a_new))
        v1 = v + h * ((1.0 - gam) * a + gam * a_new)
        lam_all = _expand(cm, mode, lam)
        rec = rec_fn(q1, v1, lam_all, t + h)
        return ca.Function("newmark_finish", [q, v, a, a_new, lam, t, h, c],
                           [ca.densify(e) for e in (q1, v1, lam_all, rec)],
                           ["q", "v", "a", "a_new", "lam", "t", "h", "c"], ["q1", "v1", "lam_all", "rec"])
    return ("newmark_finish", mode), build


# ---------------------------------------------------------------------- equilibrium, modes
def equilibrium_terms(names: Sequence[str], elements: Sequence[Any] | None = None) -> tuple[Hashable, Builder]:
    """(q, m) -> Q (nv,) [N | N m] (elements and gravity, at rest, t = 0), V [J], Phi_q (all engaged
    rows), D (rows of the held inputs ``names``), H = -dG/dq (nv, nv) with G = Q + Phi_q^T lambda +
    D^T tau at the least-squares multipliers (independent rows), the multipliers' solve
    residual, and the tension T [N] and length L [m] of every two-point element (in the order of
    the elements): what one Newton iteration of the spring-restrained equilibrium needs, and
    the element states of its result. ``m``: the point forces and body torques of ``elements``,
    in their order (:func:`load_inputs`; empty for the linkage's own elements): the function is
    keyed by the elements with those loads made unit."""
    key_names = tuple(names)
    unit, layout, _ = load_inputs(elements)

    def build(cm: CompiledModel) -> ca.Function:
        import numpy as np
        tr = cm.tracer
        model = tr.model
        m = SX.sym("m", sum(size for _, size in layout))
        loads = static_loads(cm, unit, (m, layout) if layout else None)
        Phi = closure_rows(cm, ())
        x = joint_rows(cm, key_names)
        J, D = tr.at0([tr.jac(Phi), tr.jac(x)])
        sel = list(selected_rows(cm, ()))
        Q = loads["Q"]
        A = ca.horzcat(J[sel, :].T, D.T)
        n_mult = A.shape[1]
        if n_mult:
            AtA = ca.mtimes(A.T, A)
            A0 = _sample(cm, AtA, [tr.q], [model.design_q])
            mult, res = lu_solve(AtA, -ca.mtimes(A.T, Q), np.asarray(A0))
        else:
            mult, res = SX.zeros(0), SX(0.0)
        lam = SX.sym("lam", len(sel))
        tau = SX.sym("tau", x.numel())
        G = Q + ca.mtimes(J[sel, :].T, lam) + ca.mtimes(D.T, tau)
        G_of_q = ca.Function("G", [tr.q, lam, tau, m], [G])
        e = SX.sym("e", tr.nv)
        G_e = G_of_q(tr.integrate(tr.q, e), mult[:len(sel)], mult[len(sel):], m)
        H = -ca.substitute(ca.jacobian(G_e, e), e, SX.zeros(tr.nv))
        T_tp, L_tp = loads["T"], loads["L"]
        return ca.Function("equilibrium_terms", [tr.q, m],
                           [ca.densify(t) for t in (Q, loads["V"], J, D, H, res, T_tp, L_tp)],
                           ["q", "m"], ["Q", "V", "J_mat", "D_mat", "H_mat", "solve_res", "T", "L"])
    return ("equilibrium_terms", key_names, elements_key(unit)), build


def mass_matrix() -> tuple[Hashable, Builder]:
    """(q) -> M (nv, nv) [kg | kg m | kg m^2] of the tree (zero on the contact parameters)."""
    def build(cm: CompiledModel) -> ca.Function:
        tr = cm.tracer
        return ca.Function("mass_matrix", [tr.q], [ca.densify(_dynamics_terms(cm)["M"])], ["q"], ["M_mat"])
    return ("mass_matrix",), build


def closure_solve(names: Sequence[str], iterations: int = 3, calls: bool = False) -> tuple[Hashable, Builder]:
    """``iterations`` full Gauss-Newton steps of the closure with the inputs ``names`` held, in one
    call: (q, targets, tol) -> q_final, F (SI) at q_final, its unit-free norm, the iterations used
    (those that started above ``tol``), 1 if every step that started above tol lowered the norm
    (else 0), the smallest domain margin met (-1 if a solve was refused). The caller accepts the
    result when the norm is within tol, every step descended and the margin is >= 0, and else
    takes the step-by-step path (line search, Levenberg-Marquardt).

    The steps are made of three SX functions (closure terms with and without the Jacobian, and
    the Gauss-Newton update; no Jacobian at the last iterate). With ``calls`` (for generated C)
    an MX function calls them once per step, so that the machine code of one step runs
    ``iterations`` times instead of being unrolled (a third of the code, which keeps the
    caller's Python in the processor's caches: the 14-link knee closure twice as fast); without
    (for the SX virtual machine, where a call costs more than it saves) they are inlined into
    one SX function. The arithmetic is the same."""
    key_names = tuple(names)

    def build(cm: CompiledModel) -> ca.Function:
        from .runtime import _common_subexpressions as cse
        tr = cm.tracer
        s = stacked_system(cm, key_names)
        sel = s["sel"]
        targets = s["targets"]
        F_sx, Fs_sx, JFs_sel_sx = s["F"], s["Fs"], s["JFs"][sel, :]
        norm_sx = _max_abs(Fs_sx)
        # the Jacobian passes between the steps with its sparsity (the update's elimination is sparse)
        terms = cse(ca.Function("closure_terms", [tr.q, targets],
                                [ca.densify(F_sx), ca.densify(Fs_sx), JFs_sel_sx, ca.densify(norm_sx),
                                 ca.densify(s["margin"])]))
        values = cse(ca.Function("closure_values", [tr.q, targets],
                                 [ca.densify(e) for e in (F_sx, Fs_sx, norm_sx, s["margin"])]))
        Fs_in = SX.sym("Fs", Fs_sx.numel())
        JFs_in = SX.sym("JFs", JFs_sel_sx.sparsity())
        step, res = _least_norm_step(JFs_in, -Fs_in[sel], s["JFs0"])
        update = cse(ca.Function("closure_update", [tr.q, Fs_in, JFs_in],
                                 [ca.densify(e) for e in (tr.integrate(tr.q, step * _dm(s["col_s"])), res)]))
        X: Any = ca.MX if calls else SX           # (Any: the same code builds either graph)
        q, tgt, tol = X.sym("q", tr.nq), X.sym("targets", targets.numel()), X.sym("tol")
        qk: Any = q
        F, Fs, JFs, norm, margin = terms(q, tgt)
        used, descended, solve_res = X(0.0), X(1.0), X(0.0)
        for k in range(iterations):
            q_next, res_k = update(qk, Fs, JFs)
            solve_res = ca.fmax(solve_res, res_k)
            last = k == iterations - 1
            if last:                      # the Jacobian at the last iterate is not needed
                F_n, Fs_n, norm_n, margin_n = values(q_next, tgt)
                JFs_n = JFs
            else:
                F_n, Fs_n, JFs_n, norm_n, margin_n = terms(q_next, tgt)
            active = norm > tol
            used = used + ca.if_else(active, 1.0, 0.0)
            descended = ca.if_else(ca.logic_and(active, norm_n >= (1.0 - 1e-4) * norm), 0.0, descended)
            # once converged, a further step is kept only if it lowers the norm (polish to round-off)
            take = ca.logic_or(active, norm_n < norm)
            qk = ca.if_else(take, q_next, qk)
            F = ca.if_else(take, F_n, F)
            Fs = ca.if_else(take, Fs_n, Fs)
            if not last:
                JFs = ca.if_else(take, JFs_n, JFs)
            margin = ca.fmin(margin, margin_n)
            norm = ca.if_else(take, norm_n, norm)
        margin = ca.if_else(solve_res > 1e-8, -1.0, margin)
        return ca.Function("closure_solve", [q, tgt, tol], [qk, F, norm, used, descended, margin],
                           ["q", "targets", "tol"], ["q_final", "F", "norm", "iterations", "descended", "margin"])
    return ("closure_solve", key_names, iterations, calls), build
