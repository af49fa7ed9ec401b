"""The native control callback compiled from C (``sim/_native.c``): built by ``make setup``, loaded with ctypes.

``python -m sim.native_c`` compiles :data:`SOURCE` with the system C compiler (:data:`FLAGS`: ``-O2`` and
``-ffp-contract=off``, no ``-ffast-math``, so every double operation is the Python code's, unfused) against the
MuJoCo headers of the installed wheel into :data:`LIBRARY`, with :func:`source_key` (a hash of the source and
the flags) baked in. :func:`load` returns the library only when that key matches this tree's source and the
headers' MuJoCo version is the running one; otherwise (not built, stale, no compiler, ``IACO_DWA_NATIVE_C=0``)
:mod:`sim.native` uses numba's ``cfunc`` of the same code, else the Python loop. Loading it takes a few
milliseconds and imports no numba.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["FLAGS", "LIBRARY", "SOURCE", "build", "include_dir", "load", "source_key", "unusable"]

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "_native.c"
LIBRARY = HERE / "_native_control.so"
#: The compiler flags (part of :func:`source_key`): no fast-math, no FMA contraction, position independent.
FLAGS = ("-O2", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-Wall", "-Wextra")
#: ``IACO_DWA_NATIVE_C=0`` leaves the compiled library unused (numba's cfunc, else the Python loop, steps).
ENV = "IACO_DWA_NATIVE_C"


def source_key() -> int:
    """A 56-bit hash of :data:`SOURCE`'s bytes and :data:`FLAGS` (what the library must have been built from)."""
    h = hashlib.sha256(SOURCE.read_bytes())
    h.update(" ".join(FLAGS).encode())
    return int.from_bytes(h.digest()[:7], "little")


def include_dir() -> Path:
    """The C headers of the installed MuJoCo wheel (``mujoco/include``)."""
    import mujoco

    return Path(mujoco.__file__).resolve().parent / "include"


def build(target: Path | None = None, compiler: str | None = None) -> Path:
    """Compile :data:`SOURCE` into ``target`` (default :data:`LIBRARY`), built beside it and moved into place in
    one step (a process that has the old one loaded, or a second build, never sees half a file).

    Raises:
        RuntimeError: if there is no C compiler or it fails (its message).
    """
    target = LIBRARY if target is None else Path(target)
    cc = compiler or os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise RuntimeError("no C compiler (cc) found")
    with tempfile.TemporaryDirectory(dir=target.parent, prefix=".native-build-") as tmp:
        out = Path(tmp) / target.name
        cmd = [
            cc,
            *FLAGS,
            f"-I{include_dir()}",
            f"-DIACO_DWA_NATIVE_KEY={source_key()}LL",
            str(SOURCE),
            "-o",
            str(out),
        ]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{done.stderr.strip()}")
        os.replace(out, target)
    return target


def unusable(lib: ctypes.CDLL) -> str:
    """Why a loaded library must not be used ("" if it can): built from other sources or other headers."""
    lib.iaco_dwa_native_key.restype = ctypes.c_int64
    lib.iaco_dwa_native_mjversion.restype = ctypes.c_int64
    if lib.iaco_dwa_native_key() != source_key():
        return "it was built from another sim/_native.c (run make setup)"
    import mujoco

    if lib.iaco_dwa_native_mjversion() != mujoco.mj_version():
        return f"it was built with the headers of MuJoCo {lib.iaco_dwa_native_mjversion()} (run make setup)"
    return ""


_loaded: list[tuple[ctypes.CDLL | None, str]] = []


def load() -> tuple[ctypes.CDLL | None, str]:
    """``(library, "")`` if :data:`LIBRARY` is built from this tree's source for this MuJoCo, else ``(None, why)``
    (looked up once a process)."""
    if not _loaded:
        lib: ctypes.CDLL | None = None
        why = ""
        if os.environ.get(ENV, "1") == "0":
            why = f"${ENV} is 0"
        elif not LIBRARY.exists():
            why = f"{LIBRARY.name} is not built (make setup)"
        else:
            try:
                lib = ctypes.CDLL(str(LIBRARY))
                why = unusable(lib)
            except (OSError, AttributeError) as e:
                why = f"{LIBRARY.name} does not load ({e})"
            if why:
                lib = None
        _loaded.append((lib, why))
    return _loaded[0]


def main(argv: list[str] | None = None) -> int:
    """``python -m sim.native_c [TARGET]``: build the library (into :data:`LIBRARY` by default)."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        path = build(Path(argv[0]) if argv else None)
    except RuntimeError as e:
        print(f"sim.native_c: {e}", file=sys.stderr)
        return 1
    print(f"compiled the native control callback: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
