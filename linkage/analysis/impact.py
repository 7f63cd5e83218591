"""Classical impact (seed 000 section 3.4): impulse-momentum with the constraints, geometry
frozen, finite forces carrying no impulse.

M (v+ - v-) = J_P^T P + Phi_q^T Lambda,  Phi_q v+ = -e Phi_q v- on the rows of the pairs given
restitution (``restitution_pairs``), Phi_q v+ = 0 on every other constraint row.
(Solved by the null-space method of :func:`linkage.analysis.simulate.solve_constrained`, which
handles redundant rows and massless contact-parameter coordinates; Pinocchio's
``impulseDynamics`` would need a regular mass matrix.)
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..compiled import Data, Model, workspace
from ..constraints import constraints_with_modes
from ..exceptions import ConvergenceError, ModelError, SingularConfigurationError
from ..results import SolverStatus, StatusMixin, freeze_arrays

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Impulse:
    """External impulse [N s] (world axes) applied at ``point`` (a named point)."""

    point: str
    impulse: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class ImpactResult(StatusMixin):
    """v_plus / delta_v (nv,); constraint_impulses (m,) [N s | N m s] per closure row (of the
    contact mode the impact ends in); contact_impulses: pair -> normal impulse [N s] (compressive
    positive; 0 for a released pair); released: the unilateral pairs that the impact opened (their
    impulse would have pulled); residual: max |Phi_q v+ - target|; status."""

    failure_error: ClassVar[type[ConvergenceError]] = SingularConfigurationError

    v_plus: FloatArray
    delta_v: FloatArray
    constraint_impulses: FloatArray
    contact_impulses: Mapping[str, float]
    residual: float
    status: SolverStatus
    message: str = ""
    released: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        freeze_arrays(self, "v_plus", "delta_v", "constraint_impulses")


def _impact_solve(model: Model, q: FloatArray, v_minus: FloatArray, impulses: Sequence[Impulse] | None,
                  restitution: float, released: frozenset[str] = frozenset(),
                  restitution_pairs: set[str] | frozenset[str] | None = None, data: Data | None = None
                  ) -> tuple[FloatArray, FloatArray, float]:
    from .simulate import solve_constrained
    data = workspace(model, data)
    M = model.tree.mass_matrix(q, data.pin)
    _, J, _ = constraints_with_modes(model, q, None, released, data)
    P_gen = np.zeros(model.nv)
    if impulses:
        frames = [model.frame_of_point(i.point) for i in impulses]
        _, _, Jp = model.tree.frame_jacobians(q, frames, data.pin)
        for k, imp in enumerate(impulses):
            P_gen += Jp[k, :3].T @ np.asarray(imp.impulse, dtype=float)
    target = np.zeros(J.shape[0])
    if restitution_pairs:
        row = sum(r.type.constraint_rows for r in model.cut_records)
        for rec in model.pair_records:
            n = rec.pair.n_rows - (1 if rec.name in released else 0)
            if rec.name in restitution_pairs and rec.name not in released:
                target[row:row + n] = -restitution * (J[row:row + n] @ v_minus)
            row += n
    # unknown dv: M dv = P + J^T Lambda, J dv = target - J v-
    dv, lam = solve_constrained(M, P_gen, J, target - J @ v_minus)
    v_plus = v_minus + dv
    res = float(np.max(np.abs(J @ v_plus - target))) if J.shape[0] else 0.0
    return v_plus, lam, res


def impact(model: Model, q: FloatArray, v_minus: FloatArray, impulses: Sequence[Impulse] = (), *,
           restitution: float = 0.0, restitution_pairs: Sequence[str] = (), unilateral: Sequence[str] = (),
           data: Data | None = None) -> ImpactResult:
    """Velocity jumps and constraint impulses for external ``impulses`` at the configuration q
    (nq,) with pre-impact velocity ``v_minus`` (nv,). Higher pairs named in
    ``restitution_pairs`` rebound with coefficient ``restitution`` (their approach velocity
    -e times the pre-impact one); all other constraints keep their rows satisfied.

    Pairs named in ``unilateral`` can only push: when one's impulse comes out tensile, the most
    tensile such pair is released (its contact opens: no impulse, free to separate) and the
    impact solved again, until every remaining unilateral impulse is compressive. For one
    unilateral pair this is the exact unilateral impact (a tensile bilateral impulse means the
    free motion separates); for several it is an active-set approximation. Without
    ``unilateral`` every pair is held bilateral (classical impact theory, seed 000 eq 3.49).

    Raises
    ------
    ModelError
        Restitution outside [0, 1], or an unknown pair.
    """
    q = model.check_configuration(q)
    vm = model.check_velocity(v_minus, "v_minus")
    if not 0.0 <= restitution <= 1.0:
        raise ModelError(f"restitution must lie in [0, 1], got {restitution!r}")
    names = {p.name for p in model.pair_records}
    for n in (*restitution_pairs, *unilateral):
        if n not in names:
            raise ModelError(f"unknown higher pair {n!r}; known: {sorted(names)}")
    data = workspace(model, data)
    from .simulate import contact_normal_forces
    released: frozenset[str] = frozenset()
    while True:
        v_plus, lam, res = _impact_solve(model, q, vm, impulses, restitution, released,
                                         set(restitution_pairs) - released, data)
        contacts = contact_normal_forces(model, q, lam, released, data)
        scale = max([1e-12] + [abs(x) for x in contacts.values()])
        pulling = [n for n in unilateral if n not in released and contacts[n] < -1e-12 * scale]
        if not pulling:
            break
        released = released | {min(pulling, key=lambda n: contacts[n])}
    return ImpactResult(v_plus, v_plus - vm, lam, contacts, res, SolverStatus.CONVERGED,
                        released=tuple(sorted(released)))


__all__ = ["Impulse", "ImpactResult", "impact"]
