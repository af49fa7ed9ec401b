"""The command line answers at once (issue 17): building its parser (``iaco-dwa --help``) imports none of the
heavy libraries; a command imports what it needs when it runs (``python -m experiments.bench rtf`` times it)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

HEAVY = (
    "scipy",
    "numba",
    "matplotlib",
    "mujoco",
    "dm_control",
    "tqdm",
    "mcap",
    "sim.episode",
    "iaco_dwa.grid",
)


def _imported_after(code: str, modules: tuple[str, ...] = HEAVY) -> list[str]:
    probe = f"import sys\n{code}\nprint(','.join(m for m in {modules!r} if m in sys.modules))"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p),
    }
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    )
    return [m for m in out.stdout.strip().split(",") if m]


def test_building_the_parser_imports_no_heavy_library() -> None:
    assert _imported_after("from experiments.cli import build_parser\nbuild_parser()") == []


def test_the_experiment_command_still_lists_its_experiments(capsys) -> None:
    from experiments.cli import main

    assert main(["experiment"]) == 2  # no name: its help, with every registered experiment
    out = capsys.readouterr().out
    assert all(name in out for name in ("table1", "table4", "table5", "table6"))


def test_a_planner_name_resolves_without_importing_its_agent_until_made() -> None:
    code = "from sim.planners import BUILTIN\nassert list(BUILTIN)[:2] == ['iaco-dwa', 'astar-dwa']"
    assert _imported_after(code) == []  # names and descriptions only: no numpy/scipy/numba agent yet
    assert _imported_after(code + "\nimport sim.agents.idwa") != []  # the probe sees an agent's imports


def test_plan_imports_neither_numba_nor_scipy(compiled_kernels: object, tmp_path: Path) -> None:
    """With the kernels compiled ahead of time (iaco_dwa/aot.py) a plan needs neither numba nor scipy."""
    import numpy as np

    from iaco_dwa.benchmarks import classic_20x20

    m = tmp_path / "classic.txt"
    np.savetxt(m, classic_20x20().occupancy.astype(int), fmt="%d")

    def plan(algo: str) -> list[str]:
        args = ["plan", "--map", str(m), "--start", "0,0", "--goal", "19,19", "--algo", algo]
        quiet = "import contextlib, io\nfrom experiments.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):"
        return _imported_after(f"{quiet}\n    assert main({args!r}) == 0")

    for algo in ("iaco", "iaco-ls"):
        assert [x for x in plan(algo) if x in ("scipy", "numba", "matplotlib", "mujoco")] == []
    assert "scipy" in plan("astar")  # the probe sees them where a planner needs them: A* searches with scipy


def test_an_episode_without_log_imports_neither_numba_nor_mcap(compiled_kernels: object) -> None:
    """The carton room (no --log, no mapping, no video): numba, the MCAP/protobuf log modules, OpenCV and
    scipy.ndimage stay unimported (the compiled kernels, the lazy imports of sim/outputs and sim/mapping, and
    GridMap.inflate's own dilation)."""
    code = (
        "import contextlib, io\nfrom experiments.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
        "    main(['run', 'carton_room', '--quiet'])"
    )
    out = _imported_after(code, ("numba", "mcap", "google.protobuf", "cv2", "scipy.ndimage", "sim.episode"))
    assert out == ["sim.episode"]  # the probe sees the episode it ran, and nothing of the rest
