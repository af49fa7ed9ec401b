"""sim.make_env: a dm_env environment of any scenario (specs before reset, fixed shapes, termination, seeds)."""

from __future__ import annotations

import dataclasses
import math

import dm_env
import numpy as np
import pytest

import sim
from iaco_dwa.errors import IacoDwaError, ParameterError, ScenarioError
from iaco_dwa.grid import GridMap
from sim.agents import Action, Observation
from sim.env import OBSERVATION_KEYS, NavigationEnv, RewardParams, make_env
from sim.episode import run_episode
from sim.scenarios import Scenario, get_scenario, scenario_names


def open_field(**kw: object) -> Scenario:
    """A 4 m x 4 m empty room: the goal 1.5 m straight ahead of the start."""
    fields: dict = dict(name="open", description="empty", grid=GridMap(np.zeros((40, 40), bool), 0.1),
                        start=(1.0, 2.0, 0.0), goal=(2.5, 2.0), goal_tolerance=0.2, time_limit=20.0)  # fmt: skip
    fields.update(kw)
    return Scenario(**fields)


def in_spec(env: NavigationEnv, obs: dict) -> None:
    spec = env.observation_spec()
    assert list(obs) == list(spec) == list(OBSERVATION_KEYS)
    for k, s in spec.items():
        s.validate(obs[k])  # shape, dtype and bounds (raises otherwise)


def drive(env: NavigationEnv, action: tuple[float, float], steps: int = 10_000) -> list[dm_env.TimeStep]:
    out = [env.reset()]
    for _ in range(steps):
        out.append(env.step(action))
        if out[-1].last():
            break
    return out


def test_specs_before_reset_and_lazy_export() -> None:
    env = sim.make_env("carton_room")
    spec = env.observation_spec()  # before reset: run_episode's task raised AttributeError here
    assert {k: s.shape for k, s in spec.items()} == {
        "scan": (180,), "goal": (2,), "plan": (2,), "velocity": (2,), "pose": (3,)
    }  # fmt: skip
    robot = env.world.robot
    a = env.action_spec()
    assert a.shape == (2,)
    np.testing.assert_allclose(a.maximum, [robot.max_speed, robot.max_yaw_rate])
    np.testing.assert_allclose(a.minimum, [-robot.max_speed, -robot.max_yaw_rate])
    assert np.all(spec["scan"].maximum == env.world.scan.max_range) and np.all(spec["scan"].minimum == 0)
    assert env.discount_spec().shape == () and env.reward_spec().shape == ()


def test_fixed_shapes_and_out_of_range_value() -> None:
    # a 1 m ring in the carton room: most beams see nothing, and read exactly max_range
    env = make_env("carton_room", params={"scan.max_range": 1.0, "scan.min_range": 0.1})
    steps = drive(env, (0.3, 0.4), steps=60)
    for ts in steps:
        in_spec(env, ts.observation)
    scans = np.array([ts.observation["scan"] for ts in steps])
    assert scans.shape == (len(steps), 180)
    assert (scans == 1.0).any() and (scans < 1.0).any()


def test_goal_and_plan_in_body_frame() -> None:
    env = make_env("carton_room")
    obs = env.reset().observation
    x, y, yaw = obs["pose"]
    sc = env.world.scenario
    c, s = math.cos(yaw), math.sin(yaw)
    gx, gy = obs["goal"]
    np.testing.assert_allclose([x + c * gx - s * gy, y + s * gx + c * gy], sc.goal, atol=1e-9)
    # the plan is astar-dwa's: A* on the inflated grid, key-node optimised; its next point is a key node
    assert env.plan is not None and env.plan.success
    px, py = obs["plan"]
    nxt = np.array([x + c * px - s * py, y + s * px + c * py])
    assert np.min(np.hypot(*(np.asarray(env.plan.waypoints) - nxt).T)) < 1e-9


def test_same_seed_same_observations() -> None:
    noisy = {"scan.noise_std": 0.02, "scan.dropout": 0.1}
    a, b, c = (make_env("carton_room", seed=s, params=noisy) for s in (3, 3, 4))
    ra, rb, rc = (drive(e, (0.2, 0.3), steps=15) for e in (a, b, c))
    for ta, tb in zip(ra, rb, strict=True):
        for k in OBSERVATION_KEYS:
            np.testing.assert_array_equal(ta.observation[k], tb.observation[k])
    assert not np.array_equal(ra[5].observation["scan"], rc[5].observation["scan"])
    # reset(seed) starts again from that seed, on the same environment
    again = a.reset(seed=3)
    np.testing.assert_array_equal(again.observation["scan"], ra[0].observation["scan"])


def test_reset_restores_what_a_fault_changed_in_the_model() -> None:
    env = make_env(open_field(), params={"fault.torque_cut_at": 0.3, "fault.torque_cut_factor": 0.05})
    fresh = np.array(env.world.physics.model.actuator_forcerange)
    first = drive(env, (0.5, 0.0), steps=12)
    assert not np.array_equal(env.world.physics.model.actuator_forcerange, fresh)  # the cut is in the model
    env.reset()
    np.testing.assert_array_equal(env.world.physics.model.actuator_forcerange, fresh)
    second = drive(env, (0.5, 0.0), steps=12)
    for ta, tb in zip(first, second, strict=True):
        np.testing.assert_array_equal(ta.observation["pose"], tb.observation["pose"])


