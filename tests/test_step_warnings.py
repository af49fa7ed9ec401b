"""Issue 17: ``NavigationPhysics.step`` checks MuJoCo's warning counters inline instead of through dm_control's
``check_invalid_state`` context manager; it must still end the same way: a ``PhysicsError`` naming the warnings
the steps raised, a logged warning inside ``suppress_physics_errors``, nothing when none grew, in both loops."""

from __future__ import annotations

import numpy as np
import pytest
from dm_control.rl import control

from sim import episode
from sim.scenarios import get_scenario


def _world(stepping: str) -> episode.EpisodeWorld:
    w = episode.build_world(get_scenario("carton_room"), 0)
    w.physics.stepping = stepping
    w.env.reset()
    w.env.step(np.array([0.3, 0.0]))  # no warning: no error
    return w


# dm_control 1.0.52 logs the suppressed error through the deprecated ``logging.warn``: its own code, not ours
@pytest.mark.filterwarnings("ignore:The 'warn' function is deprecated:DeprecationWarning")
@pytest.mark.parametrize("stepping", ["native", "python"])
def test_a_warning_raised_by_the_steps_is_a_physics_error(
    stepping: str, caplog: pytest.LogCaptureFixture
) -> None:
    w = _world(stepping)
    w.physics.data.qpos[:] = np.nan  # MuJoCo resets the data and counts mjWARN_BADQPOS
    with pytest.raises(
        control.PhysicsError, match=r"^Physics state is invalid\. Warning\(s\) raised: mjWARN_BADQPOS$"
    ):
        w.physics.step(5)
    w.physics.step(5)  # the counter did not grow again: no error
    assert w.physics.python_reason == ("" if stepping == "native" else "stepping is 'python'")
    w = _world(stepping)
    w.physics.data.qpos[:] = np.nan
    with w.physics.suppress_physics_errors():
        w.physics.step(5)
    assert "Physics state is invalid. Warning(s) raised: mjWARN_BADQPOS" in caplog.text
