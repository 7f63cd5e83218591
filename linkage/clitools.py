"""The command-line toolkit shared by every ``arthrolab`` subcommand (linkage, knee_models,
lowerlimb, arthrolab): JSON emission, progress on stderr and argparse helpers.

JSON
    :func:`to_jsonable` converts numpy scalars and arrays, enums, paths and tuples to plain Python
    and writes every non-finite float as ``None`` (JSON ``null``); :func:`emit_json` prints one
    document on stdout with ``allow_nan=False``, so a NaN that slipped past the conversion is a
    ``ValueError``, never an ``NaN`` token in the output. A result that holds a non-finite value
    must say so in its ``status``; the ``null`` alone is not the report.
Progress
    :class:`Progress` reports a long run on stderr through tqdm: a bar when stderr is a terminal
    (redrawn every second, also while one step takes longer), otherwise one line per
    percent step (for logs and pipes), each with the elapsed time and an estimate of the time
    left; silent with ``--quiet``. An instance is the ``progress(done, total)`` callback the
    analyses take.
Options
    :func:`finite_float` / :func:`finite_int` argparse types that refuse ``nan``, ``inf`` and
    out-of-range values (argparse names the option in the message); :func:`parse_finite` for
    numbers inside compound arguments; :func:`check_output_path` to refuse an unwritable output
    before a run starts; :func:`check_max_steps` to refuse a run of more steps than ``--max-steps``;
    :func:`add_json_option`, :func:`add_quiet_option`, :func:`add_max_steps_option`;
    :func:`finish_command` prints a command's document (JSON or text) and gives its exit code.
"""
from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
import threading
import time
from pathlib import Path
from typing import IO, Any, Callable, Collection, Mapping, NoReturn


from .exceptions import UsageError
from .results import to_jsonable

#: Default of ``--max-steps``: the most steps, positions or frames a run may take unless raised.
DEFAULT_MAX_STEPS = 100_000


# ====================================================================== JSON
def dumps_json(document: Any, *, indent: int | None = 2) -> str:
    """``document`` as JSON text (see :func:`to_jsonable`; never NaN or Infinity)."""
    return json.dumps(to_jsonable(document), indent=indent, allow_nan=False)


def emit_json(document: Any, *, indent: int | None = 2, stream: IO[str] | None = None) -> None:
    """Print ``document`` as the one JSON document of a ``--json`` run (stdout by default)."""
    out = sys.stdout if stream is None else stream
    out.write(dumps_json(document, indent=indent))
    out.write("\n")
    out.flush()


def write_json(path: str | os.PathLike[str], document: Any, *, indent: int | None = 2) -> None:
    """Write ``document`` to the file ``path`` (UTF-8; never NaN or Infinity)."""
    Path(path).write_text(dumps_json(document, indent=indent) + "\n", encoding="utf-8")


def finish_command(args: argparse.Namespace, document: Mapping[str, Any],
                   print_text: Callable[[Mapping[str, Any], argparse.Namespace], None], *,
                   success: Collection[str] = ("converged",)) -> int:
    """End a subcommand: print ``document`` as the one JSON document with ``--json``
    (``args.json``), else as text by ``print_text(document, args)``. Returns the exit code: 0 when
    ``document["status"]`` is one of ``success``, else 1."""
    if args.json:
        emit_json(document)
    else:
        print_text(document, args)
    return 0 if document["status"] in success else 1


# ====================================================================== progress
def _tqdm() -> Any:
    """tqdm's class (imported when first needed; tqdm ships no type stubs)."""
    return importlib.import_module("tqdm").tqdm


