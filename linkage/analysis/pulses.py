"""Finite-duration impulses as simulations, against classical impact theory (seed 000 section 3.4,
Figs 3.11-3.13).

Classical impact theory assumes that geometry does not change during the impact and that finite
forces (weights, springs, ligaments) carry no impulse. The exact answer is a simulation with a
short pulse of the same impulse; :func:`impulse_duration_sweep` runs one simulation per pulse
duration and reports, beside each, the classical result of :func:`linkage.impact`, so that the
classical result is seen as the limit as the duration goes to zero.

Sampling of the pulse. A rectangular pulse has jumps that a fixed-step integrator samples
unevenly when they fall on a sample time. Here every duration is run with the largest step
``h <= dt`` that divides it (``N = ceil(duration / dt)`` steps of pulse), and the pulse starts
a quarter step into the run (``start = h / 4``): both jumps then fall between the times at
which Euler and Newmark (whole steps) and RK4 (half steps) sample the loads, and all of them
apply exactly the requested impulse ``N h F`` (RK4: 5/6 of the first step, 1/6 of step N).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..compiled import Model, compile_linkage
from ..constraints import joint_values
from ..exceptions import ModelError
from ..model import Linkage, LinkageBuilder
from ..results import SolverStatus, StatusMixin, freeze_arrays
from ..timeloads import RectangularPulse, TimeForce
from .impact import ImpactResult, Impulse, impact
from .simulate import SimulationOptions, simulate

FloatArray = NDArray[np.float64]

#: Name of the pulse load added to the linkage for each run.
PULSE_NAME = "_impulse_pulse"


@dataclass(frozen=True, slots=True)
class PulseRun(StatusMixin):
    """One pulse duration of :func:`impulse_duration_sweep`.

    Attributes
    ----------
    duration_s : float
        Pulse duration [s].
    dt_s : float
        Step used [s] (the largest step <= the requested dt that divides the duration).
    pulse_start_s, pulse_end_s : float
        Where the pulse acts [s] (start = dt_s / 4, see the module docstring).
    t_after_pulse_s : float
        First output time after the pulse [s] (= pulse_end_s + 3 dt_s / 4).
    force_N : float
        Pulse amplitude [N] (impulse / duration).
    contact_impulse_Ns : float or None
        Integral (trapezoid) of the contact's normal force [N s] (compressive positive) from 0 to
        ``t_after_pulse_s``: the contact impulse of the impact (seed 000's S_N). It includes
        the impulse of the finite forces during the pulse (e.g. the weight carried), which
        classical theory neglects. None when no contact is analysed.
    contact_impulse_run_Ns : float or None
        The same integral over the whole run [N s].
    peak_contact_force_N : float or None
        Largest normal contact force over the run [N] (compressive positive).
    min_contact_force_N : float or None
        Least normal contact force recorded over the run [N] (negative: the contact pulled, which a
        bilateral run allows; a unilateral contact is 0 while open, and at a release instant the
        sample records the force that opened it, within the run's ``release_force`` band).
    contact_open_s : float or None
        Time [s] the contact spent open during the run (unilateral contacts; 0 if it never opened).
    v_after : ndarray, shape (nv,)
        Velocity at ``t_after_pulse_s`` (tangent coordinates, SI).
    velocity_error : float
        max |v_after - classical v_plus| [rad/s | m/s].
    position_change : mapping joint -> ndarray (dof,)
        Joint values at the end of the run minus at the start [rad | m].
    position_change_pulse : mapping joint -> ndarray (dof,)
        The same at ``t_after_pulse_s`` (zero in the classical limit).
    steps : int
    wall_time_s : float
    status : SolverStatus
    message : str
    """

    duration_s: float
    dt_s: float
    pulse_start_s: float
    pulse_end_s: float
    t_after_pulse_s: float
    force_N: float
    contact_impulse_Ns: float | None
    contact_impulse_run_Ns: float | None
    peak_contact_force_N: float | None
    v_after: FloatArray
    velocity_error: float
    position_change: Mapping[str, FloatArray]
    position_change_pulse: Mapping[str, FloatArray]
    steps: int
    wall_time_s: float
    status: SolverStatus
    message: str = ""
    min_contact_force_N: float | None = None
    contact_open_s: float | None = None

    def __post_init__(self) -> None:
        freeze_arrays(self, "v_after")
        for table in (self.position_change, self.position_change_pulse):
            for arr in table.values():
                arr.setflags(write=False)

    def as_dict(self) -> dict[str, Any]:
        """JSON-serialisable (SI units)."""
        return {
            "duration_s": self.duration_s, "dt_s": self.dt_s, "pulse_start_s": self.pulse_start_s,
            "pulse_end_s": self.pulse_end_s, "t_after_pulse_s": self.t_after_pulse_s,
            "force_N": self.force_N, "contact_impulse_Ns": self.contact_impulse_Ns,
            "contact_impulse_run_Ns": self.contact_impulse_run_Ns,
            "peak_contact_force_N": self.peak_contact_force_N, "min_contact_force_N": self.min_contact_force_N,
            "contact_open_s": self.contact_open_s, "v_after": self.v_after.tolist(),
            "velocity_error": self.velocity_error,
            "position_change": {k: v.tolist() for k, v in self.position_change.items()},
            "position_change_pulse": {k: v.tolist() for k, v in self.position_change_pulse.items()},
            "steps": self.steps, "wall_time_s": self.wall_time_s, "status": self.status.value,
            "message": self.message,
        }


@dataclass(frozen=True, slots=True)
class PulseSweepResult(StatusMixin):
    """Result of :func:`impulse_duration_sweep`.

    Attributes
    ----------
    point : str
    impulse_Ns : ndarray, shape (3,)
        The external impulse vector [N s] (world axes).
    contact : str or None
        The higher pair analysed.
    runs : tuple of PulseRun
        One per duration, in the order given.
    classical : ImpactResult
        :func:`linkage.impact` with the same impulse at the start state (the pairs that the runs
        treat as unilateral are unilateral there too: a tensile impulse releases them).
    classical_contact_impulse_Ns : float or None
        The classical contact impulse of ``contact`` [N s] (compressive positive).
    durations_s, contact_impulse_Ns, peak_contact_force_N, velocity_error : ndarray (n,)
        Columns of ``runs`` (NaN-free; contact columns are empty when ``contact`` is None).
    contact_impulse_error : ndarray (n,)
        |contact impulse - classical| [N s] (empty when ``contact`` is None).
    status : SolverStatus
        CONVERGED when every run completed.
    message : str
    """

    point: str
    impulse_Ns: FloatArray
    contact: str | None
    runs: tuple[PulseRun, ...]
    classical: ImpactResult
    classical_contact_impulse_Ns: float | None
    durations_s: FloatArray
    contact_impulse_Ns: FloatArray
    peak_contact_force_N: FloatArray
    velocity_error: FloatArray
    contact_impulse_error: FloatArray
    status: SolverStatus
    message: str = ""

    def __post_init__(self) -> None:
        freeze_arrays(self, "impulse_Ns", "durations_s", "contact_impulse_Ns", "peak_contact_force_N",
                      "velocity_error", "contact_impulse_error")

    def as_dict(self) -> dict[str, Any]:
        """JSON-serialisable (SI units)."""
        c = self.classical
        return {
            "point": self.point, "impulse_Ns": self.impulse_Ns.tolist(), "contact": self.contact,
            "status": self.status.value, "message": self.message,
            "classical": {"v_plus": c.v_plus.tolist(), "delta_v": c.delta_v.tolist(),
                          "contact_impulses": {k: float(v) for k, v in c.contact_impulses.items()},
                          "contact_impulse_Ns": self.classical_contact_impulse_Ns,
                          "residual": c.residual, "status": c.status.value},
            "durations_s": self.durations_s.tolist(),
            "contact_impulse_Ns": self.contact_impulse_Ns.tolist(),
            "contact_impulse_error": self.contact_impulse_error.tolist(),
            "peak_contact_force_N": self.peak_contact_force_N.tolist(),
            "velocity_error": self.velocity_error.tolist(),
            "runs": [r.as_dict() for r in self.runs],
        }


def _trapezoid(y: FloatArray, t: FloatArray) -> float:
    if y.size < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _open_time(events: Sequence[Any], t_end: float) -> float:
    """Total time [s] between each 'release' and the next 'engage' (or ``t_end``)."""
    total, t_open = 0.0, None
    for e in events:
        if e.kind == "release" and t_open is None:
            t_open = e.t
        elif e.kind == "engage" and t_open is not None:
            total += e.t - t_open
            t_open = None
    return total + (t_end - t_open if t_open is not None else 0.0)


def impulse_duration_sweep(linkage: Linkage | Model, q0: ArrayLike, v0: ArrayLike | None, *, point: str,
                           direction: ArrayLike, impulse_Ns: float, durations_s: Sequence[float],
                           t_after_s: float, dt: float, contact: str | None = None,
                           options: SimulationOptions | None = None) -> PulseSweepResult:
    """Run one simulation per pulse duration with a rectangular pulse of impulse ``impulse_Ns``
    at ``point``, and compare with classical impact theory.

    Each run adds ``TimeForce(PULSE_NAME, point, RectangularPulse(impulse_Ns / duration,
    duration, start=h / 4), direction, frame="world")`` to a copy of the linkage and simulates
    from (q0, v0) over start + duration + ``t_after_s`` (rounded up to whole steps h; h is the
    largest step <= ``dt`` dividing the duration: see the module docstring).

    Parameters
    ----------
    linkage : Linkage or Model
        The mechanism (a Model stands for its ``.linkage``); it is not modified.
    q0 : ndarray, shape (nq,)
        Start configuration (closed).
    v0 : ndarray, shape (nv,) or None
        Start velocity (None: rest).
    point : str
        Named point where the impulse acts.
    direction : array, shape (3,)
        Direction of the impulse in world axes (normalised here).
    impulse_Ns : float
        Magnitude of the impulse [N s].
    durations_s : sequence of float
        Pulse durations [s], each positive.
    t_after_s : float
        Time simulated after the pulse [s] (>= 0).
    dt : float
        Largest time step [s].
    contact : str, optional
        Higher pair whose contact impulse and peak force are reported. Default: the linkage's
        only higher pair if it has exactly one, else none.
    options : SimulationOptions, optional
        Method and integrator (default ``SimulationOptions()``); ``output_every`` is forced to 1.

    Returns
    -------
    PulseSweepResult

    Raises
    ------
    ModelError
        Unknown point or contact, non-positive duration / dt / impulse direction, negative
        ``t_after_s``, no durations.
    """
    lk = linkage.linkage if isinstance(linkage, Model) else linkage
    base = linkage if isinstance(linkage, Model) else compile_linkage(lk)
    d = np.asarray(direction, dtype=float).reshape(-1)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0.0:
        raise ModelError(f"impulse_duration_sweep: direction must be a non-zero 3-vector, got {direction!r}")
    d = d / np.linalg.norm(d)
    if not math.isfinite(impulse_Ns):
        raise ModelError(f"impulse_duration_sweep: impulse must be finite, got {impulse_Ns!r}")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ModelError(f"impulse_duration_sweep: dt must be positive, got {dt!r}")
    if not (math.isfinite(t_after_s) and t_after_s >= 0.0):
        raise ModelError(f"impulse_duration_sweep: t_after_s must be >= 0, got {t_after_s!r}")
    durations = [float(x) for x in durations_s]
    if not durations or any(not (math.isfinite(x) and x > 0.0) for x in durations):
        raise ModelError(f"impulse_duration_sweep: durations must be positive, got {list(durations_s)!r}")
    base.frame_of_point(point)                      # raises ModelError for an unknown point
    pairs = [p.name for p in base.pair_records]
    if contact is None:
        contact = pairs[0] if len(pairs) == 1 else None
    elif contact not in pairs:
        raise ModelError(f"unknown higher pair {contact!r}; known: {pairs}")
    q_start = base.check_configuration(np.asarray(q0, dtype=float), "q0")
    v_start = np.zeros(base.nv) if v0 is None else base.check_velocity(np.asarray(v0, dtype=float), "v0")
    P = impulse_Ns * d
    opts = dataclasses.replace(options or SimulationOptions(), output_every=1)
    # the classical limit of the runs: unilateral pairs of the runs are unilateral here too
    classical = impact(base, q_start, v_start, [Impulse(point, (float(P[0]), float(P[1]), float(P[2])))],
                       unilateral=tuple(opts.unilateral))
    c_classical = float(classical.contact_impulses[contact]) if contact is not None else None
    joints0 = joint_values(base, q_start)
    runs: list[PulseRun] = []
    for D in durations:
        n_pulse = max(1, math.ceil(D / dt - 1e-9))
        h = D / n_pulse
        start = 0.25 * h
        n_after = math.ceil(t_after_s / h - 1e-9)
        n_total = n_pulse + 1 + n_after
        b = LinkageBuilder.from_linkage(lk)
        b.add_element(TimeForce(PULSE_NAME, point, RectangularPulse(impulse_Ns / D, D, start),
                                (float(d[0]), float(d[1]), float(d[2])), frame="world"))
        model = compile_linkage(b.build())
        res = simulate(model, q_start, v_start, n_total * h, h, opts)
        k_p = min(n_pulse + 1, len(res.t) - 1)
        jv_p = joint_values(model, res.q[k_p])
        jv_e = joint_values(model, res.q[-1])
        if contact is not None:
            f = np.asarray(res.contact_forces[contact])
            c_imp: float | None = _trapezoid(f[:k_p + 1], res.t[:k_p + 1])
            c_run: float | None = _trapezoid(f, res.t)
            peak: float | None = float(np.max(f))
            least: float | None = float(np.min(f))
            opened: float | None = _open_time([e for e in res.events if e.pair == contact], float(res.t[-1]))
        else:
            c_imp = c_run = peak = least = opened = None
        runs.append(PulseRun(
            D, h, start, start + D, float(res.t[k_p]), impulse_Ns / D, c_imp, c_run, peak,
            np.array(res.v[k_p]), float(np.max(np.abs(res.v[k_p] - classical.v_plus))),
            {n: np.atleast_1d(jv_e[n] - joints0[n]).astype(float) for n in joints0},
            {n: np.atleast_1d(jv_p[n] - joints0[n]).astype(float) for n in joints0},
            res.steps, res.wall_time_s, res.status, res.message, least, opened))
    failed = [r for r in runs if not r.converged]
    status = failed[0].status if failed else SolverStatus.CONVERGED
    msg = (f"run of duration {failed[0].duration_s:.4g} s failed: {failed[0].message}" if failed
           else f"{len(runs)} pulse durations simulated")
    has_c = contact is not None
    ci = np.array([r.contact_impulse_Ns for r in runs], dtype=float) if has_c else np.zeros(0)
    pk = np.array([r.peak_contact_force_N for r in runs], dtype=float) if has_c else np.zeros(0)
    err = np.abs(ci - c_classical) if c_classical is not None else np.zeros(0)
    return PulseSweepResult(point, P, contact, tuple(runs), classical, c_classical, np.array(durations),
                            ci, pk, np.array([r.velocity_error for r in runs]), err, status, msg)


__all__ = ["PULSE_NAME", "PulseRun", "PulseSweepResult", "impulse_duration_sweep"]
