"""Gait data: OpenSim / CSV table readers, the bundled default trial, spline smoothing.

The bundled trial (``lowerlimb/data/gait/``, see its ``ATTRIBUTION.md``) is the OpenSim example
subject01, walking trial walk1 (CC BY 3.0), trimmed to one right-leg stance (0.55-1.50 s).
Lab frame of the trial: X forward, Y up, Z right (OpenSim ground).
"""
from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Final, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import make_smoothing_spline

from linkage.exceptions import DataError

__all__ = [
    "TimeSeriesTable", "GaitTrial", "SmoothedSignal", "StanceWindow",
    "read_opensim_table", "read_csv_table", "load_default_trial",
    "load_reference_inverse_dynamics", "find_stance", "smooth_and_differentiate",
]

DEFAULT_STANCE_THRESHOLD_N: Final = 20.0
_TRANSLATION_SUFFIXES: Final = ("_tx", "_ty", "_tz")
# right-leg and pelvis coordinates of the gait2392 / gait2354 coordinate set
_TRIAL_COORDINATES: Final = (
    "pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
    "hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
    "subtalar_angle_r", "mtp_angle_r",
)
# subject01 of the OpenSim example (README of the shared data: scale setup of gait2392)
_SUBJECT01_MASS_KG: Final = 72.6
_SUBJECT01_HEIGHT_M: Final = 1.803

PathLike = str | os.PathLike[str]


def _freeze(a: ArrayLike) -> NDArray[np.float64]:
    out = np.array(a, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, slots=True)
class TimeSeriesTable:
    """A table of samples against time, as read from a .mot/.sto/.csv file.

    Attributes
    ----------
    time_s : ndarray, shape (n,) [s]
        Strictly increasing.
    column_names : tuple of str, length m
        Data columns (the time column is not included).
    values : ndarray, shape (n, m)
        Units as in the file, except angular columns converted when ``to_radians`` was asked.
    in_degrees : bool
        True when angular columns are still in degrees.
    metadata : mapping of str to str
        Header ``key=value`` pairs, the title line (``"name"``), the source path and, after a
        conversion, ``"converted_to_radians"`` (comma-separated column names).
    """

    time_s: NDArray[np.float64]
    column_names: tuple[str, ...]
    values: NDArray[np.float64]
    in_degrees: bool
    metadata: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        if self.time_s.ndim != 1 or self.values.shape != (self.time_s.size, len(self.column_names)):
            raise DataError(f"values has shape {self.values.shape}, expected "
                            f"({self.time_s.size}, {len(self.column_names)})")
        if not np.all(np.isfinite(self.time_s)) or not np.all(np.isfinite(self.values)):
            raise DataError("time series contains NaN or infinite values")
        if self.time_s.size > 1 and np.any(np.diff(self.time_s) <= 0.0):
            k = int(np.flatnonzero(np.diff(self.time_s) <= 0.0)[0])
            raise DataError(f"time is not strictly increasing at sample {k + 1} "
                            f"({self.time_s[k]} -> {self.time_s[k + 1]} s)")
        self.time_s.setflags(write=False)
        self.values.setflags(write=False)

    def column(self, name: str) -> NDArray[np.float64]:
        """Samples of column ``name``, shape (n,); raises DataError listing the known columns."""
        return self.values[:, self._index(name)]

    def columns(self, names: Sequence[str]) -> NDArray[np.float64]:
        """Samples of several columns, shape (n, len(names)); raises DataError on unknown names."""
        return self.values[:, [self._index(n) for n in names]]

    def between(self, t_start_s: float, t_end_s: float) -> "TimeSeriesTable":
        """The rows with ``t_start_s <= time_s <= t_end_s`` [s]."""
        sel = (self.time_s >= t_start_s) & (self.time_s <= t_end_s)
        return TimeSeriesTable(self.time_s[sel], self.column_names, self.values[sel],
                               self.in_degrees, self.metadata)

    def _index(self, name: str) -> int:
        try:
            return self.column_names.index(name)
        except ValueError:
            raise DataError(f"unknown column {name!r}; known: {list(self.column_names)}") from None


def _default_angular(names: Sequence[str]) -> list[str]:
    """Angular columns of an OpenSim coordinate table: all but the ``*_tx/_ty/_tz`` ones."""
    bad = [n for n in names if any(w in n for w in ("force", "torque", "moment"))]
    if bad:
        raise DataError(f"cannot tell angles from other quantities in columns {bad}; "
                        "pass angular_columns explicitly")
    return [n for n in names if not n.endswith(_TRANSLATION_SUFFIXES)]