def test_termination_reasons() -> None:
    env = make_env("carton_room")
    last = drive(env, (0.3, 0.0))[-1]
    assert env.outcome == "collision" and last.step_type == dm_env.StepType.LAST and last.discount == 0.0

    env = make_env(open_field())
    steps = drive(env, (0.5, 0.0))
    assert env.outcome == "reached" and steps[-1].reward == 1.0 and steps[-1].discount == 0.0
    assert all(ts.reward == 0.0 and ts.discount == 1.0 for ts in steps[1:-1])

    env = make_env(open_field(time_limit=2.0))
    steps = drive(env, (0.0, 0.0))
    assert env.outcome == "timeout" and steps[-1].last() and steps[-1].discount == 1.0  # a truncation
    assert len(steps) == 1 + 20

    env = make_env(open_field(), params={"episode.stuck_window": 2.0})
    drive(env, (0.0, 0.0))
    assert env.outcome == "stuck"
    # a step after the last one starts a new episode, as dm_env asks
    assert env.step((0.0, 0.0)).first() and env.outcome is None


def test_progress_reward() -> None:
    rp = RewardParams(mode="progress", per_metre=2.0, per_second=-0.1, reached=5.0)
    env = make_env(open_field(), reward=rp)
    steps = drive(env, (0.5, 0.0))
    x = np.array([ts.observation["pose"][0] for ts in steps])
    moved = np.diff(x)[:-1]  # straight at the goal: progress along the plan is progress in x
    rewards = np.array([ts.reward for ts in steps[1:-1]])
    np.testing.assert_allclose(rewards, 2.0 * moved - 0.01, atol=2e-3)
    assert env.outcome == "reached" and steps[-1].reward > 4.9
    with pytest.raises(ParameterError):
        make_env("carton_room", reward="dense")
    env = make_env("carton_room", reward="progress")
    drive(env, (0.3, 0.0))
    assert env.outcome == "collision"


def test_every_scenario_moving_and_faults_work() -> None:
    for name in scenario_names():
        env = make_env(name, params={"fault.range_dropout": 0.2, "fault.dead_width": 1.0})
        ts = env.reset()
        in_spec(env, ts.observation)
        for _ in range(3):
            ts = env.step((0.2, 0.1))
            in_spec(env, ts.observation)
        assert env.observation_spec()["scan"].shape == (env.world.scan.count,)
    env = make_env("carton_crossing")
    drive(env, (0.0, 0.0), steps=30)
    assert env.world.hooks  # the moving obstacles are a hook of the world
    mapped = make_env(get_scenario("carton_room").with_(mapping=True))
    in_spec(mapped, mapped.reset().observation)
    assert mapped.plan is not None and mapped.plan.success


def test_toml_and_barn_scenarios(tmp_path, benchmarks) -> None:
    (tmp_path / "room.map").write_text("\n".join(["." * 30] * 20))
    (tmp_path / "room.toml").write_text(
        'resolution = 0.1\nmap = "room.map"\nstart = [0.5, 0.5, 0.0]\ngoal = [2.5, 1.5]\n'
        '[params]\n"moving.obstacles" = [[1.5, 0.3, 1.5, 1.7, 0.3, 0.15, 0.0]]\n'
    )
    env = make_env(tmp_path / "room.toml")
    env.reset()
    assert [name for _, name, _ in env.events] == ["moving_start"]
    steps = drive(env, (0.0, 0.0), steps=20)
    in_spec(env, steps[-1].observation)
    barn = make_env("barn:0")
    assert barn.observation_spec()["scan"].shape == (360,)  # BARN_PARAMS: 360 rays
    in_spec(barn, barn.reset().observation)


def test_errors() -> None:
    with pytest.raises(ScenarioError, match="unknown scenario"):
        make_env("no_such_room")
    with pytest.raises(ScenarioError, match="barn:ID"):
        make_env("barn:x")
    with pytest.raises(IacoDwaError):
        make_env("carton_room", params={"dwa.no_such_field": 1.0})
    with pytest.raises(ParameterError):
        make_env("carton_room", discount=1.5)
    env = make_env("carton_room")
    env.reset()
    for bad in ((math.nan, 0.0), (0.1,), "fast"):
        with pytest.raises(ParameterError, match="action"):
            env.step(bad)
    ts = env.step((99.0, -99.0))  # outside the limits: clipped
    assert ts.mid()


@dataclasses.dataclass
class Replay:
    """An agent that sends recorded commands (the same trajectory through run_episode and the env)."""

    cmds: list[tuple[float, float]]
    name: str = "replay"
    plan: object = None

    def reset(self, *args: object) -> None:
        self.k = 0

    def act(self, obs: Observation) -> Action:
        v, w = self.cmds[min(self.k, len(self.cmds) - 1)]
        self.k += 1
        return Action(v, w, (0.0, 0.0))


def test_env_drives_the_world_run_episode_drives() -> None:
    sc = get_scenario("carton_room").with_(time_limit=3.0)
    cmds = [(0.25, 0.3 * math.sin(0.3 * k)) for k in range(30)]
    result = run_episode(sc, agent=Replay(cmds))
    env = make_env(sc)
    poses = [env.reset().observation["pose"]]
    for c in cmds:
        ts = env.step(c)
        poses.append(ts.observation["pose"])
        if ts.last():
            break
    assert env.outcome == result.outcome == "timeout"
    np.testing.assert_allclose(np.array(poses), result.trajectory[:, 1:4], atol=1e-12)
