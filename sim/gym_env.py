"""Gymnasium environments (the optional extra ``gym``: ``pip install -e '.[gym]'``).

Importing this module registers three ids::

    import gymnasium as gym
    import sim.gym_env  # registers the ids (or: gym.make("sim.gym_env:IacoDwa/CartonRoom-v0"))

    env = gym.make("IacoDwa/CartonRoom-v0")                        # the paper's carton room
    env = gym.make("IacoDwa/Barn-v0", world=0)                     # BARN world 0 (of the 50 on disk)
    env = gym.make("IacoDwa/Scenario-v0", scenario="u_trap")       # any scenario name, .toml path, barn:ID

Every id takes the keywords of :func:`sim.env.make_env` (``seed``, ``params``, ``reward``, ``discount``) and
``render_mode="rgb_array"`` (frames of the ``camera``, ``width`` x ``height``, rendered offscreen in this
process; the renderer is made at the first :meth:`IacoDwaEnv.render` and closed by :meth:`IacoDwaEnv.close`).
Spaces, observations, reward and termination are those of :class:`sim.env.NavigationEnv`: a ``Dict`` of
float64 ``Box`` es (``scan``, ``goal``, ``plan``, ``velocity``, ``pose``), an action ``Box`` ``(v, w)`` in
the robot's units (not normalised to [-1, 1]: Gymnasium's checker warns about that, by design);
``terminated`` for reached, collision and stuck, ``truncated`` for the time limit; ``info["outcome"]`` says
which ("" while running). ``reset(seed=S)`` reseeds the simulation's generator.

Gymnasium 1.x has no plugin entry points any more (the ``gymnasium.envs`` group of gym 0.2x was removed in
1.0), so registration happens on import of this module; the ``module:id`` form of ``gym.make`` imports it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from iaco_dwa.errors import IacoDwaError, ScenarioError
from sim.env import NavigationEnv, RewardParams, make_env
from sim.scenarios import Scenario

__all__ = ["ENV_IDS", "IacoDwaEnv", "barn_env", "register_envs"]

#: The registered ids and the scenario each stands for.
ENV_IDS = {
    "IacoDwa/CartonRoom-v0": "carton_room",
    "IacoDwa/Barn-v0": "barn:WORLD (keyword world, default 0)",
    "IacoDwa/Scenario-v0": "any scenario (keyword scenario: a name, a .toml path or barn:ID)",
}


def _box(spec: Any) -> spaces.Box:
    return spaces.Box(
        low=np.asarray(spec.minimum, dtype=np.float64),
        high=np.asarray(spec.maximum, dtype=np.float64),
        shape=spec.shape,
        dtype=np.float64,
    )


class IacoDwaEnv(gym.Env[dict[str, Any], np.ndarray]):
    """One scenario as a Gymnasium environment (see the module docstring)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 (Gymnasium's)

    def __init__(
        self,
        scenario: str | Path | Scenario | None = None,
        seed: int | None = None,
        params: dict[str, Any] | None = None,
        reward: str | RewardParams = "sparse",
        discount: float = 1.0,
        render_mode: str | None = None,
        camera: str = "top",
        width: int = 480,
        height: int = 480,
    ) -> None:
        if scenario is None:
            raise ScenarioError(
                "IacoDwa/Scenario-v0 needs scenario=NAME (a registered name, a .toml path or barn:ID)"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ScenarioError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.env: NavigationEnv = make_env(
            scenario, seed=seed, params=params, reward=reward, discount=discount
        )
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.env.world.opts.control_dt)}
        self._frame = (camera, width, height)
        self._renderer: Any = None
        obs = self.env.observation_spec()
        self.observation_space = spaces.Dict({k: _box(s) for k, s in obs.items()})
        self.action_space = _box(self.env.action_spec())

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        super().reset(seed=seed)
        ts = self.env.reset(seed=seed)
        return dict(ts.observation), self._info()

    def step(self, action: np.ndarray) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        if self.env.outcome is not None:
            raise IacoDwaError(f"the episode ended ({self.env.outcome}): call reset() before step()")
        ts = self.env.step(action)
        outcome = self.env.outcome
        terminated = outcome is not None and outcome != "timeout"
        return dict(ts.observation), float(ts.reward), terminated, outcome == "timeout", self._info()

    def _info(self) -> dict[str, Any]:
        w = self.env.world
        return {"outcome": self.env.outcome or "", "time": float(w.physics.data.time)}

    def render(self) -> np.ndarray | None:
        """The current frame ``(height, width, 3)`` uint8 (``render_mode="rgb_array"``), else None."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from sim.render import FrameRenderer

            camera, width, height = self._frame
            self._renderer = FrameRenderer(self.env.world.physics.model.ptr, camera, width, height)
        frame: np.ndarray = self._renderer.render(self.env.world.physics.data.ptr)
        return frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.env.close()
        super().close()


def barn_env(world: int = 0, **kwargs: Any) -> IacoDwaEnv:
    """``IacoDwa/Barn-v0``: BARN world ``world`` (by the challenge's rules, :func:`sim.scenarios.barn_scenario`)."""
    return IacoDwaEnv(f"barn:{int(world)}", **kwargs)


def register_envs() -> None:
    """Register :data:`ENV_IDS` with Gymnasium (again: nothing)."""
    entries = {
        "IacoDwa/CartonRoom-v0": ("sim.gym_env:IacoDwaEnv", {"scenario": "carton_room"}),
        "IacoDwa/Barn-v0": ("sim.gym_env:barn_env", {}),
        "IacoDwa/Scenario-v0": ("sim.gym_env:IacoDwaEnv", {}),
    }
    for env_id, (entry, kwargs) in entries.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, kwargs=kwargs)


register_envs()
