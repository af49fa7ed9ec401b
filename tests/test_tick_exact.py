"""The tick's arithmetic made leaner (issue 17) gives the bits it gave before: ``matvec_rows`` against the column
by column ``dot`` it replaced, ``QBot.velocity`` against the numpy ``R^T v`` it replaced."""

from __future__ import annotations

import mujoco
import numpy as np

from iaco_dwa.dots import dot, matvec_rows


def _values(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    a = rng.normal(size=shape) * 10.0 ** rng.integers(-8, 8, size=shape)
    a.flat[::7] = 0.0
    a.flat[3::11] = -0.0
    return a


def test_matvec_rows_gives_the_bits_of_a_dot_per_column() -> None:
    rng = np.random.default_rng(3)
    for n, k, j in [(360, 3, 3), (1, 3, 3), (50, 2, 4), (7, 5, 1), (0, 3, 3)]:
        a, m = _values(rng, (n, k)), _values(rng, (k, j))
        want = np.stack([dot(a, m[:, c]) for c in range(j)], axis=-1)
        got = matvec_rows(a, m)
        assert got.shape == want.shape == (n, j)
        assert got.tobytes() == want.tobytes()


def test_velocity_gives_the_bits_of_the_numpy_body_frame_velocity() -> None:
    from sim.episode import build_world
    from sim.scenarios import get_scenario

    w = build_world(get_scenario("carton_room"), 0)
    w.env.reset()
    qbot, d = w.task.qbot, w.physics.data.ptr
    rng = np.random.default_rng(5)
    a, da = qbot._qadr, qbot._dadr
    for _ in range(300):
        q = rng.normal(size=4)
        d.qpos[a + 3 : a + 7] = q / np.linalg.norm(q)
        d.qvel[da : da + 6] = _values(rng, (6,))
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, d.qpos[a + 3 : a + 7])
        want = (float(dot(rot.reshape(3, 3).T, d.qvel[da : da + 3])[0]), float(d.qvel[da + 5]))
        got = qbot.velocity()
        assert type(got[0]) is float and type(got[1]) is float
        assert np.array(got).tobytes() == np.array(want).tobytes()
