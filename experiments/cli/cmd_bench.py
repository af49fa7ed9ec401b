"""``iaco-dwa bench barn|rooms|dynabarn|movingai``: the public benchmarks (BARN, rooms and DynaBARN closed loop
in MuJoCo, MovingAI global plans)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from experiments.cli.args import seed_arg
from iaco_dwa.errors import ParameterError

__all__ = ["register"]

RAY_HELP = "run on Ray at ADDRESS ('local': a local Ray; default: $RAY_ADDRESS, else local processes)"


def _names(text: str) -> list[str]:
    names = [s.strip() for s in text.split(",") if s.strip()]
    if not names:
        raise ParameterError(f"--planners needs a comma-separated list of names, got {text!r}")
    return names


def register(sub: Any) -> None:
    p = sub.add_parser(
        "bench",
        help="public benchmarks: BARN, rooms and DynaBARN (closed loop) and MovingAI (global planners)",
    )
    bs = p.add_subparsers(dest="bench", metavar="BENCHMARK")

    m = bs.add_parser("movingai", help="global planners on the MovingAI Dragon Age scenarios")
    m.add_argument("--benchmarks", type=Path, default=None,
                   help="MovingAI folder (default: <shared/benchmarks>/movingai)")  # fmt: skip
    m.add_argument("--planners", default="iaco,iaco-bt,iaco-ls,aco,astar,anyangle",
                   help="comma-separated planner names")  # fmt: skip
    m.add_argument("--maps", default=None, help="only these map stems (comma-separated)")
    m.add_argument("--seed", type=seed_arg, default=0, help="seed of the ant colonies (default 0)")
    m.add_argument("--anyangle-max-free", type=int, default=2100,
                   help="any-angle only on maps with at most this many free cells (default 2100)")  # fmt: skip
    m.add_argument("--out", type=Path, default=Path("runs/movingai"), help="output folder")
    m.add_argument("--force", action="store_true", help="overwrite earlier results")
    m.set_defaults(func=_movingai)

    b = bs.add_parser("barn", help="closed-loop BARN worlds in MuJoCo (the BARN challenge's score)",
                      description="Closed-loop BARN worlds in MuJoCo. Writes barn.csv, barn_challenge.csv (the "
                                  "challenge's run.py columns), barn_summary.csv, barn.md and barn_worst.png.")  # fmt: skip
    b.add_argument("--maps", type=Path, default=None, help="BARN folder (default: <shared/benchmarks>/barn)")
    b.add_argument("--planners", default="iaco-dwa,astar-dwa,dwa-fixed",
                   help="comma-separated closed-loop planners: names (iaco-dwa planners), package.module:Name or "
                        "path/to/file.py:Name (default iaco-dwa,astar-dwa,dwa-fixed)")  # fmt: skip
    b.add_argument("--limit", type=int, default=None, help="only the first N worlds")
    b.add_argument("--workers", type=int, default=1, help="processes or Ray actors (default 1)")
    b.add_argument("--ray", default=None, metavar="ADDRESS", help=RAY_HELP)
    b.add_argument("--seed", type=seed_arg, default=0, help="episode seed (default 0)")
    b.add_argument("--v-top", type=float, default=None,
                   help="top speed for T_opt [m/s] (default: the QBot 2e's 0.7)")  # fmt: skip
    b.add_argument("--profile", default=None,
                   help="robot profile: a name (iaco-dwa profiles) or a .toml file (default: the default profile)")  # fmt: skip
    b.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE",
                   help="override for every episode, on top of the profile and BARN_WORLD (repeatable; "
                        "planner.FIELD sets a field of the planner's Params)")  # fmt: skip
    b.add_argument("--worst", type=int, default=6, help="worst maps drawn in the PNG grid (default 6)")
    b.add_argument("--out", type=Path, default=Path("runs/barn"), help="output folder")
    b.add_argument("--force", action="store_true", help="overwrite earlier results")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=_barn)

    r = bs.add_parser("rooms", help="closed-loop indoor floor plans with doors in MuJoCo (rooms benchmark)")
    r.add_argument(
        "--maps", type=Path, default=None, help="rooms folder (default: <shared/benchmarks>/rooms)"
    )
    r.add_argument("--planners", default="iaco-dwa,astar-dwa", help="comma-separated agent names")
    r.add_argument("--profile", default=None,
                   help="robot profile: a name (iaco-dwa profiles) or a .toml file (default: the default)")  # fmt: skip
    r.add_argument("--limit", type=int, default=None, help="only the first N worlds")
    r.add_argument("--workers", type=int, default=1, help="processes or Ray actors (default 1)")
    r.add_argument("--ray", default=None, metavar="ADDRESS", help=RAY_HELP)
    r.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    r.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE",
                   help="override for every episode, on top of the profile (repeatable)")  # fmt: skip
    r.add_argument("--worst", type=int, default=6, help="worst maps drawn in the PNG grid (default 6)")
    r.add_argument("--out", type=Path, default=Path("runs/rooms"), help="output folder")
    r.add_argument("--force", action="store_true", help="overwrite earlier results")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_rooms)
    d = bs.add_parser("dynabarn", help="closed-loop DynaBARN worlds (moving cylinders) beside Nav2's results")
    d.add_argument("--maps", type=Path, default=None,
                   help="DynaBARN folder with dynabarn.jsonl (default: <shared/benchmarks>/dynabarn)")  # fmt: skip
    d.add_argument("--planners", default="iaco-dwa,astar-dwa", help="comma-separated agent names")
    d.add_argument("--limit", type=int, default=None, help="only the first N worlds")
    d.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    d.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    d.add_argument("--time-scale", default="1", metavar="F[,F...]",
                   help="obstacle speed factor in (0, 10] (default 1: as published; 0.7: the QBot's 0.7 m/s "
                        "against the Jackal's 1.0 m/s); several, e.g. 0.65,0.7,0.75, run each into OUT/x<F>/ "
                        "and compare them in OUT/dynabarn_scales.md")  # fmt: skip
    d.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE",
                   help="scenario override for every episode, on top of the default profile and DYNABARN_PARAMS "
                        "(repeatable)")  # fmt: skip
    d.add_argument("--worst", type=int, default=6, help="worst worlds drawn in the PNG grid (default 6)")
    d.add_argument("--out", type=Path, default=Path("runs/dynabarn"), help="output folder")
    d.add_argument("--force", action="store_true", help="overwrite earlier results")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(func=_dynabarn)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _movingai(args: argparse.Namespace) -> int:
    from experiments.bench.movingai import print_summary, run_movingai, write_outputs
    from experiments.io import check_writable

    planners = _names(args.planners)
    for f in ("movingai.csv", "movingai_summary.csv", "movingai.md"):
        check_writable(args.out / f, args.force)
    maps = _names(args.maps) if args.maps else None
    rows = run_movingai(args.benchmarks, planners, seed=args.seed, anyangle_max_free=args.anyangle_max_free,
                        maps=maps, progress=lambda s: print(s, flush=True))  # fmt: skip
    print(print_summary(rows))
    for path in write_outputs(rows, args.out, force=True).values():
        print(f"wrote {path}")
    return 0


def _barn(args: argparse.Namespace) -> int:
    from experiments.bench.barn import run_barn_command

    return run_barn_command(args, _names(args.planners))


def _rooms(args: argparse.Namespace) -> int:
    from experiments.bench.rooms import run_rooms_command

    return run_rooms_command(args, _names(args.planners))


def _dynabarn(args: argparse.Namespace) -> int:
    from experiments.bench.dynabarn import run_dynabarn_command

    return run_dynabarn_command(args, _names(args.planners))
