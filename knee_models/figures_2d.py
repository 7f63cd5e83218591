"""Figures of the 2D knees (matplotlib, Agg, PNG): every figure of seed 001 and of seed 000 sections
3.3-3.5 regenerated with a set-up of :mod:`knee_models.engin_2d` (default: the physiological
:data:`~knee_models.engin_2d.DEFAULT_SETUP`), the three-body kick, and the laxity bench against the
published laxity of normal knees. A run that failed is drawn with its status in the legend."""
from __future__ import annotations

import math
import os
from typing import Any, Sequence

import numpy as np

from . import impact_2d, laxity, patella_2d, pulse_2d
from .engin_2d import DEFAULT_SETUP, JOINT, LigamentSetup, laxity_knee


def _pyplot() -> Any:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig: Any, path: str) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def _label(text: str, status: Any) -> str:
    return text if status.value == "converged" else f"{text} ({status.value})"


def plot_pulse(resp: pulse_2d.PulseResponse, path: str) -> str:
    """Four panels of one response (flexion, contact force, ligament group forces vs flexion,
    contact paths); written to ``path``."""
    plt = _pyplot()
    fig, ax = plt.subplots(2, 2, figsize=(10, 7))
    ax[0, 0].plot(resp.t_s, resp.flexion_deg)
    ax[0, 0].set(xlabel="t [s]", ylabel="flexion [deg]")
    ax[0, 1].plot(resp.t_s, resp.contact_force_N)
    ax[0, 1].set(xlabel="t [s]", ylabel="contact force [N]")
    for g in resp.ligament_groups:
        ax[1, 0].plot(resp.flexion_deg, resp.group_force_N(g), label=g)
    ax[1, 0].set(xlabel="flexion [deg]", ylabel="ligament force [N]")
    ax[1, 0].invert_xaxis()
    ax[1, 0].legend()
    ax[1, 1].plot(resp.flexion_deg, 1e3 * resp.femoral_contact_x_m, label="femoral x_c")
    ax[1, 1].plot(resp.flexion_deg, 1e3 * resp.tibial_contact_u_m, label="tibial u_c")
    ax[1, 1].set(xlabel="flexion [deg]", ylabel="contact point [mm]")
    ax[1, 1].invert_xaxis()
    ax[1, 1].legend()
    fig.suptitle(_label(f"{resp.setup}: {resp.shape} {resp.amplitude_N:g} N, {resp.duration_s:g} s "
                        f"({resp.method}/{resp.integrator})", resp.status))
    return _save(fig, path)


def plot_kick(r: patella_2d.KickResult, path: str) -> str:
    """Contact forces vs time (flexion marked) and vs flexion (cf. seed 000 Fig 3.17), and the
    tibial angular acceleration, raw and against the seed's ~360 rad/s^2."""
    plt = _pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    ax[0].plot(1e3 * r.t_s, r.tibiofemoral_force_N, label="tibio-femoral")
    ax[0].plot(1e3 * r.t_s, r.patellofemoral_force_N, label="patello-femoral")
    ax[0].plot(1e3 * r.t_s, r.quadriceps_force_N, ":", label="quadriceps")
    for k in np.linspace(0, r.t_s.size - 1, 6).astype(int):
        ax[0].annotate(f"({r.flexion_deg[k]:.0f})", (1e3 * r.t_s[k], r.patellofemoral_force_N[k]), fontsize=7)
    ax[0].set(xlabel="time [ms]", ylabel="force [N]", title=_label("kick: contact forces (flexion deg)", r.status))
    ax[0].legend()
    ax[1].plot(r.flexion_deg, r.tibiofemoral_force_N, label="tibio-femoral")
    ax[1].plot(r.flexion_deg, r.patellofemoral_force_N, label="patello-femoral")
    ax[1].set(xlabel="flexion [deg]", ylabel="force [N]")
    ax[1].invert_xaxis()
    ax[1].legend()
    ax[2].plot(1e3 * r.t_s, r.tibial_angular_acceleration_rad_s2, lw=0.8, label="raw")
    ax[2].axhline(patella_2d.SEED_PEAK_ANGULAR_ACCELERATION, ls="--", c="k", lw=0.8, label="seed ~360")
    ax[2].set(xlabel="time [ms]", ylabel="tibial angular acceleration [rad/s^2]",
              title=f"raw peak {r.peak_tibial_angular_acceleration_rad_s2:.0f}, "
                    f"{patella_2d.ACCELERATION_FILTER_CUTOFF_HZ:g} Hz band-limited "
                    f"{r.filtered_peak_tibial_angular_acceleration_rad_s2:.0f}")
    ax[2].legend()
    return _save(fig, path)


