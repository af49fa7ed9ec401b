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
def compiled_kernels() -> object:
    """The ahead-of-time compiled kernels of :mod:`iaco_dwa.aot`, built into the package first if they are not
    (``make setup`` builds them; a build here takes ~10-20 s)."""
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