class Progress:
    """Progress of a long run on stderr; call it as ``progress(done, total)``.

    Parameters
    ----------
    desc : str
        What runs, printed first (e.g. ``"simulate"``).
    unit : str
        What is counted (``"steps"``, ``"positions"``, ``"frames"``).
    total : int, optional
        Number of units; the first call may give or change it.
    quiet : bool
        No output at all (``--quiet``).
    stream : text stream, optional
        Default ``sys.stderr``; a bar is drawn only when it is a terminal, otherwise one line is
        written per percent step.

    Use it as a context manager (or call :meth:`close`) so that a bar ends with a new line.
    """

    def __init__(self, desc: str, unit: str, total: int | None = None, *, quiet: bool = False,
                 stream: IO[str] | None = None) -> None:
        self.desc = desc
        self.unit = unit
        self.total = total
        self.quiet = quiet
        self._stream = sys.stderr if stream is None else stream
        self._bar: Any = None
        self._ticker: threading.Thread | None = None
        self._stop = threading.Event()
        self._last_percent = -1
        self._done = 0
        self._t0 = time.monotonic()
        isatty = getattr(self._stream, "isatty", None)
        self.terminal = bool(isatty()) if callable(isatty) else False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __call__(self, done: int, total: int | None = None) -> None:
        """Report ``done`` units of ``total`` (the callback signature of the analyses)."""
        if self.quiet:
            return
        if total is not None and total != self.total:
            self.total = total
            if self._bar is not None:
                self._bar.total = total
        self._done = done
        if self.terminal:
            self._draw_bar(done)
        else:
            self._write_line(done)

    def _draw_bar(self, done: int) -> None:
        if self._bar is None:
            tqdm = _tqdm()
            self._bar = tqdm(total=self.total, desc=self.desc, unit=f" {self.unit}", file=self._stream,
                             mininterval=0.2, miniters=1, dynamic_ncols=True, leave=True)
            self._ticker = threading.Thread(target=self._tick, name="arthrolab-progress", daemon=True)
            self._ticker.start()
        self._bar.update(done - self._bar.n)

    def _tick(self) -> None:
        """Redraw the bar every second (elapsed and time left move during a long step)."""
        while not self._stop.wait(1.0):
            bar = self._bar
            if bar is not None:
                bar.refresh()

    def _write_line(self, done: int) -> None:
        total = self.total
        if not total or total <= 0:
            return
        percent = int(100 * min(done, total) / total)
        if percent <= self._last_percent:
            return
        self._last_percent = percent
        line = _tqdm().format_meter(done, total, time.monotonic() - self._t0, prefix=self.desc, unit=f" {self.unit}",
                                 bar_format="{desc}: {percentage:3.0f}% {n_fmt}/{total_fmt}{unit} "
                                            "[{elapsed} elapsed, {remaining} left, {rate_fmt}]")
        self._stream.write(line + "\n")
        self._stream.flush()

    def close(self) -> None:
        """End the report (the bar's line; nothing else)."""
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join()
            self._ticker = None
        if self._bar is not None:
            self._bar.close()
            self._bar = None


# ====================================================================== options
def _check_range(value: float, *, minimum: float | None, maximum: float | None, positive: bool) -> str | None:
    if positive and not value > 0:
        return f"must be positive, got {value:g}"
    if minimum is not None and value < minimum:
        return f"must be at least {minimum:g}, got {value:g}"
    if maximum is not None and value > maximum:
        return f"must be at most {maximum:g}, got {value:g}"
    return None


