"""Run the benchmarks: ``python -m experiments.bench [NAME ...]``."""

from __future__ import annotations

import importlib
import pkgutil
import sys
import time
from pathlib import Path

import experiments.bench as pkg


def main(argv: list[str]) -> int:
    names = sorted(
        m.name[len("bench_") :] for m in pkgutil.iter_modules(pkg.__path__) if m.name.startswith("bench_")
    )
    chosen = argv or names
    unknown = [n for n in chosen if n not in names]
    if unknown:
        print(
            f"bench: error: unknown benchmark(s) {', '.join(unknown)} (known: {', '.join(names)})",
            file=sys.stderr,
        )
        return 2
    out = Path("runs/bench")
    out.mkdir(parents=True, exist_ok=True)
    for n in chosen:
        print(f"\n=== bench {n}", flush=True)
        t0 = time.perf_counter()
        importlib.import_module(f"experiments.bench.bench_{n}").main(out)
        print(f"=== bench {n}: {time.perf_counter() - t0:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
