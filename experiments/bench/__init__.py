"""Benchmarks for ``make bench``: every module ``bench_*.py`` here defines ``main(out: Path) -> None``.

Run all: ``python -m experiments.bench``; one: ``python -m experiments.bench NAME`` (e.g. ``aco``).
Results go to ``runs/bench/NAME.md`` as well as the terminal.
"""