def _to_radians(values: NDArray[np.float64], names: tuple[str, ...],
                angular: Sequence[str]) -> NDArray[np.float64]:
    out = np.array(values)
    for a in angular:
        if a not in names:
            raise DataError(f"unknown angular column {a!r}; known: {list(names)}")
        j = names.index(a)
        out[:, j] = np.deg2rad(out[:, j])
    return out


def _parse_rows(rows: Sequence[tuple[int, list[str]]], n_cols: int,
                source: str) -> NDArray[np.float64]:
    data = np.empty((len(rows), n_cols))
    for i, (line, fields) in enumerate(rows):
        if len(fields) != n_cols:
            raise DataError(f"{source}: line {line}: {len(fields)} values, expected {n_cols}")
        try:
            data[i] = [float(f) for f in fields]
        except ValueError as e:
            raise DataError(f"{source}: line {line}: not a number in {fields!r}") from e
        if not np.all(np.isfinite(data[i])):
            raise DataError(f"{source}: line {line}: NaN or infinite value")
    for i in range(1, len(rows)):
        if data[i, 0] <= data[i - 1, 0]:
            raise DataError(f"{source}: line {rows[i][0]}: time {data[i, 0]} does not increase "
                            f"(previous {data[i - 1, 0]})")
    return data


def _finish(data: NDArray[np.float64], names: list[str], in_degrees: bool, to_radians: bool,
            angular_columns: Sequence[str] | None, meta: dict[str, str]) -> TimeSeriesTable:
    cols = tuple(names[1:])
    values = data[:, 1:]
    if to_radians and in_degrees:
        angular = list(angular_columns) if angular_columns is not None else _default_angular(cols)
        values = _to_radians(values, cols, angular)
        meta["converted_to_radians"] = ",".join(angular)
        in_degrees = False
    return TimeSeriesTable(_freeze(data[:, 0]), cols, _freeze(values), in_degrees,
                           MappingProxyType(meta))


def read_opensim_table(path: PathLike, *, to_radians: bool = False,
                       angular_columns: Sequence[str] | None = None) -> TimeSeriesTable:
    """Read an OpenSim ``.mot`` / ``.sto`` file (header ending in ``endheader``).

    The header holds a title line and ``key=value`` lines (``version``, ``nRows``,
    ``nColumns``, ``inDegrees``); then one line of column names whose first is ``time``, then
    tab- or space-separated rows.

    Parameters
    ----------
    path : str or path-like
    to_radians : bool
        If True and the file says ``inDegrees=yes``, convert the angular columns to rad
        (the loader converts; the file is in degrees). Angular columns default to every column
        except ``*_tx``, ``*_ty``, ``*_tz`` (OpenSim coordinate tables); force/torque tables
        need ``angular_columns``.
    angular_columns : sequence of str, optional
        Columns to convert.

    Returns
    -------
    TimeSeriesTable

    Raises
    ------
    DataError
        Missing ``endheader``, malformed header line, ``nRows``/``nColumns`` that disagree with
        the data, first column not ``time``, NaN, non-monotonic time, unknown column; every
        message carries the file name and the line number.
    """
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8", errors="strict").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise DataError(f"cannot read {p}") from e
    src = p.name
    meta: dict[str, str] = {"source": str(p)}
    end = None
    for k, raw in enumerate(lines, start=1):
        s = raw.strip()
        if s.lower() == "endheader":
            end = k
            break
        if not s:
            continue
        if "=" in s:
            key, _, val = s.partition("=")
            if not key.strip() or any(c.isspace() for c in key.strip()):
                raise DataError(f"{src}: line {k}: malformed header line {s!r}")
            meta[key.strip()] = val.strip()
        elif k == 1:
            meta["name"] = s
        elif k > 1 and s.split()[0].lower() == "time":
            raise DataError(f"{src}: line {k}: column names before 'endheader'")
        else:
            meta.setdefault("comments", "")
            meta["comments"] = (meta["comments"] + "\n" + s).strip()
    if end is None:
        raise DataError(f"{src}: line {len(lines)}: no 'endheader' line found")
    if end >= len(lines):
        raise DataError(f"{src}: line {end + 1}: missing column-name line after 'endheader'")
    names = lines[end].split()
    if not names or names[0].lower() != "time":
        raise DataError(f"{src}: line {end + 1}: first column must be 'time', got {names[:1]}")
    if len(set(names)) != len(names):
        raise DataError(f"{src}: line {end + 1}: repeated column names")
    rows = [(k, ln.split()) for k, ln in enumerate(lines[end + 1:], start=end + 2) if ln.strip()]
    if not rows:
        raise DataError(f"{src}: line {end + 2}: no data rows")
    for key, expected in (("nRows", len(rows)), ("nColumns", len(names))):
        if key in meta:
            try:
                declared = int(meta[key])
            except ValueError as e:
                raise DataError(f"{src}: header {key}={meta[key]!r} is not an integer") from e
            if declared != expected:
                raise DataError(f"{src}: header {key}={declared} but the file has {expected}")
    flag = meta.get("inDegrees", "no").strip().lower()
    if flag not in ("yes", "no"):
        raise DataError(f"{src}: header inDegrees={meta['inDegrees']!r}, expected yes or no")
    data = _parse_rows(rows, len(names), src)
    return _finish(data, names, flag == "yes", to_radians, angular_columns, meta)


