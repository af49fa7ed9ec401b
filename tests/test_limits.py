"""The parameters' limits (iaco_dwa/limits.py) and the work limits (iaco_dwa/work.py, sim/work.py).

The hypothesis tests draw every limited field's value across its whole range, at its ends and just outside
them, and assert a clean error or a run that ends within its limits; the episodes run in one subprocess with
an address-space limit, timing each case (the CI profile is derandomized; ``IACO_DWA_FUZZ_EXAMPLES`` draws
more).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from iaco_dwa.dwa import DWAParams
from iaco_dwa.errors import IacoDwaError, ParameterError
from iaco_dwa.grid import GridMap, load_map
from iaco_dwa.limits import Limit, field_limits
from iaco_dwa.work import DWA_POINTS, MAP_FILE_BYTES, dwa_points
from sim.episode import PARAM_GROUPS, _configs
from sim.parameters import parameter_groups, parameters_markdown
from sim.scenarios import BARN_PARAMS, MOVING_PARAMS, Scenario, get_scenario, scenario_names
from sim.work import check_episode_work

ROOT = Path(__file__).resolve().parents[1]
GROUPS = dict(parameter_groups())


def test_doc_matches_the_code() -> None:
    assert (ROOT / "docs" / "parameters.md").read_text() == parameters_markdown(), (
        "docs/parameters.md is stale: python -m sim.parameters > docs/parameters.md"
    )


def test_every_group_and_numeric_field_has_limits() -> None:
    # planner.*: each planner's own Params (docs/agents.md), not a group of this package
    assert set(GROUPS) == set(PARAM_GROUPS) - {"planner"}
    for group, defaults in GROUPS.items():
        limited = dict(field_limits(type(defaults)))
        for f in dataclasses.fields(defaults):
            v = getattr(defaults, f.name)
            numeric = (isinstance(v, int | float) and not isinstance(v, bool)) or f.name == "tau0"
            if numeric:
                assert f.name in limited, f"{group}.{f.name} has no limits"
        for name, lim in limited.items():
            v = getattr(defaults, name)
            assert v is None or lim.holds(v), f"the default {group}.{name} = {v} is outside {lim.text()}"


def _check(s: Scenario) -> None:
    cfg, _, _, opts = _configs(s)
    check_episode_work(s, s.planner, cfg, opts)


@pytest.mark.parametrize("name", scenario_names())
def test_every_registered_scenario_is_within_the_limits(name: str) -> None:
    _check(get_scenario(name))


def test_barn_moving_and_sweep_parameters_are_within_the_limits() -> None:
    base = get_scenario("u_trap")
    for params in (BARN_PARAMS, MOVING_PARAMS, {"aco.n_ants": 30}, {"agent.safety_margin": 0.05}):
        _check(base.with_(params=params))


def _open_room() -> Scenario:
    grid = GridMap(np.zeros((20, 20), dtype=bool), resolution=0.1)
    return Scenario("room", "2 x 2 m", grid, (0.5, 1.0, 0.0), (1.5, 1.0), time_limit=1.0)


# the issue's cases: each is one error naming the field, raised before the scene is built
ISSUE_CASES = [
    ({"dwa.horizon": 1e6}, "DWAParams.horizon must lie in (0, 60] s"),
    ({"dwa.v_resolution": 1e-9}, "DWAParams.v_resolution must lie in [0.0001, 5] m/s"),
    ({"dwa.dt": 1e-9}, "DWAParams.dt must lie in [0.0001, 1] s"),
    ({"dwa.v_resolution": 1e-4, "dwa.horizon": 30.0}, "one DWA decision would roll out"),
    ({"scan.count": 10_000_000}, "RangeRingParams.count must lie in [1, 4096]"),
    ({"episode.physics_dt": 1e-9}, "EpisodeOptions.physics_dt must lie in [0.0001, 0.01] s"),
    ({"aco.n_ants": 1_000_000_000}, "ACOParams.n_ants must lie in [1, 10000]"),
    ({"aco.n_ants": 10_000, "aco.n_iterations": 1000}, "aco.n_ants x aco.n_iterations"),
    ({"episode.control_dt": 1.0}, "episode.control_dt (1 s) is longer than time_limit (0.5 s)"),
]


@pytest.mark.parametrize(("params", "needle"), ISSUE_CASES)
def test_issue_cases_are_one_error_naming_the_field(params: dict[str, Any], needle: str) -> None:
    s = _open_room().with_(params=params, time_limit=0.5)
    with pytest.raises(ParameterError, match=".*") as e:
        _check(s)
    assert needle in str(e.value) and "\n" not in str(e.value)
    assert str(e.value).startswith("scenario room: ")


def test_physics_steps_and_colony_memory_are_bounded() -> None:
    s = _open_room().with_(params={"episode.physics_dt": 1e-4}, time_limit=3600.0)
    with pytest.raises(ParameterError, match="physics steps"):
        _check(s)
    big = GridMap(np.zeros((1000, 1000), dtype=bool), resolution=0.05)
    s = Scenario("big", "", big, (1.0, 1.0, 0.0), (2.0, 2.0), params={"aco.n_ants": 300})
    with pytest.raises(ParameterError, match="GiB of ant buffers"):
        _check(s)


def test_a_scene_of_too_many_boxes_is_refused_before_it_is_built() -> None:
    occ = np.random.default_rng(0).random((1000, 1000)) < 0.05
    occ[:10, :10] = False
    s = Scenario("dense", "", GridMap(occ, resolution=0.05), (0.25, 49.75, 0.0), (0.3, 49.7), walls=False)
    with pytest.raises(ParameterError, match="boxes in the MuJoCo scene"):
        _check(s)


def test_map_files_are_read_up_to_a_bound(tmp_path: Path) -> None:
    with pytest.raises(IacoDwaError, match="too large for a map file"):
        load_map("/dev/zero")
    big = tmp_path / "big.txt"
    with big.open("wb") as f:
        f.truncate(MAP_FILE_BYTES + 1)
    with pytest.raises(IacoDwaError, match="too large for a map file"):
        load_map(big)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    with pytest.raises(IacoDwaError, match="is a FIFO"):
        load_map(fifo)


def test_dwa_points_bound_the_real_candidate_set() -> None:
    from iaco_dwa.dwa import RobotState
    from iaco_dwa.dwa.trajectories import candidates

    for p in (DWAParams(), DWAParams(v_min=-0.2, v_resolution=0.001), DWAParams(dt=0.0005)):
        for v in (0.0, 0.25, 0.5):
            n = len(candidates(RobotState(0, 0, 0, v, 0.1), p, True)[0])
            assert n * p.steps <= dwa_points(p) <= DWA_POINTS


# ------------------------------------------------------------------ hypothesis: every field, whole range
FIELDS = [(g, name, lim) for g, d in GROUPS.items() for name, lim in field_limits(type(d))]
INT_FIELDS = {(g, f.name) for g, d in GROUPS.items() for f in dataclasses.fields(d) if f.type == "int"}


def _values(lim: Limit, integer: bool) -> st.SearchStrategy[float]:
    """Its ends, just outside them, and values across the range (log-uniform when it spans decades)."""
    lo, hi = lim.lo, lim.hi
    top = hi if math.isfinite(hi) else 1e6
    edges = [lo, top, lo - max(abs(lo), 1.0) * 1e-3, top + max(abs(top), 1.0) * 1e-3, -1e9, 1e9]
    inside = st.floats(lo, top)
    if lo > 0 and top / lo > 100:
        inside = st.floats(math.log10(lo), math.log10(top)).map(lambda e: 10.0**e)
    out = st.one_of(st.sampled_from(edges), inside)
    return out.map(lambda v: float(round(v))) if integer else out


@st.composite
def one_field(draw: st.DrawFn) -> tuple[str, float]:
    g, name, lim = draw(st.sampled_from(FIELDS))
    return f"{g}.{name}", draw(_values(lim, (g, name) in INT_FIELDS))


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(one_field())
def test_every_value_is_refused_cleanly_or_loads(case: tuple[str, float]) -> None:
    key, value = case
    try:
        _check(_open_room().with_(params={key: value}))
    except IacoDwaError as e:
        assert "\n" not in str(e)


def _fuzz_cases(n: int) -> list[tuple[str, float]]:
    out: list[tuple[str, float]] = []

    @settings(max_examples=n, deadline=None, derandomize=True, database=None,
              suppress_health_check=list(HealthCheck))  # fmt: skip
    @given(one_field())
    def collect(case: tuple[str, float]) -> None:
        out.append(case)

    collect()
    return out


RUNNER = """
import json, resource, sys, time
import numpy as np
resource.setrlimit(resource.RLIMIT_AS, (CAP, CAP))
from iaco_dwa.errors import IacoDwaError
from iaco_dwa.grid import GridMap
from sim.episode import run_episode
from sim.scenarios import Scenario
grid = GridMap(np.zeros((20, 20), dtype=bool), resolution=0.1)
room = Scenario("room", "2 x 2 m", grid, (0.5, 1.0, 0.0), (1.5, 1.0), time_limit=1.0)
for key, value in json.loads(sys.argv[1]):
    t = time.perf_counter()
    try:
        r = run_episode(room.with_(params={key: value}))
        what = r.outcome
    except IacoDwaError as e:
        what = "error: " + str(e)
    except MemoryError:
        what = "MemoryError"
    print(json.dumps([key, value, what, time.perf_counter() - t]), flush=True)
"""


def test_accepted_values_run_within_a_time_and_memory_budget() -> None:
    """Episodes (1 s simulated, on a 2 x 2 m room) for drawn values: each ends as an outcome or a clean
    error, under a 4 GB address-space limit and within 60 s of wall time (a loaded 2-core CI machine)."""
    n = int(os.environ.get("IACO_DWA_FUZZ_EXAMPLES", "24"))
    cases = _fuzz_cases(n)
    code = RUNNER.replace("CAP", str(4 * 2**30))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    run = subprocess.run([sys.executable, "-c", code, json.dumps(cases)], capture_output=True, text=True,
                         env=env, timeout=60 * n + 120, cwd=ROOT)  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    rows = [json.loads(ln) for ln in run.stdout.splitlines()]
    assert len(rows) == len(cases)
    for key, value, what, wall in rows:
        assert what != "MemoryError", (key, value)
        assert what.startswith("error: ") or what in ("reached", "collision", "stuck", "timeout", "no_path")
        assert wall < 60.0, (key, value, wall)
