"""Shared test set-up: headless GL, hypothesis profile, benchmark data location."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is imported: set before any test imports it

from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# ci (the default, `make test`): derandomized, so every run tries the same examples and a failure reproduces,
# with 200 examples a property (tests that are slow per example set their own, lower, max_examples).
# thorough (`make bench`: pytest --hypothesis-profile=thorough): random examples, 5x as many, a new draw each run.
_COMMON = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", max_examples=200, derandomize=True, **_COMMON)  # type: ignore[arg-type]
settings.register_profile("thorough", max_examples=1000, derandomize=False, **_COMMON)  # type: ignore[arg-type]
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def benchmarks() -> Path:
    """The shared benchmark folder (``../shared/benchmarks`` or ``$IACO_DWA_BENCHMARKS``)."""
    from iaco_dwa.benchmarks import benchmarks_dir
    from iaco_dwa.errors import ScenarioError

    try:
        return benchmarks_dir()
    except ScenarioError as e:
        pytest.skip(str(e))


@pytest.fixture(scope="session")
def compiled_native() -> object:
    """The C build of the native control callback (:mod:`sim.native_c`), compiled into the package first if it
    is not built from this tree's source (``make setup`` builds it; a build here takes ~1 s)."""
    from sim import native_c

    lib, why = native_c.load()
    if lib is None:
        assert os.environ.get(native_c.ENV, "1") != "0", (
            f"the tests need the C callback: unset {native_c.ENV}"
        )
        native_c.build()
        native_c._loaded.clear()
        lib, why = native_c.load()
    assert lib is not None, f"the C callback was built but does not load: {why}"
    return lib


@pytest.fixture(scope="session")
def compiled_kernels(compiled_native: object) -> object:
    """The ahead-of-time compiled kernels of :mod:`iaco_dwa.aot`, built into the package first if they are not
    (``make setup`` builds them; a build here takes ~10-20 s), and the C control callback (``compiled_native``)
    that ``make setup`` builds beside them."""
    import importlib

    from iaco_dwa import aot

    mod = aot.load()
    if mod is None:
        assert os.environ.get("IACO_DWA_AOT", "1") != "0", (
            "the tests need the compiled kernels: unset IACO_DWA_AOT"
        )
        aot.build()
        importlib.invalidate_caches()  # the folder listing the import system keeps may predate the file
        aot._loaded.clear()
        mod = aot.load()
    assert mod is not None, "the compiled kernels were built but do not load"
    return mod
