"""A stop signal that arrives while the video encoder starts ends the run like any other interruption."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from sim.render import probe_gl


def test_ctrl_c_while_the_video_starts_leaves_no_partial_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGINT sent to ourselves just after ffmpeg made its partial file, before the episode holds the recorder:
    the interruption is handled once the recorder exists, which is then discarded (before the fix the
    KeyboardInterrupt left ``.v.partial.mp4`` behind, and a signal inside ffmpeg's fork was lost)."""
    if not probe_gl().available:
        pytest.skip("no GL backend")
    import sim.render
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    real_init = sim.render.VideoRecorder.__init__

    def init_then_interrupt(self: object, *args: object, **kwargs: object) -> None:
        real_init(self, *args, **kwargs)  # type: ignore[arg-type]
        # raise_signal, not os.kill: a process-directed signal may be taken by any of the process's threads (GL,
        # numba), and its Python handler then runs whenever the main thread next checks, under load possibly
        # inside a callback from C that swallows the KeyboardInterrupt ("DID NOT RAISE", seen once in a full
        # suite). raise_signal delivers it to this thread at this point, which is the case the test is about.
        signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(sim.render.VideoRecorder, "__init__", init_then_interrupt)
    (tmp_path / "v.mp4").write_bytes(b"a good video")
    with pytest.raises(KeyboardInterrupt):
        run_episode(get_scenario("carton_room"), video=tmp_path / "v.mp4")
    assert (tmp_path / "v.mp4").read_bytes() == b"a good video"
    assert [p.name for p in tmp_path.iterdir() if "partial" in p.name] == []