def plot_laxity(reports: Sequence[laxity.LaxityReport], path: str) -> str:
    """Anterior / posterior drawer at 89 N vs flexion for each report against the published
    envelope, the passive contact paths, and the hyperextension moment-angle curves."""
    plt = _pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    for rep in reports:
        fl = [c.flexion_deg for c in rep.drawer]
        ax[0].plot(fl, [1e3 * c.translation_at(89.0) for c in rep.drawer], "o-", label=f"{rep.knee} anterior")
        ax[0].plot(fl, [-1e3 * c.translation_at(-89.0) for c in rep.drawer], "s--", label=f"{rep.knee} posterior")
        p = rep.passive
        ax[1].plot(p.flexion_deg, 1e3 * p.contact_coordinates_m["tibial_contact_u"], "-", label=f"{rep.knee} tibial u_c")
        ax[1].plot(p.flexion_deg, 1e3 * p.contact_coordinates_m["femoral_contact_x"], ":", label=f"{rep.knee} femoral x_c")
        h = rep.hyperextension
        ax[2].plot(h.flexion_deg, h.extension_moment_Nm, "o-", label=rep.knee)
    for pub in laxity.NORMAL_KNEE_LAXITY:
        if pub.force_N in (89.0, None):
            ax[0].plot([pub.flexion_deg], [pub.anterior_mm], "k*", ms=11)
            ax[0].annotate(f"{pub.device}" + ("" if pub.force_N else " (load n.g.)"), (pub.flexion_deg, pub.anterior_mm),
                           fontsize=7)
    lo, hi = laxity.ANTERIOR_89N_BAND_MM
    ax[0].fill_between([25.0, 30.0], [lo, lo], [hi, hi], color="0.85", label="2-8 mm band")
    ax[0].set(xlabel="flexion [deg]", ylabel="drawer at 89 N [mm]", title="drawer vs published normal knees (*)")
    ax[0].legend(fontsize=7)
    ax[1].set(xlabel="flexion [deg]", ylabel="contact point [mm]", title="passive (least-energy) contact path")
    ax[1].legend(fontsize=7)
    ax[2].set(xlabel="flexion [deg]", ylabel="extension moment to hold [N m]", title="hyperextension moment-angle")
    ax[2].legend(fontsize=7)
    return _save(fig, path)


