"""Generated C for the compiled functions: CasADi's code generator, a C compiler, and a cache of
the shared libraries under the user's cache directory (never inside the installed package).

The cache key is a hash of the generated source, the CasADi version, the compiler and its
flags, so that any change of the model (or of the tracer) gives a new library. The cache
directory is ``$ARTHROLAB_CACHE_DIR`` if set (tests point it at a temporary folder), else the
platform's user cache directory (``$XDG_CACHE_HOME/arthrolab`` or ``~/.cache/arthrolab`` on
Linux, ``~/Library/Caches/arthrolab`` on macOS, ``%LOCALAPPDATA%\\arthrolab\\Cache`` on Windows),
subfolder ``compiled_fns``. The compiler is ``$CC`` if set, else the first of cc, gcc, clang on
the PATH.
"""
from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import casadi as ca

from ..exceptions import ArthroError

#: Optimisation flags of the generated C (-O1: most of -O2's speed on this straight-line code
#: for a fraction of its compile time on large functions) ...
#: -ffp-contract=off: no fused multiply-adds, so that the C evaluates every operation as the SX
#: virtual machine does and the two give the same bits on every platform (x86-64 has no FMA
#: without -march; aarch64 compilers would fuse by default)
C_FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared")
#: ... and of sources up to SMALL_SOURCE characters, where -O2 costs little compile time (the
#: 14-link knee's closure solve, 185k characters: 1.0 -> 1.6 s to compile, 17 -> 14.5 us a call;
#: a 318k-character mde step of the three-body knee: 4.0 -> 7.5 s, so large sources keep -O1).
C_FLAGS_SMALL = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")
SMALL_SOURCE = 200_000
_LOCK = threading.Lock()


class CodegenError(ArthroError, RuntimeError):
    """The C compiler failed on generated code (the message has its output)."""


def cache_dir() -> Path:
    """Folder of the compiled libraries (see the module docstring); created on demand."""
    env = os.environ.get("ARTHROLAB_CACHE_DIR")
    if env:
        root = Path(env)
    elif sys.platform == "darwin":
        root = Path.home() / "Library" / "Caches" / "arthrolab"
    elif os.name == "nt":
        root = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local")) / "arthrolab" / "Cache"
    else:
        root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "arthrolab"
    return root / "compiled_fns"


def find_compiler() -> str | None:
    """Path of the C compiler, or None if there is none (looked up once per value of $CC and
    $PATH: a PATH search costs ~1 ms)."""
    return _find_compiler(os.environ.get("CC"), os.environ.get("PATH"))


@functools.lru_cache(maxsize=8)
def _find_compiler(cc: str | None, path: str | None) -> str | None:
    if cc:
        return shutil.which(cc, path=path)
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name, path=path)
        if found:
            return found
    return None


def compile_function(fn: ca.Function) -> tuple[ca.Function, float, bool]:
    """``fn`` as generated C loaded from a shared library; returns the loaded function, the time
    spent [s] (code generation and compilation; ~0 when the library was cached) and whether
    it came from the cache.

    Raises
    ------
    CodegenError
        No C compiler, or the compiler failed."""
    compiler = find_compiler()
    if compiler is None:
        raise CodegenError("no C compiler found (set CC or install cc / gcc / clang)")
    t0 = time.perf_counter()
    name = fn.name()
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    gen.add(fn)
    source = gen.dump()
    flags = C_FLAGS_SMALL if len(source) <= SMALL_SOURCE else C_FLAGS
    key = hashlib.sha256("\n".join([source, ca.CasadiMeta.version(), compiler, " ".join(flags)]).encode()).hexdigest()[:24]
    folder = cache_dir()
    lib = folder / f"{name}_{key}{'.dll' if os.name == 'nt' else '.so'}"
    cached = lib.exists()
    if not cached:
        with _LOCK:
            if not lib.exists():
                folder.mkdir(parents=True, exist_ok=True)
                with tempfile.TemporaryDirectory(dir=folder) as tmp:
                    c_file = Path(tmp) / f"{name}.c"
                    c_file.write_text(source)
                    out = Path(tmp) / lib.name
                    proc = subprocess.run([compiler, *flags, str(c_file), "-o", str(out), "-lm"],
                                          capture_output=True, text=True)
                    if proc.returncode != 0:
                        raise CodegenError(f"C compilation of {name} failed:\n{proc.stderr[-2000:]}")
                    os.replace(out, lib)          # atomic: other processes see a whole library or none
    loaded = ca.external(name, str(lib))
    return loaded, time.perf_counter() - t0, cached


__all__ = ["C_FLAGS", "C_FLAGS_SMALL", "SMALL_SOURCE", "CodegenError", "cache_dir", "find_compiler", "compile_function"]
