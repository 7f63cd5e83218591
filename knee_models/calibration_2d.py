"""The cruciate calibration of :data:`knee_models.engin_2d.ENGIN_TUMER_1993` (seed 000 section 3.3):
our documented, rerunnable reading of "coordinates of insertions and origins of the cruciate
ligaments are modified by monitoring the way in which they cross each other and the relation of
the crossing point to the tibio-femoral contact point".

Reading (the observations of the seed's ref. 19 are not printed): the cruciate crossing point,
the instant centre of the cruciate four-bar, should lie on the common normal at the contact point
(where the instant centre of a rigid contact lies). Unknowns: antero-posterior shifts of the four
cruciate points of the section 1.4 lines (ACL / PCL, femur x / tibia u) on a grid. Target: least
rms distance of the crossing point from the contact normal along the reference path, subject to
the ACL being longer at 0 than at 55 deg (seed 001: it lengthens on extension) and, with
``require_pcl_shortening``, the PCL shorter (seed 001). Reference path: the set's own passive
path (the least-energy contact of the unloaded tibia at each flexion,
:func:`knee_models.laxity.passive_path`). Since that path moves with the shifts, the calibration
is iterated: path of the current set -> best shifts -> path of the shifted set, until the shifts
repeat (a fixed point) or a cycle is found (reported).

Along the passive (rollback) path no shift within +-8 mm makes the straight-line PCL shorten on
extension (the closest still lengthens by 3.3 mm from 55 to 0 deg), so the PCL condition is off by
default: the calibration keeps the seed's own criterion (the crossing point) and the ACL
condition, and the PCL's lengthening is reported as a finding not reproduced.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

import linkage as lk
from linkage.results import StatusMixin

from .engin_2d import (SCHUTTE_2D_LIGAMENTS, CalibrationRecord, LigamentData, LigamentSetup, contact_configuration,
                       femur_point_world, laxity_knee, shifted_ligaments, tibia_point_world, TIBIA_CURVE)

FloatArray = NDArray[np.float64]

CALIBRATION_FLEXIONS_DEG = tuple(float(a) for a in range(0, 56, 5))
CALIBRATION_GRID_M = tuple(round(-0.008 + 0.002 * i, 6) for i in range(9))
SHIFT_KEYS = ("ACL_femur", "ACL_tibia", "PCL_femur", "PCL_tibia")


def _uncalibrated_setup(ligaments: Sequence[LigamentData]) -> LigamentSetup:
    return LigamentSetup("calibration", "wismans", tuple(ligaments), "cruciate calibration candidate", None,
                         "least-energy state")


def passive_contact_path(ligaments: Sequence[LigamentData], flexions_deg: Sequence[float]) -> FloatArray:
    """Tibial contact abscissae (n,) [m] of the Wismans set with these ligaments on its passive
    path at ``flexions_deg``.

    Raises
    ------
    linkage.ConvergenceError
        A passive state is not found.
    """
    from .laxity import passive_path
    pp = passive_path(laxity_knee(_uncalibrated_setup(ligaments)), flexions_deg)
    pp.raise_if_failed()
    return np.array(pp.contact_coordinates_m["tibial_contact_u"])


def _path_frames(flexions_deg: Sequence[float], path_u_m: Sequence[float] | FloatArray
                 ) -> list[tuple[float, float, float, FloatArray, FloatArray]]:
    """Per path point: theta [rad], tibial origin (x0, y0) [m], contact point C (3,) [m] and unit
    contact tangent (3,)."""
    out = []
    for a, uc in zip(flexions_deg, path_u_m):
        th = -math.radians(a)
        _, x0, y0 = contact_configuration(th, float(uc))
        gu, gp, _, _ = TIBIA_CURVE.derivatives(float(uc))
        C = tibia_point_world((float(uc), gu), x0, y0, th)
        t = np.array([math.cos(th) - math.sin(th) * gp, math.sin(th) + math.cos(th) * gp, 0.0])
        out.append((th, x0, y0, C, t / np.linalg.norm(t)))
    return out


def _offsets(ligaments: Sequence[LigamentData], frames: Sequence[tuple[float, float, float, FloatArray, FloatArray]]
             ) -> tuple[FloatArray, FloatArray, FloatArray]:
    by = {L.name: L for L in ligaments}
    A, P = by["ACL"], by["PCL"]
    d, la, lp = [], [], []
    af, pf = femur_point_world(A.femur_xy), femur_point_world(P.femur_xy)
    for th, x0, y0, C, t in frames:
        at, pt = tibia_point_world(A.tibia_uv, x0, y0, th), tibia_point_world(P.tibia_uv, x0, y0, th)
        d1, d2 = at - af, pt - pf
        s = np.linalg.solve(np.array([[d1[0], -d2[0]], [d1[1], -d2[1]]]), (pf - af)[:2])
        d.append(float((af + s[0] * d1 - C) @ t))
        la.append(float(np.linalg.norm(d1)))
        lp.append(float(np.linalg.norm(d2)))
    return np.array(d), np.array(la), np.array(lp)


def cruciate_crossing_offsets(ligaments: Sequence[LigamentData], flexions_deg: Sequence[float],
                              path_u_m: Sequence[float] | FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Along the path (tibial contact ``path_u_m`` [m] at ``flexions_deg`` [deg]): the signed
    distance [m] of the ACL-PCL crossing point from the common contact normal (positive anterior,
    along the contact tangent), and the ACL and PCL lengths [m]."""
    return _offsets(ligaments, _path_frames(flexions_deg, path_u_m))