def write_figures(out_dir: str, *, dt_s: float = 5e-4, setup: LigamentSetup | None = None,
                  with_kick: bool = True, with_laxity: bool = True) -> list[str]:
    """Every figure of seed 001 (Figs 5-9) and seed 000 sections 3.3-3.5 (Figs 3.6-3.17) with
    ``setup`` (default :data:`~knee_models.engin_2d.DEFAULT_SETUP`) at step ``dt_s`` [s], the
    laxity bench of all three set-ups and the three-body kick, written to ``out_dir``; returns the
    paths."""
    plt = _pyplot()
    setup = DEFAULT_SETUP if setup is None else setup
    os.makedirs(out_dir, exist_ok=True)
    paths: list[str] = []

    def run(**kw: Any) -> pulse_2d.PulseResponse:
        return pulse_2d.pulse_response(setup, dt_s=dt_s, method="mde", **kw)

    # seed 001 Fig 5 / seed 000 Fig 3.6: ligament forces vs flexion, 100 N, 0.15 s
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for shape, a in zip(pulse_2d.SHAPES, ax):
        r = run(shape=shape, amplitude_N=100.0, duration_s=0.15)
        for g in r.ligament_groups:
            a.plot(r.flexion_deg, r.group_force_N(g), label=g)
        a.invert_xaxis()
        a.set(title=_label(f"{shape} 100 N, 0.15 s (seed 001 Fig 5, seed 000 Fig 3.6)", r.status),
              xlabel="flexion [deg]", ylabel="ligament force [N]")
        a.legend()
    paths.append(_save(fig, os.path.join(out_dir, "ligament_forces_vs_flexion.png")))
    # seed 001 Fig 6 / seed 000 Fig 3.7: ACL force vs time for three durations, run past each pulse
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for shape, a in zip(pulse_2d.SHAPES, ax):
        for D in (0.05, 0.10, 0.15):
            r = run(shape=shape, amplitude_N=100.0, duration_s=D, t_end_s=0.25)
            a.plot(r.t_s, r.group_force_N("ACL"), label=_label(f"{D:g} s", r.status))
        a.set(title=f"ACL force, 100 N {shape} (seed 001 Fig 6, seed 000 Fig 3.7)", xlabel="t [s]", ylabel="N")
        a.legend()
    paths.append(_save(fig, os.path.join(out_dir, "acl_vs_time_durations.png")))
    # seed 001 Fig 7: contact force vs time for five amplitudes (0.10 s rectangular, 0.15 s exp-sine)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for (shape, D), a in zip((("rectangular", 0.10), ("exp-sine", 0.15)), ax):
        for A in (20.0, 60.0, 100.0, 140.0, 180.0):
            r = run(shape=shape, amplitude_N=A, duration_s=D, t_end_s=0.3)
            a.plot(r.t_s, r.contact_force_N, label=_label(f"{A:g} N", r.status))
        a.set(title=f"contact force, {D:g} s {shape} (seed 001 Fig 7)", xlabel="t [s]", ylabel="N")
        a.legend()
    paths.append(_save(fig, os.path.join(out_dir, "contact_vs_time_amplitudes.png")))
    # seed 001 Figs 8-9: contact points vs flexion and the continuous plots vs time
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    for k, (shape, A, D) in enumerate((("rectangular", 100.0, 0.10), ("exp-sine", 100.0, 0.10))):
        r = run(shape=shape, amplitude_N=A, duration_s=D, t_end_s=0.3)
        ax[0, k].plot(r.flexion_deg, 1e3 * r.femoral_contact_x_m, label="femoral x_c")
        ax[0, k].plot(r.flexion_deg, 1e3 * r.tibial_contact_u_m, label="tibial u_c")
        ax[0, k].invert_xaxis()
        ax[0, k].set(title=_label(f"contact points, {shape} {A:g} N {D:g} s (seed 001 Fig 8)", r.status),
                     xlabel="flexion [deg]", ylabel="mm")
        ax[0, k].legend()
    for k, (shape, A) in enumerate((("rectangular", 20.0), ("exp-sine", 100.0))):
        r = run(shape=shape, amplitude_N=A, duration_s=0.15, t_end_s=0.3)
        ax[1, k].plot(r.t_s, 1e3 * r.tibia_com_m[:, 0], label="x0 [mm]")
        ax[1, k].plot(r.t_s, 1e3 * r.tibia_com_m[:, 1] + 150.0, label="y0 + 150 [mm]")
        ax[1, k].plot(r.t_s, 1e3 * r.femoral_contact_x_m, label="x_c [mm]")
        ax[1, k].plot(r.t_s, 1e3 * r.tibial_contact_u_m, label="u_c [mm]")
        ax[1, k].plot(r.t_s, r.flexion_deg, label="flexion [deg]")
        ax[1, k].set(title=_label(f"{shape} {A:g} N, 0.15 s (seed 001 Fig 9)", r.status), xlabel="t [s]")
        ax[1, k].legend(fontsize=7)
    paths.append(_save(fig, os.path.join(out_dir, "contact_paths_and_histories.png")))
    # seed 000 Figs 3.9-3.10: classical impulse ratio vs flexion (beta = 0) and vs beta (35 deg)
    fl = np.arange(0.0, 76.0, 5.0)
    be = np.arange(0.0, 181.0, 5.0)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    r0 = [impact_2d.impact_ratio(a, 0.0, setup=setup) for a in fl]
    ax[0].plot(fl, [x.contact_impulse_ratio for x in r0], "o-", label="classical (bilateral)")
    ax[0].plot(fl, [x.unilateral_contact_impulse_ratio for x in r0], "s--", label="unilateral")
    ax[0].set(title="contact impulse / external, beta = 0 (seed 000 Fig 3.9)", xlabel="flexion [deg]")
    ax[0].legend()
    rb = impact_2d.impact_ratios(35.0, [float(b) for b in be], setup=setup)
    ax[1].plot(be, [x.contact_impulse_ratio for x in rb], "o-", label="classical (bilateral)")
    ax[1].plot(be, [x.unilateral_contact_impulse_ratio for x in rb], "s--", label="unilateral")
    ax[1].axvline(impact_2d.SEED_PEAK_BETA_DEG, c="k", ls=":", lw=0.8, label="seed peak (80 deg)")
    ax[1].set(title=f"at 35 deg, u_c = {1e3 * rb[0].tibial_contact_u_m:.1f} mm (seed 000 Fig 3.10)",
              xlabel="beta [deg]")
    ax[1].legend()
    paths.append(_save(fig, os.path.join(out_dir, "impact_ratio.png")))
    # seed 000 Figs 3.11-3.15: finite-duration impulses (unilateral), at rest and with 10 rad/s
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    for w0, mk in ((0.0, "o-"), (10.0, "s--")):
        sw = impact_2d.duration_sweep((0.02, 0.01, 0.005, 0.002), initial_angular_velocity_rad_s=w0, setup=setup,
                                      dt_s=min(dt_s, 2.5e-4))
        D_ms = 1e3 * sw.durations_s
        ax[0].plot(D_ms, sw.contact_impulse_Ns, mk, label=_label(f"w0 = {w0:g} rad/s", sw.status))
        ax[1].plot(D_ms, sw.peak_contact_force_N, mk, label=f"w0 = {w0:g} rad/s")
        ax[2].plot(D_ms, [math.degrees(-float(r.position_change[JOINT][2])) for r in sw.runs], mk,
                   label=f"w0 = {w0:g} rad/s")
        if w0 == 0.0 and sw.classical_contact_impulse_Ns is not None:
            ax[0].plot([0.0], [sw.classical_contact_impulse_Ns], "k*", ms=12, label="classical (unilateral)")
    ax[0].set(title="contact impulse (seed 000 Fig 3.11)", xlabel="duration [ms]", ylabel="N s")
    ax[1].set(title="largest contact force (seed 000 Fig 3.12)", xlabel="duration [ms]", ylabel="N")
    ax[2].set(title="change of flexion (seed 000 Fig 3.13)", xlabel="duration [ms]", ylabel="deg")
    for a in ax:
        a.legend(fontsize=7)
    paths.append(_save(fig, os.path.join(out_dir, "duration_sweep.png")))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for D in (0.02, 0.01, 0.005):
        r = _impulse_run(setup, D, min(dt_s, 2.5e-4))
        ax[0].plot(1e3 * r.t_s, r.contact_force_N, label=_label(f"{1e3 * D:g} ms", r.status))
        ax[1].plot(1e3 * r.t_s, r.group_force_N("ACL"), label=f"{1e3 * D:g} ms")
    ax[0].set(title="contact force (seed 000 Fig 3.14)", xlabel="t [ms]", ylabel="N")
    ax[1].set(title="ACL force (seed 000 Fig 3.15)", xlabel="t [ms]", ylabel="N")
    for a in ax:
        a.legend()
    paths.append(_save(fig, os.path.join(out_dir, "impulse_histories.png")))
    if with_laxity:
        from .engin_2d import SETUPS
        reports = [laxity.laxity_report(laxity_knee(s)) for s in SETUPS.values()]
        paths.append(plot_laxity(reports, os.path.join(out_dir, "laxity.png")))
    if with_kick:
        paths.append(plot_kick(patella_2d.kick(dt_s=max(dt_s, 2e-4), ligaments=setup),
                               os.path.join(out_dir, "kick_three_body.png")))
    return paths


