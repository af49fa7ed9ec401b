"""Benchmark: PythonRobotics' DWA demo field with its own limits, driven by the IDWA on the unicycle simulator.

Rows: the paper's IDWA with the demo's limits (``v_min = -0.5`` m/s as in the demo, and ``v_min = 0``), and the
IDWA with the default robot profile's ``dwa.*`` overrides on top of the demo's limits. Per row: the outcome,
time, final distance to the goal, and the longest stretch [s] in which ``(0, 0)`` was chosen as admissible
away from the goal (:func:`iaco_dwa.pythonrobotics.longest_standstill`; issue 14's target: reached, and no
such stretch longer than 2 s).

Run: ``python -m experiments.bench pythonrobotics`` (part of ``make bench``); writes
``runs/bench/pythonrobotics.md``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from experiments.io import write_text
from experiments.tables import Column, to_markdown, to_terminal

COLUMNS = [Column("controller"), Column("outcome"), Column("time_s", "time [s]", ".1f"),
           Column("final_dist_m", "final distance to goal [m]", ".2f"),
           Column("standstill_s", "longest admissible (0,0) away from goal [s]", ".1f"),
           Column("min_v", "min v [m/s]", ".2f")]  # fmt: skip


def _row(name: str, ctl: Any) -> dict[str, Any]:
    from iaco_dwa.pythonrobotics import PR_GOAL, longest_standstill, run_field

    tr = run_field(ctl)
    tol = ctl.params.robot_radius
    x, y = tr.states[-1, :2]
    return {"controller": name, "outcome": tr.outcome, "time_s": tr.time,
            "final_dist_m": math.hypot(PR_GOAL[0] - x, PR_GOAL[1] - y),
            "standstill_s": longest_standstill(tr, PR_GOAL, tol),
            "min_v": float(tr.commands[:, 0].min()) if len(tr.commands) else math.nan}  # fmt: skip


def profile_idwa(profile: str | None = None) -> Any:
    """The IDWA with a robot profile's ``dwa.*`` overrides on the demo's limits (the profile's other groups
    concern the agent, which the unicycle simulator does not run)."""
    from iaco_dwa.dwa import IDWA
    from iaco_dwa.params import replace_checked
    from iaco_dwa.pythonrobotics import pythonrobotics_params
    from sim.profiles import get_profile

    prof = get_profile(profile)
    limits = ("v_max", "v_min", "w_max", "accel_v", "accel_w", "dt", "horizon", "robot_radius")
    dwa = {k[4:]: v for k, v in prof.params.items() if k.startswith("dwa.") and k[4:] not in limits}
    return prof.name, IDWA(replace_checked(pythonrobotics_params(), dwa, f"profile {prof.name}"))


def main(out: Path) -> None:
    from iaco_dwa.dwa import IDWA
    from iaco_dwa.pythonrobotics import pythonrobotics_params

    name, ctl = profile_idwa()
    rows = [
        _row("paper IDWA, demo limits (v_min -0.5)", IDWA(pythonrobotics_params())),
        _row("paper IDWA, demo limits, v_min 0", IDWA(pythonrobotics_params(0.0))),
        _row(f"IDWA with profile {name!r}, demo limits", ctl),
    ]
    print(to_terminal(rows, COLUMNS, title="PythonRobotics DWA field (unicycle)"))
    md = ["# PythonRobotics' DWA demo field (unicycle simulator)\n",
          "Start (0, 0) heading pi/8, goal (10, 10), reached within the 1 m robot radius; the demo's 15 point "
          "obstacles and Config limits. Target (issue 14): reached, no admissible (0, 0) away from the goal for "
          "more than 2 s.\n", to_markdown(rows, COLUMNS)]  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "pythonrobotics.md", "\n".join(md))
    print(f"wrote {out / 'pythonrobotics.md'}")
