"""Run the benchmarks: ``python -m experiments.bench [NAME ...]``."""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
import time
from pathlib import Path

# MuJoCo reads MUJOCO_GL when it is imported (as the command line does): headless EGL unless asked otherwise.
# Without it the video measurement of bench_episode found no GL context and timed frames never rendered.
os.environ.setdefault("MUJOCO_GL", "egl")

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
    from experiments.gl import load_mujoco

    problem = load_mujoco()  # a GL backend that cannot load must not stop the benches that need no GL
    if problem:
        print(f"bench: {problem}; the video measurement is skipped", file=sys.stderr)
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