def read_csv_table(path: PathLike, *, in_degrees: bool = False, to_radians: bool = False,
                   angular_columns: Sequence[str] | None = None) -> TimeSeriesTable:
    """Read a comma-separated table: optional ``#`` comment lines, a header, numeric rows.

    Parameters
    ----------
    path : str or path-like
    in_degrees : bool
        Whether the angular columns of the file are in degrees.
    to_radians : bool
        Convert the angular columns to rad (only when ``in_degrees``).
    angular_columns : sequence of str, optional
        As in :func:`read_opensim_table`.

    Returns
    -------
    TimeSeriesTable
        The first column (``time`` or ``time_s``) is the time [s].

    Raises
    ------
    DataError
        Missing header, first column not time, wrong field count, NaN, non-monotonic time;
        messages carry the line number.
    """
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise DataError(f"cannot read {p}") from e
    src = p.name
    body = [(k, ln) for k, ln in enumerate(lines, start=1)
            if ln.strip() and not ln.lstrip().startswith("#")]
    if not body:
        raise DataError(f"{src}: line {len(lines)}: no header row")
    k0, head = body[0]
    names = [h.strip() for h in next(csv.reader([head]))]
    if names[0].lower() not in ("time", "time_s"):
        raise DataError(f"{src}: line {k0}: first column must be 'time' or 'time_s', got {names[0]!r}")
    rows = [(k, [f.strip() for f in next(csv.reader([ln]))]) for k, ln in body[1:]]
    if not rows:
        raise DataError(f"{src}: line {k0 + 1}: no data rows")
    data = _parse_rows(rows, len(names), src)
    return _finish(data, names, in_degrees, to_radians, angular_columns, {"source": str(p)})


# --------------------------------------------------------------------------------------------
# Stance detection and the default trial
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class StanceWindow:
    """One stance phase found from the vertical ground reaction force.

    Attributes
    ----------
    heel_strike_s, toe_off_s : float [s]
        Upward and downward crossings of ``threshold_N``, linearly interpolated between samples.
    threshold_N : float [N]
    """

    heel_strike_s: float
    toe_off_s: float
    threshold_N: float

    @property
    def duration_s(self) -> float:
        """Stance duration [s]."""
        return self.toe_off_s - self.heel_strike_s


