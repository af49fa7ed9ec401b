"""What the closed-loop benchmark commands (``bench barn|rooms|dynabarn``) share: their checks before anything
runs, and running their episodes one by one, on spawned local processes or on Ray."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from iaco_dwa.errors import ParameterError

__all__ = ["check_run", "run_jobs"]


def check_run(
    planners: Sequence[str], params: dict[str, Any] | None, workers: int, limit: int | None
) -> None:
    """Every planner resolves and takes its ``planner.*`` overrides; ``workers`` and ``limit`` are counts.

    Raises:
        ScenarioError: for a planner that resolves to nothing; ParameterError otherwise.
    """
    from experiments.bench.barn import check_planners

    check_planners(planners, params or {})
    if workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {workers}")
    if limit is not None and limit < 1:
        raise ParameterError(f"--limit must be >= 1, got {limit}")


def run_jobs(
    job: Callable[[Any], Any], jobs: Sequence[Any], workers: int, ray_address: str | None = None,
    on_result: Callable[[Any], None] | None = None,
) -> list[Any]:  # fmt: skip
    """``job`` of every one of ``jobs``: in this process (``workers == 1`` without Ray), else on the pool of
    :func:`experiments.sweep.make_pool` (spawned processes, or Ray actors at ``ray_address``); in the order they
    finish, each handed to ``on_result`` as it comes."""
    runs: list[Any] = []
    if workers == 1 and ray_address is None:
        results: Any = map(job, jobs)
        pool = None
    else:
        from experiments.sweep import make_pool

        pool = make_pool(workers, ray_address)
        results = pool.imap_unordered(job, jobs)
    try:
        for r in results:
            runs.append(r)
            if on_result is not None:
                on_result(r)
    finally:
        if pool is not None:
            pool.terminate()
    return runs
