"""Benchmarks for ``make bench``: every module ``bench_*.py`` here defines ``main(out: Path) -> None``.

Run all: ``python -m experiments.bench``; one: ``python -m experiments.bench NAME`` (e.g. ``aco``).
Results go to ``runs/bench/NAME.md`` as well as the terminal.

The public benchmarks ``barn`` (:mod:`experiments.bench.barn`) and ``movingai``
(:mod:`experiments.bench.movingai`) live here too but are not ``bench_*`` modules: they are run by
``iaco-dwa bench barn|movingai`` with their own options, not by ``make bench``.
"""