def grid_search(ligaments: Sequence[LigamentData], flexions_deg: Sequence[float], path_u_m: Sequence[float] | FloatArray,
                grid_m: Sequence[float], *, require_pcl_shortening: bool = False) -> tuple[float, dict[str, float]] | None:
    """The grid point of least rms crossing offset along the path, among those whose ACL is longer
    at the first than at the last flexion (and, if required, whose PCL is shorter); None if no
    grid point qualifies. Returns (objective [m], shifts [m])."""
    best: tuple[float, dict[str, float]] | None = None
    frames = _path_frames(flexions_deg, path_u_m)
    for combo in itertools.product(grid_m, repeat=4):
        sh = dict(zip(SHIFT_KEYS, (float(c) for c in combo)))
        d, la, lp = _offsets(shifted_ligaments(ligaments, sh), frames)
        if not la[0] > la[-1] or (require_pcl_shortening and not lp[0] < lp[-1]):
            continue
        J = float(np.sqrt(np.mean(d ** 2)))
        if best is None or J < best[0] - 1e-15:
            best = (J, sh)
    return best


@dataclass(frozen=True, slots=True)
class CalibrationRun(StatusMixin):
    """The iterated calibration: ``record`` (the last shifts, their objective along the last path);
    ``iterations`` (path -> shifts rounds); ``history``: the shifts of each round; ``path_u_m``:
    the last reference path [m] at ``flexions_deg``; ``status``: CONVERGED at a fixed point,
    MAX_ITER if the shifts cycle or do not repeat within the rounds."""

    record: CalibrationRecord
    iterations: int
    history: tuple[Mapping[str, float], ...]
    flexions_deg: tuple[float, ...]
    path_u_m: FloatArray
    status: lk.SolverStatus
    message: str = ""


def calibrate_cruciates(ligaments: Sequence[LigamentData] = SCHUTTE_2D_LIGAMENTS, *,
                        grid_m: Sequence[float] = CALIBRATION_GRID_M,
                        flexions_deg: Sequence[float] = CALIBRATION_FLEXIONS_DEG,
                        start_shifts_m: Mapping[str, float] | None = None, max_rounds: int = 6,
                        require_pcl_shortening: bool = False) -> CalibrationRun:
    """Run the calibration of the module docstring from the section 1.4 ligaments (shifted by
    ``start_shifts_m`` for the first path), iterating path and shifts up to ``max_rounds``.

    Raises
    ------
    linkage.ModelError
        No grid point satisfies the length-change constraints.
    linkage.ConvergenceError
        A passive path is not found.
    """
    shifts = dict(start_shifts_m or {})
    history: list[dict[str, float]] = []
    path = passive_contact_path(shifted_ligaments(ligaments, shifts), flexions_deg)
    before = float(np.sqrt(np.mean(cruciate_crossing_offsets(ligaments, flexions_deg, path)[0] ** 2)))
    status, message = lk.SolverStatus.MAX_ITER, f"no fixed point within {max_rounds} rounds"
    best: tuple[float, dict[str, float]] | None = None
    for _ in range(max_rounds):
        best = grid_search(ligaments, flexions_deg, path, grid_m, require_pcl_shortening=require_pcl_shortening)
        if best is None:
            raise lk.ModelError("cruciate calibration: no grid point satisfies the length-change constraints")
        history.append(best[1])
        if best[1] == shifts:
            status, message = lk.SolverStatus.CONVERGED, f"fixed point after {len(history)} rounds"
            break
        if best[1] in history[:-1]:
            status, message = lk.SolverStatus.MAX_ITER, "the shifts cycle between rounds"
            break
        shifts = best[1]
        path = passive_contact_path(shifted_ligaments(ligaments, shifts), flexions_deg)
    assert best is not None
    record = CalibrationRecord(
        method=f"grid search over AP shifts of the 4 cruciate points ({1e3 * min(grid_m):g}..{1e3 * max(grid_m):g} mm)",
        target=("cruciate crossing point on the common contact normal (least rms distance); ACL longer at 0 "
                "than at 55 deg" + ("; PCL shorter" if require_pcl_shortening else "")),
        path="the set's own passive (least-energy) path, iterated to a fixed point",
        shifts_m=dict(best[1]), objective_before_m=before, objective_after_m=best[0])
    return CalibrationRun(record, len(history), tuple(history), tuple(float(a) for a in flexions_deg), path, status,
                          message)


def calibrated_setup(base: LigamentSetup, record: CalibrationRecord) -> LigamentSetup:
    """``base`` with the calibration's shifts applied to its cruciates."""
    return replace(base, ligaments=shifted_ligaments(base.ligaments, record.shifts_m), calibration=record)


__all__ = ["CALIBRATION_FLEXIONS_DEG", "CALIBRATION_GRID_M", "SHIFT_KEYS", "passive_contact_path",
           "cruciate_crossing_offsets", "grid_search", "CalibrationRun", "calibrate_cruciates", "calibrated_setup"]
