"""The Gymnasium ids (optional extra ``gym``): check_env, observations inside their spaces, render, errors."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import sim.gym_env  # noqa: E402,F401  (registers the ids)
from iaco_dwa.errors import IacoDwaError, ScenarioError  # noqa: E402

# Gymnasium recommends actions normalised to [-1, 1]; ours are (v [m/s], w [rad/s]) by design
ACTION_UNITS = "symmetric and normalized space"


def checked(env_id: str, render: bool = False, **kwargs: object) -> None:
    """check_env passes, with no warning but the one about the action's units."""
    env = gym.make(env_id, **kwargs)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped, skip_render_check=not render)
        unexpected = [str(w.message) for w in caught if ACTION_UNITS not in str(w.message)]
        assert unexpected == []
    finally:
        env.close()


def test_check_env_carton_room_and_scenario() -> None:
    checked("IacoDwa/CartonRoom-v0")
    checked("IacoDwa/Scenario-v0", scenario="carton_crossing", params={"fault.range_dropout": 0.1})


def test_check_env_barn(benchmarks) -> None:
    checked("IacoDwa/Barn-v0", world=0)
    env = gym.make("IacoDwa/Barn-v0", world=6)
    assert env.unwrapped.env.world.scenario.name == "barn_006"
    env.close()


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        ("IacoDwa/CartonRoom-v0", {"reward": "progress"}),
        ("IacoDwa/Scenario-v0", {"scenario": "corridor_headon", "params": {"fault.push_at": 1.0,
                                 "fault.push_force": 40.0}}),
    ],
)  # fmt: skip
def test_random_rollout_stays_in_its_space(env_id: str, kwargs: dict) -> None:
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(0)
    obs, info = env.reset(seed=0)
    episodes, outcomes = 1, []
    for _ in range(200):
        assert env.observation_space.contains(obs)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward)
        if terminated or truncated:
            outcomes.append(info["outcome"])
            assert (info["outcome"] == "timeout") == truncated
            obs, info = env.reset()
            episodes += 1
    assert env.observation_space.contains(obs)
    assert set(outcomes) <= {"reached", "collision", "stuck", "timeout"}
    env.close()


def test_module_form_seeds_and_termination() -> None:
    env = gym.make("sim.gym_env:IacoDwa/CartonRoom-v0")
    a, _ = env.reset(seed=5)
    b, _ = env.reset(seed=5)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    while True:
        _, reward, terminated, truncated, info = env.step(np.array([0.3, 0.0]))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["outcome"] == "collision" and reward == 0.0
    with pytest.raises(IacoDwaError, match="reset"):
        env.unwrapped.step(np.array([0.0, 0.0]))
    env.close()


def test_errors() -> None:
    with pytest.raises(ScenarioError, match="scenario="):
        gym.make("IacoDwa/Scenario-v0")
    with pytest.raises(ScenarioError, match="unknown scenario"):
        gym.make("IacoDwa/Scenario-v0", scenario="no_such_room")
    with pytest.warns(UserWarning, match="render_modes"), pytest.raises(ScenarioError, match="render_mode"):
        gym.make("IacoDwa/CartonRoom-v0", render_mode="ansi")


@pytest.mark.render
def test_rgb_array_renders_offscreen() -> None:
    from sim.render import probe_gl

    if not probe_gl().available:
        pytest.skip("no offscreen GL backend")
    env = gym.make("IacoDwa/CartonRoom-v0", render_mode="rgb_array", width=96, height=64)
    env.reset(seed=0)
    first = env.render()
    env.step(np.array([0.3, 1.0]))
    frame = env.render()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8 and frame.std() > 5
    assert first is not frame
    env.close()
    assert env.unwrapped._renderer is None
    # Gymnasium's own render checks (every declared render mode, through the spec)
    checked("IacoDwa/CartonRoom-v0", render=True)