def _impulse_run(setup: LigamentSetup, duration_s: float, dt_s: float) -> pulse_2d.PulseResponse:
    """A 10 N s posterior impulse of ``duration_s`` [s] at 35 deg (seed 000 Figs 3.14-3.15), run
    30 ms past its end, as a :class:`~knee_models.pulse_2d.PulseResponse` (unilateral contact)."""
    import linkage as lk
    from .engin_2d import build_knee, simulation_options, start_configuration
    u = impact_2d.passive_tibial_contact_u(35.0, setup)
    direction = impact_2d.impulse_direction_body(0.0)
    load = lk.TimeForce("impulse", "impact_point", lk.RectangularPulse(10.0 / duration_s, duration_s),
                        (float(direction[0]), float(direction[1]), 0.0), frame="body")
    knee = build_knee(setup, extra_elements=(load,))
    q0, _ = start_configuration(knee.model, 35.0, u)
    res = lk.simulate(knee.model, q0, None, duration_s + 0.03, dt_s, simulation_options("mde", "rk4"))
    return pulse_2d.response_from_result(knee, res, shape="rectangular impulse", amplitude_N=10.0 / duration_s,
                                         duration_s=duration_s, dt_s=dt_s, t_end_s=duration_s + 0.03)


def demo_pulse(out_dir: str) -> dict[str, object]:
    """One pulse response for ``arthrolab demo``: the default set-up, 100 N rectangular pulse of
    0.05 s from 55 deg, MDE + RK4 at a coarse dt = 5e-4 s, run 0.08 s; writes ``knee_pulse.png`` in
    ``out_dir`` and returns a short JSON-able summary (peaks, status, figure path)."""
    os.makedirs(out_dir, exist_ok=True)
    r = pulse_2d.pulse_response(amplitude_N=100.0, duration_s=0.05, t_end_s=0.08, method="mde", integrator="rk4",
                                dt_s=5e-4)
    path = plot_pulse(r, os.path.join(out_dir, "knee_pulse.png"))
    return {"model": "engin_2d", "setup": r.setup, "pulse": "rectangular 100 N, 0.05 s", "dt_s": r.dt_s,
            "peak_contact_force_N": r.peak_contact_force_N, "peak_ligament_force_N": dict(r.peak_group_force_N),
            "max_extension_deg": r.max_extension_deg, "max_hyperextension_deg": r.max_hyperextension_deg,
            "joint_openings": len(r.open_intervals), "wall_time_s": r.wall_time_s, "status": r.status.value,
            "figure": path}


__all__ = ["plot_pulse", "plot_kick", "plot_laxity", "write_figures", "demo_pulse"]
