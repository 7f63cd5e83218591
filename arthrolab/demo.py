"""``arthrolab demo``: the main job on bundled data. Writes figures and tables to ``--out``.

Parts: (1) a planar four-bar: mobility (count vs rank), a full-turn closure sweep against
Freudenstein's closed form, the coupler curve; (2) a spatial linkage with the seed 003 knee
topology (14 links, 18 joints, 5 loops): mobility, and with one ligament slack a 1-DOF flexion
sweep; (3) the IMP knee of seed 003 (repaired deck): its lower-pair force table; (4) one pulse
response of the Engin-Moeinzadeh 2D dynamic knee; (5) the gait muscle loads of the lower limb;
(6) pages (``arthrolab.demo_views``): the four-bar sweep, the IMP knee and the knee pulse.
"""
from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from linkage.clitools import Progress, add_json_option, add_quiet_option, check_output_path, emit_json, write_json


def _msg(text: str) -> None:
    print(text, file=sys.stderr)


def _four_bar(out: Path) -> dict[str, Any]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import linkage as lk
    from linkage import mechanisms as M

    a, b, c, d = 0.15, 0.45, 0.35, 0.50
    model = M.four_bar(a, b, c, d, crank=0.6).compile()
    mob = lk.mobility(model, lk.close_loops(model).raise_if_failed().q)
    cranks = 0.6 + np.linspace(0.0, 2.0 * np.pi, 361)
    res = lk.sweep(model, "A", cranks).raise_if_failed()
    rocker = -res.joints["D"][:, 0]
    closed_form = np.array([M.freudenstein_output(a, b, c, d, th) for th in cranks])
    err = float(np.max(np.abs(np.angle(np.exp(1j * (rocker - closed_form))))))
    curve = np.array([lk.point_positions(model, q, ["coupler_point"])["coupler_point"] for q in res.q])
    with open(out / "four_bar_sweep.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["crank_deg", "rocker_deg", "rocker_closed_form_deg", "coupler_x_m", "coupler_y_m", "newton_iterations"])
        for th, r, cf, p, it in zip(cranks, rocker, closed_form, curve, res.iterations):
            w.writerow([f"{np.degrees(th):.6f}", f"{np.degrees(r):.9f}", f"{np.degrees(cf):.9f}",
                        f"{p[0]:.9f}", f"{p[1]:.9f}", int(it)])
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(curve[:, 0], curve[:, 1], "-", lw=1.5, label="coupler point")
    q0 = res.q[0]
    poses = lk.body_poses(model, q0)
    pts = {n: lk.point_positions(model, q0)[n] for n in model.point_frames}
    A, D = np.zeros(2), np.array([d, 0.0])
    Bp, Cp = M.four_bar_positions(a, b, c, d, 0.6)
    ax.plot([A[0], Bp[0], Cp[0], D[0]], [A[1], Bp[1], Cp[1], D[1]], "k-o", label="linkage at 34.4 deg")
    ax.plot([Bp[0], pts["coupler_point"][0], Cp[0]], [Bp[1], pts["coupler_point"][1], Cp[1]], "k--", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Four-bar coupler curve (a, b, c, d = 0.15, 0.45, 0.35, 0.50 m)")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "four_bar_coupler_curve.png", dpi=120)
    plt.close(fig)
    del poses
    return {"mobility": mob.as_dict(), "sweep_points": int(res.values.size),
            "max_error_vs_freudenstein_rad": err, "max_newton_iterations": int(res.iterations.max()),
            "sweep_wall_time_s": res.wall_time_s, "figure": "four_bar_coupler_curve.png",
            "table": "four_bar_sweep.csv"}


def _spatial(out: Path) -> dict[str, Any]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import linkage as lk
    from linkage import mechanisms as M

    knee = M.knee_topology_linkage()
    model = knee.compile()
    mob = lk.mobility(model)
    slack_b = lk.LinkageBuilder.from_linkage(knee)
    slack_b.remove_body("ACL")
    slack = slack_b.build().compile()
    mob_slack = lk.mobility(slack)
    th0 = lk.joint_values(slack, slack.design_q)["med_R1"][0]
    res = lk.sweep(slack, "med_R1", th0 + np.radians(np.linspace(0.0, 20.0, 41)))
    tib = np.array([lk.body_poses(slack, q)["tibia"][1] for q in res.q])
    with open(out / "knee_topology_sweep.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["med_R1_deg", "tibia_x_m", "tibia_y_m", "tibia_z_m", "residual", "newton_iterations"])
        for v, p, r, it in zip(res.values, tib, res.residual_norm, res.iterations):
            w.writerow([f"{np.degrees(v):.6f}", f"{p[0]:.9f}", f"{p[1]:.9f}", f"{p[2]:.9f}", f"{r:.3e}", int(it)])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.degrees(res.values - th0), 1e3 * (tib - tib[0]))
    ax.set_xlabel("medial equivalent-linkage input [deg]")
    ax.set_ylabel("tibia origin displacement [mm]")
    ax.legend(["x", "y", "z"])
    ax.set_title("14-link knee topology, ACL slack: 1-DOF path")
    fig.tight_layout()
    fig.savefig(out / "knee_topology_sweep.png", dpi=120)
    plt.close(fig)
    return {"rigid_ligaments": mob.as_dict(), "one_ligament_slack": mob_slack.as_dict(),
            "sweep_status": res.status.value, "sweep_points": int(res.values.size),
            "sweep_wall_time_s": res.wall_time_s, "figure": "knee_topology_sweep.png",
            "table": "knee_topology_sweep.csv"}


def _imp_knee(out: Path) -> dict[str, Any] | None:
    try:
        from knee_models import imp_knee
    except ImportError:
        return None
    table = imp_knee.force_table()
    (out / "imp_knee_force_table.txt").write_text(table + "\n")
    return {"table": "imp_knee_force_table.txt", "text": table}


def _knee_pulse(out: Path) -> dict[str, Any] | None:
    try:
        from knee_models.figures_2d import demo_pulse
    except ImportError:
        return None
    summary = demo_pulse(str(out))
    summary["figure"] = Path(str(summary["figure"])).name
    return summary


def _gait(out: Path, quiet: bool) -> dict[str, Any] | None:
    try:
        from lowerlimb.loads import run_gait_loads
    except ImportError:
        return None
    gait_dir = out / "gait_loads"
    gait_dir.mkdir(exist_ok=True)
    with Progress("  gait loads", "frames", quiet=quiet) as progress:
        res = run_gait_loads(out_dir=gait_dir, progress=progress)
    doc = res.as_dict()
    keep = ("case", "criterion", "solver", "frame_status", "max_moment_residual_Nm", "time_per_frame_s", "peaks")
    summary = {k: doc[k] for k in keep if k in doc}
    if "frame_status" in summary and isinstance(summary["frame_status"], list):
        statuses = summary.pop("frame_status")
        summary["frames"] = len(statuses)
        summary["frames_converged"] = sum(1 for s in statuses if s == "converged")
    summary["output_dir"] = "gait_loads"
    return summary


def run_demo(out_dir: str | Path, *, quiet: bool = False) -> dict[str, Any]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    _msg("arthrolab demo: planar four-bar ...")
    doc: dict[str, Any] = {"four_bar": _four_bar(out)}
    _msg("arthrolab demo: spatial linkage with the seed 003 knee topology ...")
    doc["knee_topology"] = _spatial(out)
    _msg("arthrolab demo: the IMP knee of seed 003 (repaired deck, lower-pair force table) ...")
    knee = _imp_knee(out)
    if knee is not None:
        doc["imp_knee"] = {"table": knee["table"]}
        doc["imp_knee_table_text"] = knee["text"]
    _msg("arthrolab demo: 2D dynamic knee (Engin-Moeinzadeh), one pulse response ...")
    pulse = _knee_pulse(out)
    if pulse is not None:
        doc["knee_pulse"] = pulse
    _msg("arthrolab demo: lower-limb gait muscle loads ...")
    gait = _gait(out, quiet)
    if gait is not None:
        doc["gait_loads"] = gait
    _msg("arthrolab demo: pages (four-bar sweep, IMP knee, knee pulse) ...")
    from .demo_views import write_pages
    doc["pages"] = {name: page.summary() for name, page in write_pages(out).items()}
    doc["output_dir"] = str(out)
    doc["wall_time_s"] = time.perf_counter() - t0
    doc["units"] = {"closure_residual": "1 (unit-free)", "rank_tolerance": "1 (unit-free)",
                    "note": "every other number has its unit in its key's suffix (_s, _N, _deg, _rad, _Nm)"}
    write_json(out / "summary.json", doc)
    return doc


def _g(x: Any, fmt: str, unit: str = "") -> str:
    """``x`` formatted for a person (``fmt``), with its unit; ``n/a`` when it is missing."""
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "n/a"
    return f"{x:{fmt}}" + (f" {unit}" if unit else "")


def summary_lines(doc: dict[str, Any]) -> list[str]:
    """The demo's summary for people: rounded numbers, each with its unit."""
    out: list[str] = []
    fb = doc["four_bar"]
    m = fb["mobility"]
    out.append("Four-bar (planar crank-rocker)")
    out.append(f"  Grubler spatial {m['grubler_spatial']}, planar {m['grubler_planar']}; rank-based mobility "
               f"{m['mobility']} ({m['redundant_constraints']} redundant constraints)")
    out.append(f"  360-degree sweep: {fb['sweep_points']} closed positions, max error vs Freudenstein "
               f"{_g(fb['max_error_vs_freudenstein_rad'], '.1e', 'rad')}, at most "
               f"{fb['max_newton_iterations']} Newton iterations, {_g(1e3 * fb['sweep_wall_time_s'], '.0f', 'ms')}")
    kt = doc["knee_topology"]
    r, sl = kt["rigid_ligaments"], kt["one_ligament_slack"]
    out.append("Spatial knee topology (seed 003 Fig 7: 14 links, 18 joints)")
    out.append(f"  loops {r['loops']}, Grubler F = {r['grubler_spatial']}, rank-based mobility {r['mobility']}")
    out.append(f"  one ligament slack: {sl['links']} links, F = {sl['grubler_spatial']}, mobility {sl['mobility']}; "
               f"flexion sweep {kt['sweep_status']} over {kt['sweep_points']} positions "
               f"({_g(1e3 * kt['sweep_wall_time_s'], '.0f', 'ms')})")
    if "imp_knee_table_text" in doc:
        out.append("IMP knee of seed 003, lower-pair model (forces of link 1 on link 2, link 2's joint frame)")
        out += ["  " + line for line in doc["imp_knee_table_text"].splitlines()]
    if "knee_pulse" in doc:
        k = doc["knee_pulse"]
        acl = k["peak_ligament_force_N"].get("ACL")
        openings = k["joint_openings"]
        out.append("2D dynamic knee (seed 000/001), 100 N rectangular pulse of 0.05 s from 55 deg flexion")
        out.append(f"  {k['status']}: peak contact force {_g(k['peak_contact_force_N'], '.1f', 'N')}, peak ACL "
                   f"{_g(acl, '.1f', 'N')}, extension to {_g(k['max_extension_deg'], '.1f', 'deg')}, "
                   f"{'no joint opening' if not openings else f'{openings} joint opening(s)'} "
                   f"(dt {_g(k['dt_s'] * 1e3, '.2g', 'ms')}, {_g(k['wall_time_s'], '.1f', 's')})")
    if "gait_loads" in doc:
        gl = doc["gait_loads"]
        out.append("Lower-limb gait muscle loads (bundled OpenSim walking trial, stance)")
        out.append(f"  case {gl.get('case')}, criterion {gl.get('criterion')}, solver {gl.get('solver')}: "
                   f"{gl.get('frames_converged')}/{gl.get('frames')} frames converged, max moment residual "
                   f"{_g(gl.get('max_moment_residual_Nm'), '.1e', 'N m')}, "
                   f"{_g(None if gl.get('time_per_frame_s') is None else 1e3 * gl['time_per_frame_s'], '.1f', 'ms')}"
                   f" per frame; tables and figures in {gl.get('output_dir')}/")
    if doc.get("pages"):
        out.append("Pages (open in a browser; they work offline)")
        for page in doc["pages"].values():
            out.append(f"  {page['page']}: {page['frames']} frame(s), {_g(page['size_bytes'] / 2**20, '.1f', 'MB')}, "
                       f"written in {_g(page['page_time_s'], '.1f', 's')}")
    out.append(f"Figures and tables written to {doc['output_dir']} ({_g(doc['wall_time_s'], '.0f', 's')})")
    return out


def _print_summary(doc: dict[str, Any]) -> None:
    print("\n".join(summary_lines(doc)))


def cmd_demo(args: argparse.Namespace) -> int:
    check_output_path(args.out, "--out", directory=True)
    doc = run_demo(args.out, quiet=args.quiet)
    if args.json:
        emit_json(doc)
    else:
        _print_summary(doc)
    return 0


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("demo", help="run the main job on the bundled data and write figures and tables")
    p.add_argument("--out", default="arthrolab-demo", help="output folder (default ./arthrolab-demo)")
    add_json_option(p)
    add_quiet_option(p)
    p.set_defaults(func=cmd_demo)
