"""Shared test set-up: headless GL, hypothesis profile, benchmark data location."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is imported: set before any test imports it

from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "default", deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(scope="session")
def benchmarks() -> Path:
    """The shared benchmark folder (``../shared/benchmarks`` or ``$IACO_DWA_BENCHMARKS``)."""
    from iaco_dwa.benchmarks import benchmarks_dir
    from iaco_dwa.errors import ScenarioError

    try:
        return benchmarks_dir()
    except ScenarioError as e:
        pytest.skip(str(e))
