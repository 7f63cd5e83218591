"""Natural frequencies and modes: linearisation about an equilibrium on the closure manifold
(reduced mass N^T M N, stiffness from the Lagrangian Hessian, damping N^T C N), IMP's PRINT
FREQUENCY with the inputs held."""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from ..compiled import Data, Model, workspace
from ..compiled_fns.backend import resolve_backend
from ..compiled_fns.runtime import add_vm_time
from ..exceptions import ModelError, UnsupportedModelError
from ..loads import evaluate_loads
from ..results import SolverStatus, StatusMixin, freeze_arrays
from .equilibrium import _basis, _free_basis, reduced_stiffness

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class ModesResult(StatusMixin):
    """Oscillatory modes, ascending: frequencies_hz (undamped natural frequency of each mode),
    damping_ratios, mode_shapes (n_modes, nv) in tangent coordinates (unit-free max-norm 1);
    overdamped or unstable motions (real eigenvalues) are listed as time_constants_s
    (1/|s|, with ``unstable_time_constants_s`` for growing ones). reduced_mass /
    reduced_stiffness / reduced_damping (f, f) in the free coordinates ``free_basis`` (nv, f);
    backend, build_time_s [s], wall_time_s [s], backend_message as in :class:`linkage.ClosureResult`."""

    frequencies_hz: FloatArray
    damping_ratios: FloatArray
    mode_shapes: FloatArray
    time_constants_s: FloatArray
    unstable_time_constants_s: FloatArray
    reduced_mass: FloatArray
    reduced_stiffness: FloatArray
    reduced_damping: FloatArray
    free_basis: FloatArray
    status: SolverStatus
    message: str = ""
    backend: str = "python"
    build_time_s: float = 0.0
    wall_time_s: float = 0.0
    backend_message: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, "frequencies_hz", "damping_ratios", "mode_shapes", "time_constants_s",
                      "unstable_time_constants_s", "reduced_mass", "reduced_stiffness", "reduced_damping",
                      "free_basis")

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status.value, "frequencies_hz": self.frequencies_hz.tolist(),
                "damping_ratios": self.damping_ratios.tolist(), "mode_shapes": self.mode_shapes.tolist(),
                "time_constants_s": self.time_constants_s.tolist(),
                "unstable_time_constants_s": self.unstable_time_constants_s.tolist(), "message": self.message}


def _reduced_damping(model: Model, q: FloatArray, N: FloatArray, data: Data, h: float = 1e-3) -> FloatArray:
    """C_r = -N^T dQ/dv N at rest: exact (automatic differentiation of the traced loads), or
    for a model whose elements the tracer does not cover, central differences in v (exact for
    linear dampers)."""
    from ..compiled_fns.functions import damping_matrix
    from ..compiled_fns.runtime import bound
    try:
        fn = bound(data, *damping_matrix())
        C = np.array(fn(q, np.zeros(model.nv))[0]) @ N
    except UnsupportedModelError:
        f = N.shape[1]
        C = np.zeros((model.nv, f))
        for j in range(f):
            Qp = evaluate_loads(model, q, h * N[:, j], wrenches=False, data=data).Q
            Qm = evaluate_loads(model, q, -h * N[:, j], wrenches=False, data=data).Q
            C[:, j] = -(Qp - Qm) / (2.0 * h)
    Cr = N.T @ C
    return 0.5 * (Cr + Cr.T)


