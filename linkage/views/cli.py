"""``arthrolab view DECK``: draw a deck's linkage, closed at one position or along a sweep, as an
HTML page (and optionally an animated GIF / MP4). Argument parsing and printing only; the work is
done by :func:`linkage.view`.

Units at this edge (as for ``arthrolab position``): angles in degrees, translations in deck length
units (``--length-unit`` metres per deck unit). With ``--json`` stdout holds one JSON document:
``status``, ``deck``, ``html``, ``gif``, ``frames``, ``dims``, ``size_bytes``, ``scene_time_s``,
``write_time_s``, ``gif_time_s``, ``frame_status`` (status -> count), ``notes``, ``sweep`` (null or
``joint``, ``values`` reached [deg | deck units], ``status``, ``reason``, ``stopped_at``).
"""
from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from ..clitools import (ANIMATION_SUFFIXES, DEFAULT_MAX_STEPS, PAGE_SUFFIXES, check_max_steps, check_output_path,
                        emit_json, finite_float, finite_int, parse_finite)
from ..exceptions import ModelError


def _sweep_values(deck: Any, spec: list[str]) -> tuple[str, Any]:
    """``--sweep JOINT START STOP STEP`` (deck units) -> (joint, SI values)."""
    from ..cli import from_deck_units
    joint = spec[0]
    start, stop, step = (parse_finite(x, f"--sweep {joint}") for x in spec[1:])
    if step == 0 or (stop - start) * step < 0:
        raise ModelError(f"--sweep {joint}: STEP must be non-zero and point from START to STOP")
    n = check_max_steps(np.floor((stop - start) / step + 1e-9) + 1, DEFAULT_MAX_STEPS, what="positions",
                        asked_by=f"--sweep {' '.join(spec)}", hint="take a larger STEP")
    values = [from_deck_units(deck, joint, [v], "--sweep")[0] for v in start + step * np.arange(n)]
    return joint, np.array(values)


def cmd_view(args: argparse.Namespace) -> int:
    from ..analysis import close_loops, sweep
    from ..cli import _parse_set, _read, to_deck_units
    from ..compiled import compile_linkage
    from . import view

    check_output_path(args.html, "--html", suffixes=PAGE_SUFFIXES)
    check_output_path(args.gif, "--gif", suffixes=ANIMATION_SUFFIXES)
    deck = _read(args)
    model = compile_linkage(deck.linkage)
    fixed = _parse_set(deck, args.set)
    sweep_doc: dict[str, Any] | None = None
    states: Any
    if args.sweep:
        joint, values = _sweep_values(deck, args.sweep)
        states = sweep(model, joint, values.tolist(), fixed_inputs=fixed)
        ok = states.completed
        sweep_doc = {"joint": joint, "status": states.status.value, "reason": states.reason,
                     "values": [to_deck_units(deck, joint, np.array([v]))[0] for v in states.values],
                     "stopped_at": None if states.stopped_at is None else
                     to_deck_units(deck, joint, np.array([states.stopped_at]))[0]}
    else:
        states = close_loops(model, inputs=fixed)
        ok = states.converged
    res = view(model, states, args.html, gif=args.gif, title=args.title or f"{model.name} ({args.deck})",
               max_frames=args.max_frames, fps=args.fps)
    status = "converged" if ok and res.all_converged else ("stopped" if args.sweep else "failed")
    doc = {"status": status, "deck": str(args.deck), **res.as_dict(), "sweep": sweep_doc}
    if args.json:
        emit_json(doc)
    else:
        print(f"{res.path}: {res.frames} frame(s), {res.dims}D, {res.size_bytes / 2**20:.2f} MB, "
              f"written in {res.scene_time_s + res.write_time_s:.2f} s")
        if res.gif_path is not None:
            print(f"{res.gif_path}: animation written in {res.gif_time_s:.2f} s")
        for note in res.notes:
            print(f"note: {note}")
    for note in res.notes:
        print(f"arthrolab view: {note}", file=sys.stderr)
    return 0 if status == "converged" else 1


def register(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    p = sub.add_parser("view", help="draw a deck's linkage (one position or a sweep) as an HTML page / GIF",
                       description="Draw the linkage of an IMP-style deck, closed at its design position (or "
                                   "with --set inputs) or along --sweep, as a self-contained HTML page that "
                                   "works offline, and optionally as an animated GIF or MP4.")
    from ..cli import _common
    _common(p)
    p.add_argument("--html", required=True, metavar="FILE", help="the page to write (*.html)")
    p.add_argument("--gif", metavar="FILE", help="also write an animation (*.gif, or *.mp4 with ffmpeg or the video extra)")
    p.add_argument("--sweep", nargs=4, metavar=("JOINT", "START", "STOP", "STEP"),
                   help="sweep an input joint (degrees / deck length units)")
    p.add_argument("--set", action="append", default=[], metavar="JOINT=VALUE[,VALUE...]",
                   help="hold input joints at these values (degrees / deck length units)")
    p.add_argument("--max-frames", type=finite_int(minimum=1), default=400, metavar="N",
                   help="thin longer sweeps to N frames (default 400)")
    p.add_argument("--fps", type=finite_float(positive=True), default=20.0, help="playback rate [frames/s] (default 20)")
    p.add_argument("--title", help="page title (default: the model and deck names)")
    p.set_defaults(func=cmd_view)
