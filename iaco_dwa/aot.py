"""The numba kernels compiled ahead of time into one extension module, so that no command pays for numba.

Importing numba costs about 0.2 s and the first call of a cached ``@njit`` kernel another 0.3 s (its target
context and the cached machine code are loaded): more than a whole ``iaco-dwa plan``. ``make setup`` runs
``python -m iaco_dwa.aot``, which compiles the same Python loops with ``numba.pycc`` into
``iaco_dwa/_aot_kernels*.so`` (a plain extension module: loading it imports no numba). The module records a
hash of the kernels' source files (:data:`SOURCES`); :func:`load` uses it only when that hash matches the
sources of this tree, and otherwise (not built, built from other sources, ``IACO_DWA_AOT=0``) every kernel is
numba's JIT as before. Both compile the same code with the same types, so they give the same numbers bit for
bit (``tests/test_aot.py``).

The compiled code knows only the types of :data:`KERNELS`: an argument of another dtype, dimension or memory
layout would be misread, so :class:`Kernel` checks every array argument and hands any other call to the JIT.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["KERNELS", "SOURCES", "Kernel", "build", "load", "njit_globals", "source_key"]

HERE = Path(__file__).resolve().parent
MODULE = "_aot_kernels"
#: The files whose code is compiled (and this one, which holds the signatures), relative to the package.
SOURCES = (
    "aot.py",
    "_kernels.py",
    "_map_kernels.py",
    "_clear_kernels.py",
    "_dwa_kernels.py",
    "_sight_kernels.py",
    "colony/walk.py",
)

#: name -> (module, function, result type, argument types). ``f8``/``i8``/``i4``/``b1``: float64, int64,
#: int32, bool; ``[:]``/``[:,:]``: a C-contiguous array of one or two dimensions; ``gen``: a numpy Generator.
KERNELS: dict[str, tuple[str, str, str, tuple[str, ...]]] = {
    "walk": (
        "iaco_dwa.colony.walk",
        "_walk_loop",
        "void",
        (
            "f8[:,:]",
            "i4[:,:]",
            "f8[:]",
            "i8",
            "i8",
            "i8",
            "f8",
            "gen",
            *("i8[:,:]",) * 2,
            "f8[:]",
            "i8[:]",
            "b1[:]",
            "b1",
        ),
    ),
    "shortcut": (
        "iaco_dwa.colony.walk",
        "_shortcut_loop",
        "void",
        ("i8[:,:]", "i8[:,:]", "i8[:]", "b1[:]", "i4[:,:]", "f8[:]", "f8[:]", "i8[:]"),
    ),
    "reach": ("iaco_dwa._kernels", "_reach_py", "void", ("i4[:,:]", "i8", "b1[:]", "i8[:]")),
    "segment_box_min": (
        "iaco_dwa._kernels",
        "_segment_box_min_py",
        "f8",
        ("f8", "f8", "f8", "f8", "f8[:,:]", "f8[:,:]", "f8"),
    ),
    "arc_point_min": (
        "iaco_dwa._kernels",
        "_arc_point_min_py",
        "void",
        ("b1[:]", *("f8[:]",) * 9, "f8[:,:]", "f8[:]"),
    ),
    "arc_clearance": (
        "iaco_dwa._kernels",
        "_arc_clearance_py",
        "void",
        ("f8[:,:]", "f8", "f8", "f8[:]", *("f8",) * 3, "b1[:]", *("f8[:]",) * 7, "f8", "f8", "f8[:]"),
    ),
    "arc_geometry": (
        "iaco_dwa._kernels",
        "_arc_geometry_py",
        "void",
        ("f8[:]", "f8[:]", *("f8",) * 7, "b1[:]", "f8[:,:]", "f8[:,:]"),
    ),
    "arcs": (
        "iaco_dwa._kernels",
        "_arcs_py",
        "void",
        ("f8[:]", "f8[:]", "f8[:,:]", *("f8",) * 6, "f8[:,:,:]"),
    ),
    "moving_gap_mins": (
        "iaco_dwa._kernels",
        "_moving_gap_mins_py",
        "void",
        (
            "f8[:,:,:]",
            "f8[:,:]",
            "f8[:]",
            "f8",
            "f8[:,:]",
            "f8[:,:]",
            "f8[:]",
            "b1[:]",
            "f8",
            "f8",
            "f8[:]",
            "b1[:,:]",
            "f8[:,:]",
        ),
    ),
    "scan_hits": (
        "iaco_dwa._kernels",
        "_scan_hits_py",
        "i8",
        ("f8[:]", "f8[:]", "f8", "f8[:]", *("f8",) * 5, "f8[:,:]", "f8[:]", "b1[:]", "f8[:,:]"),
    ),
    "normalise": ("iaco_dwa._kernels", "_normalise_py", "void", ("f8[:,:]", "b1[:]", "b1", "f8[:,:]")),
    "memory_keep": (
        "iaco_dwa._kernels",
        "_memory_keep_py",
        "i8",
        ("f8[:,:]", "f8[:,:]", "f8[:]", *("f8",) * 7, "f8[:,:]", "f8[:]"),
    ),
    "on_map": (
        "iaco_dwa._map_kernels",
        "_on_map_py",
        "void",
        ("f8[:,:]", "f8", "f8", "f8", "i8", "b1[:,:]", "b1[:]"),
    ),
    "dwa_window": (
        "iaco_dwa._dwa_kernels",
        "_window_py",
        "i8",
        (
            *("f8", "f8", "i8", "i8", "f8") * 2,
            "b1",
            *("f8",) * 10,
            "f8[:,:]",
            "b1[:]",
            "f8[:,:]",
            "f8[:,:]",
        ),
    ),
    "dwa_score": (
        "iaco_dwa._dwa_kernels",
        "_score_py",
        "i8",
        (
            "f8[:,:]",
            "f8",
            "f8",
            "f8[:]",
            *("f8",) * 3,
            "b1[:]",
            "f8[:,:]",
            *("f8",) * 5,
            "f8[:]",
            *("f8",) * 4,
            "b1",
            "b1",
            "f8[:]",
            "b1[:,:]",
            "b1[:]",
            "f8[:,:]",
            "f8[:,:]",
            "f8[:]",
        ),
    ),
    "fuzzy_raw": (
        "iaco_dwa._dwa_kernels",
        "_fuzzy_raw_py",
        "void",
        (
            *("f8",) * 3,
            *("f8[:,:]",) * 3,
            "f8[:]",
            "f8[:]",
            "i8[:,:]",
            "i8[:,:,:,:]",
            "i8[:,:]",
            "f8[:,:]",
            "f8[:,:]",
            "f8",
            "f8[:]",
        ),
    ),
    "confirm_hash": (
        "iaco_dwa._dwa_kernels",
        "_confirm_hash_py",
        "i8",
        ("f8[:,:]", "f8", "i8", "i8[:]", "i8[:,:]", "i8[:]", "i8[:,:]", "i8", "i8", "b1", "b1[:]"),
    ),
    "nearest_sq": ("iaco_dwa._dwa_kernels", "_nearest_sq_py", "f8", ("f8[:,:]", "f8", "f8")),
    "seen_through": (
        "iaco_dwa._clear_kernels",
        "_seen_through_py",
        "i8",
        ("f8[:,:]", "f8", "f8", "f8[:,:]", "f8", "f8", "f8", "b1[:]"),
    ),
    "memory_step": (
        "iaco_dwa._clear_kernels",
        "_memory_step_py",
        "i8",
        (
            "f8[:,:]",
            "f8[:]",
            *("f8",) * 2,
            "f8[:,:]",
            *("f8",) * 6,
            "i8",
            "b1[:,:]",
            "f8[:,:]",
            *("f8",) * 5,
            "f8[:,:]",
            "f8[:]",
        ),
    ),
    "sight": (
        "iaco_dwa._sight_kernels",
        "_sight_py",
        "b1",
        (*("f8",) * 5, "f8[:]", "b1[:,:]", "f8[:,:]", "f8[:,:]"),
    ),
    "look_ahead": (
        "iaco_dwa._sight_kernels",
        "_look_ahead_py",
        "void",
        (
            "f8",
            "f8",
            "f8[:,:]",
            "f8[:]",
            "f8",
            "f8",
            "b1",
            "b1",
            *("f8",) * 3,
            "f8[:]",
            "b1[:,:]",
            "f8[:,:]",
            "f8[:,:]",
            "f8[:]",
        ),
    ),
}

_DTYPES = {
    "f8": np.dtype(np.float64),
    "i8": np.dtype(np.int64),
    "i4": np.dtype(np.int32),
    "b1": np.dtype(bool),
}


def source_key() -> int:
    """A 56-bit hash of the bytes of :data:`SOURCES` (what the compiled module must have been built from)."""
    h = hashlib.sha256()
    for rel in SOURCES:
        h.update((HERE / rel).read_bytes())
    return int.from_bytes(h.digest()[:7], "little")


_loaded: list[Any] = []


def load() -> Any:
    """The compiled module if it is built from this tree's sources and not switched off, else ``None``
    (looked up once a process). ``IACO_DWA_AOT=0`` switches it off."""
    if not _loaded:
        mod = None
        if os.environ.get("IACO_DWA_AOT", "1") != "0":
            try:
                mod = importlib.import_module(f"iaco_dwa.{MODULE}")
            except ImportError:
                mod = None
            if mod is not None and mod.source_key() != source_key():
                mod = None  # built from other sources: the JIT compiles these
        _loaded.append(mod)
    return _loaded[0]


def _checks(args: tuple[str, ...]) -> tuple[tuple[int, Any, int], ...]:
    """``(index, dtype, ndim)`` of each array argument (dtype ``None``: a numpy Generator)."""
    out: list[tuple[int, Any, int]] = []
    for i, a in enumerate(args):
        if a == "gen":
            out.append((i, None, 0))
        elif "[" in a:
            out.append((i, _DTYPES[a[:2]], a.count(":")))
    return tuple(out)


def njit_globals(g: dict[str, Any], names: tuple[str, ...], **options: Any) -> None:
    """Replace the plain functions ``names`` among a module's globals ``g`` by numba functions (``cache=True,
    nogil=True`` and ``options``), once: a kernel compiled later (JIT or ahead of time) finds its helpers by
    name among those globals, and before that the module imports no numba."""
    import numba

    for name in names:
        if not hasattr(g[name], "py_func"):  # not yet a numba function
            g[name] = numba.njit(cache=True, nogil=True, **options)(g[name])


class Kernel:
    """One kernel of :data:`KERNELS`: the compiled one for the arguments it was built for, else ``fallback()``
    (numba's JIT of the same function, made at the first call that needs it)."""

    __slots__ = ("_aot", "_checks", "_direct", "_fallback", "_jit", "name")

    def __init__(self, name: str, fallback: Callable[[], Callable[..., Any]]) -> None:
        self.name = name
        self._fallback = fallback
        self._checks = _checks(KERNELS[name][3])
        self._aot: Any = False  # False: not looked up yet
        self._jit: Any = None
        self._direct: Any = None

    @property
    def compiled(self) -> Callable[..., Any] | None:
        """The ahead-of-time compiled function (``None`` when the module is not used)."""
        if self._aot is False:
            mod = load()
            self._aot = None if mod is None else getattr(mod, self.name)
        return self._aot

    def jit(self) -> Callable[..., Any]:
        """The fallback (made once)."""
        if self._jit is None:
            self._jit = self._fallback()
        return self._jit

    def direct(self) -> Callable[..., Any]:
        """The compiled function when built, else the fallback, without :meth:`__call__`'s per-call check of the
        arguments: for callers that make every array with the built types themselves (found once)."""
        if self._direct is None:
            self._direct = self.compiled or self.jit()
        return self._direct

    def fits(self, args: tuple[Any, ...]) -> bool:
        """Whether every array argument has the dtype, dimensions and C layout the compiled code reads."""
        for i, dt, nd in self._checks:
            a = args[i]
            if dt is None:
                if type(a) is not np.random.Generator:
                    return False
            elif type(a) is not np.ndarray or a.dtype != dt or a.ndim != nd or not a.flags.c_contiguous:
                return False
        return True

    def __call__(self, *args: Any) -> Any:
        fn = self.compiled
        if fn is not None and self.fits(args):
            return fn(*args)
        return self.jit()(*args)


def _numba_type(spec: str, types: Any) -> Any:
    if spec == "gen":
        return types.NumPyRandomGeneratorType("gen")
    base = {
        "f8": types.float64,
        "i8": types.int64,
        "i4": types.int32,
        "b1": types.boolean,
        "void": types.void,
    }[spec[:4] if spec == "void" else spec[:2]]
    nd = spec.count(":")
    return base if nd == 0 else types.Array(base, nd, "C")


def build(out_dir: Path | None = None, verbose: bool = False) -> Path:
    """Compile :data:`KERNELS` with ``numba.pycc`` into ``out_dir`` (default: the package); returns the file.

    The module is built in a temporary folder and moved into place in one step, so a process that has the
    old one loaded, or a second build running at the same time, never sees half a file.
    """
    import tempfile
    import warnings

    from numba import types

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numba.pycc is "pending deprecation" in numba 0.57-0.68
        from numba.pycc import CC

    from iaco_dwa import _clear_kernels, _dwa_kernels, _kernels, _sight_kernels
    from iaco_dwa.colony import walk

    walk.inline_helpers()
    _kernels.jit_helpers()
    _dwa_kernels.jit_helpers()
    _sight_kernels.jit_helpers()
    _clear_kernels.jit_helpers()
    out_dir = HERE if out_dir is None else Path(out_dir)
    key = source_key()
    with tempfile.TemporaryDirectory(dir=out_dir, prefix=".aot-build-") as tmp:
        cc = CC(MODULE)
        cc.output_dir = tmp
        cc.verbose = verbose
        for name, (module, func, result, args) in KERNELS.items():
            fn = getattr(importlib.import_module(module), func)
            sig = _numba_type(result, types)(*(_numba_type(a, types) for a in args))
            cc.export(name, sig)(fn)
        cc.export("source_key", types.int64())(_constant(key))
        cc.compile()
        built = Path(tmp) / cc.output_file
        target = out_dir / cc.output_file
        os.replace(built, target)
    return target


def _constant(value: int) -> Callable[[], int]:
    def source_key() -> int:
        return value

    return source_key


def main(argv: list[str] | None = None) -> int:
    """``python -m iaco_dwa.aot [DIR]``: build the compiled kernels (into the package by default)."""
    import time

    argv = sys.argv[1:] if argv is None else argv
    t0 = time.perf_counter()
    path = build(Path(argv[0]) if argv else None)
    print(f"compiled kernels: {path} ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