def natural_frequencies(model: Model, q: FloatArray, inputs: Sequence[str] = (), *, damping: bool = True,
                        fd_step: float = 1e-6, data: Data | None = None, backend: str = "auto") -> ModesResult:
    """Small oscillations about the equilibrium ``q`` (nq,) with the ``inputs`` joints held.

    Solves det(K_r + s C_r + s^2 M_r) = 0 (state-space form). Freedoms that carry no mass
    (massless links) give infinite eigenvalues and are eliminated (reported in ``message``).
    ``backend`` (see :mod:`linkage.compiled_fns.backend`): with the compiled functions, M, the
    Jacobians, the Lagrangian Hessian and the damping matrix come from compiled calls; the
    Python path takes M from Pinocchio (the stiffness and damping are exact on both).

    Raises
    ------
    ModelError
        If no free coordinate carries mass (nothing can oscillate).
    """
    from ..compiled_fns.runtime import BuildCosts
    q = model.check_configuration(q)
    data = workspace(model, data)
    names = list(inputs)
    for n in names:
        model.record(n)
    signature = ("modes",)
    be = resolve_backend(model, backend, signature=signature)
    costs = BuildCosts()
    t_start = time.perf_counter()
    H = M = None
    if be.execution is not None:
        from ..compiled_fns import functions as fns
        from ..compiled_fns.runtime import bound
        terms = bound(data, *fns.equilibrium_terms(names), execution=be.execution, costs=costs)(q)
        if terms[5][0] <= 1e-8:
            J, D, H = terms[2].copy(), terms[3].copy(), terms[4].copy()
            N = _basis(model, J, D)
            M = bound(data, *fns.mass_matrix(), execution=be.execution, costs=costs)(q)[0].copy()
    if H is None:
        N, _, _ = _free_basis(model, q, names, data)
    f = N.shape[1]
    empty = np.zeros(0)

    def finish(freqs: FloatArray, zetas: FloatArray, shapes: FloatArray, taus: FloatArray, utaus: FloatArray,
               Mr: FloatArray, Kr: FloatArray, Cr: FloatArray, N: FloatArray, status: SolverStatus,
               msg: str) -> ModesResult:
        wall = time.perf_counter() - t_start - costs.total_s
        if be.execution == "vm":
            add_vm_time(model, signature, wall)
        return ModesResult(freqs, zetas, shapes, taus, utaus, Mr, Kr, Cr, N, status, msg, be.name, costs.total_s,
                           wall, be.message)
    if f == 0:
        return finish(empty, empty, np.zeros((0, model.nv)), empty, empty, np.zeros((0, 0)), np.zeros((0, 0)),
                      np.zeros((0, 0)), N, SolverStatus.CONVERGED, "no free coordinate")
    if H is not None and M is not None:
        Kr = N.T @ H @ N
        Kr = 0.5 * (Kr + Kr.T)
    else:
        M = model.tree.mass_matrix(q, data.pin)
        Kr, _ = reduced_stiffness(model, q, names, N, fd_step, data=data)
    Mr = N.T @ M @ N
    Cr = _reduced_damping(model, q, N, data) if damping else np.zeros((f, f))
    # eliminate massless directions (static condensation on the mass-null space)
    w, U = np.linalg.eigh(Mr)
    massive = w > 1e-10 * max(1.0, float(np.max(np.abs(w))))
    msg = ""
    if not np.all(massive):
        if not np.any(massive):
            raise ModelError(f"natural_frequencies: no free coordinate of {model.name!r} carries mass")
        T = U[:, massive]
        S = U[:, ~massive]
        Kss = S.T @ Kr @ S
        Kms = T.T @ Kr @ S
        Kc = T.T @ Kr @ T - Kms @ np.linalg.solve(Kss, Kms.T)
        Mr_c, Cr_c = T.T @ Mr @ T, T.T @ Cr @ T
        back = T - S @ np.linalg.solve(Kss, Kms.T)
        msg = f"{int(np.sum(~massive))} massless free direction(s) condensed out"
    else:
        Kc, Mr_c, Cr_c, back = Kr, Mr, Cr, np.eye(f)
    n = Kc.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(Mr_c, Kc), -np.linalg.solve(Mr_c, Cr_c)]])
    s, V = scipy.linalg.eig(A)
    freqs, zetas, shapes, taus, utaus = [], [], [], [], []
    tol = 1e-9 * max(1.0, float(np.max(np.abs(s))))
    for k in range(len(s)):
        sk = s[k]
        if abs(sk.imag) > tol:
            if sk.imag < 0:
                continue
            wn = abs(sk)
            freqs.append(wn / (2 * np.pi))
            zetas.append(-sk.real / wn)
            y = back @ V[:n, k]
            shape = N @ y
            shape = np.real(shape * np.exp(-1j * np.angle(shape[np.argmax(np.abs(shape))])))
            shapes.append(shape / np.max(np.abs(shape)))
        elif sk.real < -tol:
            taus.append(1.0 / abs(sk.real))
        elif sk.real > tol:
            utaus.append(1.0 / sk.real)
    order = np.argsort(freqs)
    status = SolverStatus.CONVERGED
    if utaus:
        msg = (msg + "; " if msg else "") + "unstable equilibrium: growing motions present"
    return finish(np.array(freqs)[order], np.array(zetas)[order],
                  np.array(shapes).reshape(len(freqs), model.nv)[order], np.array(sorted(taus)),
                  np.array(sorted(utaus)), Mr, Kr, Cr, N, status, msg)


__all__ = ["ModesResult", "natural_frequencies"]
