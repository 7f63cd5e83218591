"""Figures of the 3D knee (matplotlib, Agg backend): a pulse response (ligament forces, contact
force per condyle with its open intervals shaded, the six joint coordinates) and the drawer
force-displacement curves against the published envelope of normal knees."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import knee_3d as k3


def _pyplot() -> Any:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_pulse_3d(resp: k3.Knee3DResponse, path: str | os.PathLike[str]) -> str:
    """Three rows: ligament group tensions, the two contact forces (open intervals shaded) and
    the six Grood-Suntay coordinates over time; written to ``path`` (PNG)."""
    plt = _pyplot()
    fig, ax = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    t = resp.t_s
    for name, f in resp.ligament_force_N.items():
        if np.max(f) > 0.0:
            ax[0, 0].plot(t, f, label=name)
    ax[0, 0].set(ylabel="ligament force [N]")
    ax[0, 0].legend(fontsize=8)
    for c, colour in zip(k3.CONDYLES, ("tab:blue", "tab:red")):
        ax[0, 1].plot(t, resp.contact_force_N[c], color=colour, label=c)
        for o in resp.open_intervals[c]:
            ax[0, 1].axvspan(o.t_open_s, t[-1] if o.t_close_s is None else o.t_close_s, color=colour, alpha=0.15)
    ax[0, 1].set(ylabel="contact force [N]")
    ax[0, 1].legend(fontsize=8)
    panels = (("flexion_deg", "adduction_deg", "external_rotation_deg"), ("lateral_mm", "anterior_mm", "proximal_mm"))
    for col, names in enumerate(panels):
        for name in names:
            row = 1 if name.endswith("flexion_deg") or name.endswith("lateral_mm") else 2
            ax[row, col].plot(t, resp.jcs[name], label=name)
    for a, label in ((ax[1, 0], "flexion [deg]"), (ax[2, 0], "rotation [deg]"), (ax[1, 1], "lateral [mm]"),
                     (ax[2, 1], "translation [mm]")):
        a.set(ylabel=label)
        a.legend(fontsize=8)
    for a in ax[2]:
        a.set(xlabel="t [s]")
    if not resp.converged and t.size:
        for a in ax.ravel():      # the run ended here: what follows was not computed
            a.axvline(float(t[-1]), color="k", ls="--", lw=1.0)
    fig.suptitle(pulse_title(resp))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def pulse_title(resp: k3.Knee3DResponse) -> str:
    """Title of a pulse-response figure: set-up, method, step, pulse, and the run's status with
    its message when it did not converge."""
    title = f"3D knee, {resp.ligament_set}: {resp.method}/{resp.integrator}, dt {resp.dt_s:g} s"
    p = resp.pulse
    if p is not None:
        title += f"; {p.shape} {p.kind} pulse {p.amplitude:g} {'N' if p.is_force else 'N m'}, {p.duration_s:g} s"
    if not resp.converged:
        title += f"\n{resp.status_value.upper()}: {resp.message}"
    return title


def drawer_label(curve: Any) -> str:
    """Legend entry of a drawer curve; a curve with failed points says how many (they are left
    out of the line and marked x on the force axis)."""
    failed = int(np.count_nonzero(~np.isfinite(curve.displacement)))
    label = f"model {curve.flexion_deg:g} deg"
    return label if failed == 0 else f"{label} ({failed} of {curve.loads.size} points failed: x)"


def plot_drawer_3d(curves: Sequence[object], path: str | os.PathLike[str], title: str = "") -> str:
    """Drawer force-displacement curves (:class:`knee_models.knee_3d_laxity.LaxityCurve3D` s of the
    'drawer' test) with the published anterior laxities of normal knees as markers.

    Raises
    ------
    linkage.ModelError
        An item of ``curves`` that is not a drawer curve."""
    import linkage as lk
    from .knee_3d_laxity import PUBLISHED, LaxityCurve3D
    for c in curves:
        if not isinstance(c, LaxityCurve3D) or c.test != "drawer":
            raise lk.ModelError(f"plot_drawer_3d takes drawer LaxityCurve3D curves, got {c!r:.80}")
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for c in curves:
        assert isinstance(c, LaxityCurve3D)
        line = ax.plot(c.displacement, c.loads, marker="o", ms=3, label=drawer_label(c))[0]
        bad = ~np.isfinite(c.displacement)
        if bad.any():
            ax.plot(np.zeros(int(bad.sum())), c.loads[bad], marker="x", ls="none", color=line.get_color())
    for p in PUBLISHED:
        if p.test == "drawer" and p.quantity == "anterior":
            load = 89.0 if p.load is None else p.load
            ax.plot([p.value], [load], marker="s", color="k", ls="none")
            ax.annotate(f"{p.flexion_deg:g} deg{'' if p.load else ' (load n/s)'}", (p.value, load), fontsize=7,
                        xytext=(4, -10), textcoords="offset points")
    ax.axvspan(3.5, 5.8, color="0.85", zorder=0, label="normal knees, 25-30 deg (3.5-5.8 mm)")
    ax.set(xlabel="anterior translation [mm]", ylabel="drawer force [N] (anterior +)", title=title)
    ax.axhline(0.0, color="0.5", lw=0.5)
    ax.axvline(0.0, color="0.5", lw=0.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def write_figures(out_dir: str | os.PathLike[str], *, ligament_set: str = "schutte", reading: str = "ridge",
                  dt_s: float = 1e-3) -> list[str]:
    """The issue's figures into ``out_dir``: an anterior and a varus pulse response, and the drawer
    curves at 25, 30 and 75 deg against the published envelope."""
    from .knee_3d_laxity import DEFAULT_DRAWER_N, laxity_curve
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    cfg = k3.Knee3DConfig(ligament_set=ligament_set, geometry=k3.seed002_geometry(reading))
    paths = []
    for pulse in (k3.Pulse("anterior", 100.0, 0.05), k3.Pulse("varus", 30.0, 0.06, "exp-sine")):
        r = k3.pulse_response_3d(cfg, pulse, method="mde", dt_s=dt_s, t_end_s=0.15)
        paths.append(plot_pulse_3d(r, out / f"knee3d_{ligament_set}_{pulse.kind}_pulse.png"))
    knee = k3.build_knee_3d(cfg)
    curves = [laxity_curve(knee, "drawer", a, DEFAULT_DRAWER_N) for a in (25.0, 30.0, 75.0)]
    paths.append(plot_drawer_3d(curves, out / f"knee3d_{ligament_set}_drawer.png",
                                f"3D knee drawer, {ligament_set} ({reading} reading)"))
    return paths


__all__ = ["plot_pulse_3d", "plot_drawer_3d", "pulse_title", "drawer_label", "write_figures"]