def _finite_value(text: str, *, minimum: float | None, maximum: float | None, positive: bool) -> float:
    """``text`` as a finite float within bounds; a ValueError saying what is wrong otherwise."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"must be a finite number, got {text!r}")
    problem = _check_range(value, minimum=minimum, maximum=maximum, positive=positive)
    if problem:
        raise ValueError(problem)
    return value


def parse_finite(text: str, option: str, *, minimum: float | None = None, maximum: float | None = None,
                 positive: bool = False) -> float:
    """``text`` as a finite float; a :class:`UsageError` naming ``option`` otherwise."""
    try:
        return _finite_value(text, minimum=minimum, maximum=maximum, positive=positive)
    except ValueError as e:
        raise UsageError(f"{option}: {e}") from None


def finite_float(*, minimum: float | None = None, maximum: float | None = None,
                 positive: bool = False) -> Callable[[str], float]:
    """An argparse ``type`` for a finite float (optionally positive or within bounds).

    argparse reports a refusal as ``argument --dt: must be positive, got -1`` and exits with 2.
    """
    def convert(text: str) -> float:
        try:
            return _finite_value(text, minimum=minimum, maximum=maximum, positive=positive)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    convert.__name__ = "finite float"
    return convert


def finite_int(*, minimum: int | None = None, maximum: int | None = None) -> Callable[[str], int]:
    """An argparse ``type`` for an integer within bounds (``1e3`` is accepted when integral)."""
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            try:
                as_float = float(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
            if not (math.isfinite(as_float) and as_float.is_integer()):
                raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
            value = int(as_float)
        problem = _check_range(value, minimum=minimum, maximum=maximum, positive=False)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value
    convert.__name__ = "integer"
    return convert


#: File names a page (``--html``) and an animation (``--gif``) may have.
PAGE_SUFFIXES = (".html", ".htm")
ANIMATION_SUFFIXES = (".gif", ".mp4")


def check_output_path(path: str | os.PathLike[str] | None, option: str, *, directory: bool = False,
                      suffixes: Collection[str] | None = None) -> Path | None:
    """Refuse, before a run starts, an output that could not be written.

    Parameters
    ----------
    path : the file (or, with ``directory=True``, the folder) the run will write; None: nothing
    option : the option that named it (``"--csv"``), for the message
    suffixes : the endings the file name may have (``PAGE_SUFFIXES``; any case), optional

    A file needs an existing, writable parent folder and must not be a folder itself; a folder
    may not exist yet (it is made) but its nearest existing ancestor must be a writable folder.
    """
    if path is None:
        return None
    p = Path(path)
    if directory:
        if p.exists():
            if not p.is_dir():
                raise UsageError(f"{option} {path}: exists and is not a folder")
            if not os.access(p, os.W_OK):
                raise UsageError(f"{option} {path}: folder is not writable")
            return p
        ancestor = p.absolute().parent
        while not ancestor.exists():
            ancestor = ancestor.parent
        if not ancestor.is_dir() or not os.access(ancestor, os.W_OK):
            raise UsageError(f"{option} {path}: cannot make the folder ({ancestor} is not a writable folder)")
        return p
    if p.is_dir():
        raise UsageError(f"{option} {path}: is a folder, expected a file name")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {path}: expected a file name ending in {' or '.join(sorted(suffixes))}")
    parent = p.absolute().parent
    if not parent.is_dir():
        raise UsageError(f"{option} {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise UsageError(f"{option} {path}: not writable")
    return p


def check_max_steps(count: float, max_steps: int, *, what: str, asked_by: str,
                    hint: str = "raise --max-steps to allow it") -> int:
    """Refuse a run of more than ``max_steps`` steps before it starts.

    Parameters
    ----------
    count : number of steps (positions, frames) asked for; a float so that an absurd request
        (1e12 / 1e-4) is refused without being built
    max_steps : the ``--max-steps`` value
    what : the unit counted (``"time steps"``, ``"positions"``)
    asked_by : what asked for them (``"--sweep JA 0 360 0.0001"``)

    Returns
    -------
    int
        ``count`` as an int, when allowed.
    """
    if not math.isfinite(count):
        raise UsageError(f"{asked_by} asks for an unbounded number of {what}")
    if count > max_steps:
        raise UsageError(f"{asked_by} asks for {count:,.0f} {what}, more than --max-steps {max_steps:,}; {hint}")
    return int(count)


def add_json_option(parser: argparse.ArgumentParser) -> None:
    """``--json``: exactly one JSON document on stdout, messages on stderr."""
    parser.add_argument("--json", action="store_true",
                        help="print exactly one JSON document on stdout (messages and progress go to stderr)")


def add_quiet_option(parser: argparse.ArgumentParser) -> None:
    """``--quiet``: no progress report (warnings and errors still print)."""
    parser.add_argument("--quiet", action="store_true",
                        help="no progress report on stderr (warnings and errors still print)")


def add_max_steps_option(parser: argparse.ArgumentParser, what: str = "steps",
                         default: int = DEFAULT_MAX_STEPS) -> None:
    """``--max-steps N``: refuse a run of more than N steps (default 100 000)."""
    parser.add_argument("--max-steps", type=finite_int(minimum=1), default=default, metavar="N",
                        help=f"refuse a run of more than N {what} before it starts (default {default:,})")


def state_defaults(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Append ``(default: X)`` to the help of every option of ``parser`` and of its
    subcommands whose help does not state its default yet (options whose default is None,
    False or an empty list have nothing to state). Returns ``parser``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in dict.fromkeys(action.choices.values()):
                state_defaults(sub)
            continue
        default = action.default
        if (not action.option_strings or not action.help or action.help == argparse.SUPPRESS or action.required
                or default in (None, False, [], argparse.SUPPRESS) or "default" in action.help.lower()):
            continue
        shown = f"{default:g}" if isinstance(default, float) else str(default)
        action.help = f"{action.help} (default: {shown})"
    return parser


class ArgumentParser(argparse.ArgumentParser):
    """argparse parser whose usage errors raise :class:`UsageError` (after printing the usage to
    stderr), so that the ``arthrolab`` command can answer a ``--json`` run with a JSON error
    document; ``--help`` still exits."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        raise UsageError(f"{self.prog}: error: {message}")


__all__ = [
    "DEFAULT_MAX_STEPS", "to_jsonable", "dumps_json", "emit_json", "write_json", "Progress", "parse_finite",
    "finite_float", "finite_int", "check_output_path", "check_max_steps", "add_json_option", "add_quiet_option",
    "add_max_steps_option", "ArgumentParser", "state_defaults",
]