def find_stance(time_s: ArrayLike, vertical_force_N: ArrayLike, *,
                threshold_N: float = DEFAULT_STANCE_THRESHOLD_N) -> StanceWindow:
    """First complete stance (force rising above, then falling below ``threshold_N``).

    Parameters
    ----------
    time_s : array_like, shape (n,) [s]
    vertical_force_N : array_like, shape (n,) [N]
    threshold_N : float [N]
        Default 20 N.

    Returns
    -------
    StanceWindow

    Raises
    ------
    DataError
        Shapes differ, NaN, or no complete stance in the record.
    """
    t = np.asarray(time_s, dtype=np.float64)
    f = np.asarray(vertical_force_N, dtype=np.float64)
    if t.ndim != 1 or t.shape != f.shape:
        raise DataError(f"time and force must be 1-D of equal length, got {t.shape}, {f.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(f))):
        raise DataError("time or force contains NaN")
    above = f > threshold_N
    up = np.flatnonzero(~above[:-1] & above[1:])
    if up.size == 0:
        raise DataError(f"no heel strike: the force never rises above {threshold_N} N")
    i = int(up[0])
    down = np.flatnonzero(above[i + 1:-1] & ~above[i + 2:])
    if down.size == 0:
        raise DataError(f"no toe off after the heel strike at {t[i]:.4f} s")
    j = int(down[0]) + i + 1

    def crossing(k: int) -> float:
        return float(t[k] + (threshold_N - f[k]) * (t[k + 1] - t[k]) / (f[k + 1] - f[k]))

    return StanceWindow(crossing(i), crossing(j), float(threshold_N))


@dataclass(frozen=True, slots=True)
class GaitTrial:
    """A walking trial: right-leg kinematics, right-foot ground reaction, stance window.

    Attributes
    ----------
    name : str
    kinematics_time_s : ndarray, shape (nk,) [s]
    coordinate_names : tuple of str, length nq
        Pelvis pose and right-leg coordinates of the gait2392 set, in file order.
    q : ndarray, shape (nk, nq) [rad | m]
        Angles in rad (converted from the file's degrees), pelvis translations in m.
    grf_time_s : ndarray, shape (ng,) [s]
    grf_force_N : ndarray, shape (ng, 3) [N]
        Force of the ground on the right foot, ground frame (X forward, Y up, Z right).
    cop_m : ndarray, shape (ng, 3) [m]
        Centre of pressure in ground.
    free_moment_Nm : ndarray, shape (ng, 3) [N m]
        Free moment about the centre of pressure, ground frame.
    stance : StanceWindow
        From the right vertical force (``find_stance``, 20 N).
    body_mass_kg, height_m : float [kg], [m]
    source : str
    """

    name: str
    kinematics_time_s: NDArray[np.float64]
    coordinate_names: tuple[str, ...]
    q: NDArray[np.float64]
    grf_time_s: NDArray[np.float64]
    grf_force_N: NDArray[np.float64]
    cop_m: NDArray[np.float64]
    free_moment_Nm: NDArray[np.float64]
    stance: StanceWindow
    body_mass_kg: float
    height_m: float
    source: str

    def __post_init__(self) -> None:
        for a in (self.kinematics_time_s, self.q, self.grf_time_s, self.grf_force_N,
                  self.cop_m, self.free_moment_Nm):
            a.setflags(write=False)

    def coordinate(self, name: str) -> NDArray[np.float64]:
        """Samples of coordinate ``name``, shape (nk,) [rad | m]; DataError lists known names."""
        try:
            return self.q[:, self.coordinate_names.index(name)]
        except ValueError:
            raise DataError(f"unknown coordinate {name!r}; known: {list(self.coordinate_names)}") from None


def _gait_file(name: str) -> Path:
    return Path(str(resources.files("lowerlimb") / "data" / "gait" / name))


def load_default_trial(*, threshold_N: float = DEFAULT_STANCE_THRESHOLD_N) -> GaitTrial:
    """Load the bundled OpenSim subject01 walk1 trial (one right stance, 0.55-1.50 s).

    Kinematics: gait2392 inverse kinematics (60 Hz, angles converted from degrees to rad here).
    Ground reaction: right foot (columns without the ``1_`` prefix, 600 Hz).

    Parameters
    ----------
    threshold_N : float [N]
        Vertical-force threshold for heel strike / toe off (default 20 N).

    Returns
    -------
    GaitTrial

    Raises
    ------
    DataError
        If a bundled file is missing or malformed.
    """
    ik = read_opensim_table(_gait_file("subject01_walk1_ik_gait2392.mot"), to_radians=True)
    grf = read_opensim_table(_gait_file("subject01_walk1_grf.mot"))   # inDegrees ignored: no angles
    force = grf.columns(["ground_force_vx", "ground_force_vy", "ground_force_vz"])
    cop = grf.columns(["ground_force_px", "ground_force_py", "ground_force_pz"])
    moment = grf.columns(["ground_torque_x", "ground_torque_y", "ground_torque_z"])
    stance = find_stance(grf.time_s, force[:, 1], threshold_N=threshold_N)
    names = tuple(c for c in _TRIAL_COORDINATES if c in ik.column_names)
    return GaitTrial(
        name="opensim_subject01_walk1_right_stance", kinematics_time_s=_freeze(ik.time_s),
        coordinate_names=names, q=_freeze(ik.columns(names)), grf_time_s=_freeze(grf.time_s),
        grf_force_N=_freeze(force), cop_m=_freeze(cop), free_moment_Nm=_freeze(moment),
        stance=stance, body_mass_kg=_SUBJECT01_MASS_KG, height_m=_SUBJECT01_HEIGHT_M,
        source="OpenSim example subject01 walk1 (CC BY 3.0), lowerlimb/data/gait/ATTRIBUTION.md")


def load_reference_inverse_dynamics() -> TimeSeriesTable:
    """OpenSim's inverse-dynamics output for the bundled window (Gait2354 model).

    Computed by OpenSim from ``subject01_walk1_ik_gait2354.mot`` (bundled too) with a 6 Hz
    low-pass filter; generalized forces [N m | N], a regression reference.

    Returns
    -------
    TimeSeriesTable

    Raises
    ------
    DataError
        If the bundled file is missing or malformed.
    """
    return read_opensim_table(_gait_file("subject01_walk1_inverse_dynamics_reference.sto"))


# --------------------------------------------------------------------------------------------
# Smoothing-spline filtering and differentiation
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class SmoothedSignal:
    """Value and derivatives of a smoothing spline fitted to samples.

    Attributes
    ----------
    time_s : ndarray, shape (n,) [s]
    value, first_derivative, second_derivative : ndarray, shape (n,) or (n, m)
        In the units of ``y``, per s and per s^2.
    residual_rms : ndarray, shape (m,) or ()
        RMS of ``y - value`` (same units as ``y``).
    method : str
        The fit and how its smoothing parameter was chosen (``"... lam by GCV"`` when
        scipy's generalized cross-validation picked it per column, else the given value).
    """

    time_s: NDArray[np.float64]
    value: NDArray[np.float64]
    first_derivative: NDArray[np.float64]
    second_derivative: NDArray[np.float64]
    residual_rms: NDArray[np.float64]
    method: str

    def __post_init__(self) -> None:
        for a in (self.time_s, self.value, self.first_derivative, self.second_derivative,
                  self.residual_rms):
            a.setflags(write=False)


def smooth_and_differentiate(t: ArrayLike, y: ArrayLike, *,
                             lam: float | None = None) -> SmoothedSignal:
    """Fit a cubic smoothing spline and return its value, first and second derivative.

    Uses :func:`scipy.interpolate.make_smoothing_spline` (penalised cubic spline, knots at the
    samples). With ``lam=None`` the smoothing parameter of every column is chosen by generalized
    cross-validation (GCV, the scipy default); a given ``lam`` is used for all columns. The
    derivatives are those of the fitted spline, never finite differences of the samples.
    The second derivative of a cubic spline is piecewise linear, so it is the least smooth output.

    Parameters
    ----------
    t : array_like, shape (n,) [s]
        Strictly increasing, n >= 5.
    y : array_like, shape (n,) or (n, m)
    lam : float, optional
        Non-negative smoothing parameter (0 interpolates).

    Returns
    -------
    SmoothedSignal

    Raises
    ------
    DataError
        Non-monotonic time, NaN, shape mismatch, too few samples, negative ``lam``.
    """
    ts = np.asarray(t, dtype=np.float64)
    ys = np.asarray(y, dtype=np.float64)
    if ts.ndim != 1 or ys.ndim not in (1, 2) or ys.shape[0] != ts.size:
        raise DataError(f"t must be (n,) and y (n,) or (n, m); got {ts.shape} and {ys.shape}")
    if ts.size < 5:
        raise DataError(f"need at least 5 samples, got {ts.size}")
    if not (np.all(np.isfinite(ts)) and np.all(np.isfinite(ys))):
        raise DataError("t or y contains NaN or infinite values")
    if np.any(np.diff(ts) <= 0.0):
        raise DataError("t must be strictly increasing")
    if lam is not None and (not math.isfinite(lam) or lam < 0.0):
        raise DataError(f"lam must be a finite non-negative number, got {lam}")
    cols = ys.reshape(ts.size, -1)
    v, d1, d2 = (np.empty_like(cols) for _ in range(3))
    rms = np.empty(cols.shape[1])
    for j in range(cols.shape[1]):
        try:
            spl = make_smoothing_spline(ts, cols[:, j], lam=lam)
        except (ValueError, np.linalg.LinAlgError) as e:
            raise DataError(f"smoothing spline failed for column {j}") from e
        v[:, j] = spl(ts)
        d1[:, j] = spl.derivative(1)(ts)
        d2[:, j] = spl.derivative(2)(ts)
        rms[j] = float(np.sqrt(np.mean((cols[:, j] - v[:, j]) ** 2)))
    shape = ys.shape
    squeeze = ys.ndim == 1
    return SmoothedSignal(
        _freeze(ts), _freeze(v.reshape(shape)), _freeze(d1.reshape(shape)),
        _freeze(d2.reshape(shape)), _freeze(rms[0] if squeeze else rms),
        "scipy.interpolate.make_smoothing_spline, "
        + ("lam by GCV per column" if lam is None else f"lam={lam!r}"))
