"""Every row of ``docs/errors.md``: one line on stderr naming the thing at fault, exit code 2, files untouched.

The CLI runs in-process through :func:`experiments.cli.main`; only the GL row needs a fresh interpreter
(``MUJOCO_GL`` is read when mujoco is first imported).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiments.cli import main
from iaco_dwa.errors import IacoDwaError, MapError
from iaco_dwa.grid import load_map

ROOT = Path(__file__).resolve().parents[1]
OPEN_3X3 = "0 0 0\n0 1 0\n0 0 0\n"
SCENARIO = 'map = "ok.txt"\nstart = [0.5, 2.5, 0.0]\ngoal = [2.5, 0.5]\n'


@pytest.fixture
def work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ok.txt").write_text(OPEN_3X3)
    (tmp_path / "kept.txt").write_text("an earlier result\n")
    return tmp_path


def _one_line_exit_2(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("iaco-dwa"), err
    assert "Traceback" not in err
    assert needle in err, err
    return err


# ------------------------------------------------------------------ map files (iaco-dwa plan)
MAP_ROWS = [
    ("empty.map", "", "empty.map: the map file is empty"),
    ("blank.map", "\n  \n", "blank.map: the map file is empty"),
    (
        "char.map",
        "type octile\nheight 2\nwidth 2\nmap\n..\n.X\n",
        "line 6, column 2: unknown map character 'X'",
    ),
    (
        "short.map",
        "type octile\nheight 3\nwidth 2\nmap\n..\n..\n",
        "the header says height 3, but 2 map line(s)",
    ),
    ("wide.map", "type octile\nheight 1\nwidth 3\nmap\n..\n", "line 5: expected 3 characters"),
    ("nohead.map", "type octile\nheight 2\nmap\n..\n..\n", "the header has no 'width' line"),
    ("ragged.txt", "0 0\n1 1 1\n", "line 2: ragged row of 3 entries (line 1 has 2)"),
    ("two.txt", "0 2\n0 0\n", "line 1, entry 2: expected 0 or 1, got '2'"),
]


@pytest.mark.parametrize(("name", "text", "needle"), MAP_ROWS)
def test_malformed_map_files(work: Path, name: str, text: str, needle: str, capsys) -> None:  # type: ignore[no-untyped-def]
    (work / name).write_text(text)
    err = _one_line_exit_2(["plan", "--map", name, "--start", "0,0", "--goal", "1,1"], needle, capsys)
    assert name in err


def test_binary_missing_and_folder_maps(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    (work / "bin.map").write_bytes(b"\xff\xfe\x00\x01")
    (work / "nul.map").write_bytes(b"0 0\n0\x00\n")
    (work / "dir.map").mkdir()
    base = ["--start", "0,0", "--goal", "1,1"]
    _one_line_exit_2(["plan", "--map", "bin.map", *base], "bin.map: not a text file (byte 0", capsys)
    _one_line_exit_2(["plan", "--map", "nul.map", *base], "nul.map: not a text file (contains NUL", capsys)
    _one_line_exit_2(["plan", "--map", "nope.map", *base], "nope.map: no such map file", capsys)
    _one_line_exit_2(["plan", "--map", "dir.map", *base], "dir.map: is a directory", capsys)


@pytest.mark.parametrize(
    ("start", "goal", "needle"),
    [
        ("5,0", "2,2", "ok.txt: start (row 5, col 0) is outside the 3x3 map"),
        ("0,0", "0,3", "ok.txt: goal (row 0, col 3) is outside the 3x3 map"),
        ("1,1", "2,2", "ok.txt: start (row 1, col 1) is inside an obstacle"),
        ("0,0", "1,1", "ok.txt: goal (row 1, col 1) is inside an obstacle"),
        ("a,b", "2,2", "--start must be ROW,COL"),
    ],
)
def test_start_goal_outside_or_in_obstacle(work: Path, start: str, goal: str, needle: str, capsys) -> None:  # type: ignore[no-untyped-def]
    _one_line_exit_2(["plan", "--map", "ok.txt", "--start", start, "--goal", goal], needle, capsys)


def test_unreachable_goal_is_an_answer_exit_1(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    (work / "wall.txt").write_text("0 0 0\n1 1 1\n0 0 0\n")
    assert main(["plan", "--map", "wall.txt", "--start", "0,0", "--goal", "2,2", "--algo", "astar"]) == 1
    out, err = capsys.readouterr()
    assert "no path: goal unreachable from start" in out and err == ""


def test_unknown_planner_and_scenario(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as e:
        main(["plan", "--map", "ok.txt", "--start", "0,0", "--goal", "2,2", "--algo", "nope"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice: 'nope'" in err
    _one_line_exit_2(["run", "nosuch", "--quiet"], "unknown scenario 'nosuch' (known: ", capsys)
    (work / "p.toml").write_text(SCENARIO + 'planner = "rrt"\n')
    _one_line_exit_2(["run", "p.toml", "--quiet"], "p.toml: unknown planner 'rrt'", capsys)
    with pytest.raises(SystemExit) as e:
        main(["experiment", "nosuch"])
    assert e.value.code == 2 and "invalid choice: 'nosuch'" in capsys.readouterr().err


# ------------------------------------------------------------------ scenario files and parameters (iaco-dwa run)
@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ('colour = "red"\n', "s.toml: unknown key(s) 'colour'"),
        (
            '[params]\n"dwa.v_max" = -0.3\n',
            "scenario s: DWAParams.v_max must be a positive finite number, got -0.3",
        ),
        ('[params]\n"robot.max_speed" = -1.0\n', "RobotParams.max_speed must be a positive finite number"),
        ('[params]\n"dwa.v_max" = nan\n', "scenario s: DWAParams.v_max must be a number, got NaN"),
        ('[params]\n"dwa.v_min" = 0.1\n', "DWAParams.v_min must be <= 0 so the window contains v = 0"),
        ('[params]\n"dwa.v_max" = "fast"\n', "DWAParams.v_max must be a number, got 'fast'"),
        ('[params]\n"dwa.speed" = 1.0\n', "DWAParams has no parameter 'speed'"),
        ('[params]\n"foo.bar" = 1.0\n', "parameter 'foo.bar': unknown group 'foo'"),
        ('[params]\n"fault.push_force" = -5.0\n', "FaultParams.push_force must be"),
        ("time_limit = -1.0\n", "s.toml: time_limit must be a positive number"),
    ],
)
def test_bad_scenario_parameters(work: Path, extra: str, needle: str, capsys) -> None:  # type: ignore[no-untyped-def]
    (work / "s.toml").write_text(SCENARIO + extra)
    (work / "log.mcap").write_text("old log\n")
    _one_line_exit_2(["run", "s.toml", "--quiet", "--log", "new.mcap"], needle, capsys)
    assert not (work / "new.mcap").exists()  # nothing half-written


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ('map = "ok.txt\n', "s.toml: not a valid TOML file"),
        ("start = [0.5, 2.5, 0.0]\ngoal = [2.5, 0.5]\n", "s.toml: missing key 'map'"),
        ('map = "nope.txt"\nstart = [0.5, 2.5, 0.0]\ngoal = [2.5, 0.5]\n', "nope.txt: no such map file"),
        (
            'map = "ok.txt"\nstart = [1.5, 1.5, 0.0]\ngoal = [2.5, 0.5]\n',
            "start (1.500, 1.500) m lies in an obstacle",
        ),
        (
            'map = "ok.txt"\nstart = [0.5, 2.5, 0.0]\ngoal = [9.5, 0.5]\n',
            "goal (9.500, 0.500) m is outside the map",
        ),
        ('map = "ok.txt"\nstart = [0.5, 2.5]\ngoal = [2.5, 0.5]\n', "'start' must be a list of 3 numbers"),
    ],
)
def test_bad_scenario_files(work: Path, text: str, needle: str, capsys) -> None:  # type: ignore[no-untyped-def]
    (work / "s.toml").write_text(text)
    _one_line_exit_2(["run", "s.toml", "--quiet"], needle, capsys)
    _one_line_exit_2(["run", "missing.toml", "--quiet"], "missing.toml: no such scenario file", capsys)


# ------------------------------------------------------------------ outputs
@pytest.mark.parametrize("flag", ["--log", "--video", "--plot", "--summary"])
def test_existing_output_is_kept_without_force(work: Path, flag: str, capsys) -> None:  # type: ignore[no-untyped-def]
    before = (work / "kept.txt").read_bytes()
    _one_line_exit_2(
        ["run", "u_trap", "--quiet", flag, "kept.txt"], "kept.txt: exists already (pass --force", capsys
    )
    assert (work / "kept.txt").read_bytes() == before


def test_existing_png_of_plan_is_kept(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    before = (work / "kept.txt").read_bytes()
    args = ["plan", "--map", "ok.txt", "--start", "0,0", "--goal", "2,2", "--png", "kept.txt"]
    _one_line_exit_2(args, "kept.txt: exists already", capsys)
    assert (work / "kept.txt").read_bytes() == before


@pytest.mark.parametrize(
    ("target", "needle"),
    [
        ("kept.txt/out.json", "kept.txt: cannot create the output folder"),
        ("/proc/out.json", "/proc/out.json: cannot write in /proc"),
        (".", ".: is a folder, not a file"),
    ],
)
def test_unwritable_output_path(work: Path, target: str, needle: str, capsys) -> None:  # type: ignore[no-untyped-def]
    _one_line_exit_2(["run", "u_trap", "--quiet", "--summary", target], needle, capsys)
    _one_line_exit_2(
        ["plan", "--map", "ok.txt", "--start", "0,0", "--goal", "2,2", "--png", target], needle, capsys
    )
    assert sorted(p.name for p in work.iterdir()) == ["kept.txt", "ok.txt"]  # no temporary file left


def test_inspect_bad_files(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    _one_line_exit_2(["inspect", "nope.mcap"], "nope.mcap: no such file", capsys)
    _one_line_exit_2(["inspect", "ok.txt"], "ok.txt: not an MCAP file", capsys)


# ------------------------------------------------------------------ GL
def test_no_gl_backend_runs_without_video(work: Path) -> None:
    """A bogus MUJOCO_GL: the run still runs and logs, says once why there is no video, writes none."""
    (work / "s.toml").write_text(SCENARIO + "time_limit = 2.0\nwalls = false\n")
    env = {**os.environ, "MUJOCO_GL": "bogus", "PYTHONPATH": str(ROOT)}
    code = "import sys; from experiments.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = ["run", "s.toml", "--quiet", "--video", "v.mp4", "--log", "l.mcap"]
    p = subprocess.run(
        [sys.executable, "-c", code, *argv], env=env, capture_output=True, text=True, timeout=120
    )
    assert p.returncode in (0, 1), p.stderr
    assert p.stderr.count("\n") == 1, p.stderr
    assert "notice: no video (offscreen rendering unavailable (MUJOCO_GL=bogus)" in p.stderr
    assert (work / "l.mcap").stat().st_size > 0 and not (work / "v.mp4").exists()
    assert "log:" in p.stdout
    # what needs no simulator is not held up either
    p = subprocess.run([sys.executable, "-c", code, "plan", "--map", "ok.txt", "--start", "0,0", "--goal", "2,2"],
                       env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert p.returncode == 0 and p.stderr == ""


# ------------------------------------------------------------------ random input: only the project's errors
_CHARS = ".@TGSWOX 01\t,;[]"


@st.composite
def near_valid_maps(draw: st.DrawFn) -> str:
    """MovingAI maps or 0/1 matrices with random mistakes: wrong sizes, stray characters, cut lines."""
    h, w = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    kind = draw(st.sampled_from(["movingai", "matrix", "chars"]))
    alphabet = {"movingai": ".@T", "matrix": "01", "chars": ".@"}[kind]
    rows = [draw(st.text(alphabet, min_size=w, max_size=w)) for _ in range(h)]
    if kind == "matrix":
        rows = [" ".join(r) for r in rows]
    if draw(st.booleans()):  # one mistake
        r = draw(st.integers(0, h - 1))
        c = draw(st.integers(0, len(rows[r])))
        rows[r] = rows[r][:c] + draw(st.text(_CHARS, max_size=3)) + rows[r][c + 1 :]
    if kind == "movingai":
        hh = h + draw(st.sampled_from([0, 0, 0, -1, 1]))
        ww = draw(st.sampled_from([str(w), str(w), "x", "-2", "0"]))
        header = f"type octile\nheight {hh}\nwidth {ww}\n" + draw(st.sampled_from(["map\n", "map\n", ""]))
        return header + "\n".join(rows) + "\n"
    return "\n".join(rows) + draw(st.sampled_from(["\n", "", "\n\n"]))


@given(data=st.binary(max_size=200))
def test_random_bytes_give_map_errors_only(tmp_path_factory: pytest.TempPathFactory, data: bytes) -> None:
    p = tmp_path_factory.mktemp("b") / "r.map"
    p.write_bytes(data)
    try:
        g = load_map(p)
    except MapError as e:
        assert str(e).startswith(str(p)) and "\n" not in str(e)
    else:
        assert g.occupancy.ndim == 2 and g.occupancy.size > 0


@given(text=near_valid_maps())
def test_near_valid_maps_give_map_errors_only(tmp_path_factory: pytest.TempPathFactory, text: str) -> None:
    p = tmp_path_factory.mktemp("m") / "n.map"
    p.write_text(text)
    try:
        g = load_map(p)
    except MapError as e:
        assert str(e).startswith(str(p))
    else:
        assert g.occupancy.ndim == 2 and g.occupancy.size > 0


@settings(max_examples=40)
@given(text=near_valid_maps(), raw=st.one_of(st.none(), st.binary(max_size=60)))
def test_cli_plan_on_random_maps_never_tracebacks(
    tmp_path_factory: pytest.TempPathFactory, text: str, raw: bytes | None
) -> None:
    import contextlib
    import io

    p = tmp_path_factory.mktemp("c") / "c.map"
    if raw is None:
        p.write_text(text)
    else:
        p.write_bytes(raw)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(["plan", "--map", str(p), "--start", "0,0", "--goal", "0,1", "--algo", "astar"])
        except IacoDwaError as e:  # pragma: no cover - main must catch these
            pytest.fail(f"main let {e!r} through")
    assert code in (0, 1, 2)
    if code == 2:
        assert err.getvalue().count("\n") == 1 and err.getvalue().startswith("iaco-dwa: error: ")


# ------------------------------------------------------------------ unbounded inputs (issue 16: limits, work)
@pytest.mark.parametrize(
    ("params", "needle"),
    [
        ('"dwa.horizon" = 1e6', "DWAParams.horizon must lie in (0, 60] s"),
        ('"dwa.v_resolution" = 1e-9', "DWAParams.v_resolution must lie in [0.0001, 5] m/s"),
        ('"dwa.dt" = 1e-9', "DWAParams.dt must lie in [0.0001, 1] s"),
        ('"dwa.v_resolution" = 1e-4\n"dwa.horizon" = 30.0', "one DWA decision would roll out"),
        ('"scan.count" = 10000000', "RangeRingParams.count must lie in [1, 4096]"),
        ('"episode.physics_dt" = 1e-9', "EpisodeOptions.physics_dt must lie in [0.0001, 0.01] s"),
        ('"aco.n_ants" = 1000000000', "ACOParams.n_ants must lie in [1, 10000]"),
        ('"aco.n_ants" = 10000\n"aco.n_iterations" = 1000', "aco.n_ants x aco.n_iterations"),
        ('"episode.control_dt" = 1.0', "episode.control_dt (1 s) is longer than time_limit (0.5 s)"),
        ('"episode.physics_dt" = 1e-4', "physics steps (limit 10,000,000)"),
    ],
)
def test_unbounded_parameters_are_refused_before_the_run(
    work: Path, params: str, needle: str, capsys
) -> None:  # type: ignore[no-untyped-def]
    # 0.5 s: shorter than the control period asked for; 3000 s at 0.1 ms: 30 million physics steps
    limit = "0.5" if "control_dt" in params else "3000.0" if params.endswith("1e-4") else "5.0"
    (work / "s.toml").write_text(SCENARIO + f"time_limit = {limit}\n[params]\n{params}\n")
    _one_line_exit_2(["run", "s.toml", "--quiet", "--log", "new.mcap"], needle, capsys)
    assert not (work / "new.mcap").exists()


def test_a_device_as_map_is_refused_after_a_bounded_read(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    _one_line_exit_2(
        ["plan", "--map", "/dev/zero", "--start", "0,0", "--goal", "1,1"], "too large for a map file", capsys
    )
    (work / "s.toml").write_text(SCENARIO.replace("ok.txt", "/dev/zero"))
    _one_line_exit_2(["run", "s.toml", "--quiet"], "/dev/zero: larger than 64 MiB", capsys)


def test_a_map_too_dense_for_a_scene_is_refused_before_it_is_built(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    import numpy as np

    occ = np.random.default_rng(0).random((1000, 1000)) < 0.05
    occ[:10, :10] = False
    (work / "dense.txt").write_text("\n".join(" ".join("1" if v else "0" for v in row) for row in occ) + "\n")
    toml = 'map = "dense.txt"\nresolution = 0.05\nwalls = false\nstart = [0.25, 49.75, 0.0]\ngoal = [0.3, 49.7]\n'
    (work / "s.toml").write_text(toml)
    _one_line_exit_2(["run", "s.toml", "--quiet"], "boxes in the MuJoCo scene (limit 20,000)", capsys)


# ------------------------------------------------------------------ issue 16: never lose a result
TINY = SCENARIO + "time_limit = 2.0\nwalls = false\n"
CLI = "import sys; from experiments.cli import main; sys.exit(main(sys.argv[1:]))"


def _env(**extra: str) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl", **extra}


@pytest.mark.parametrize(
    "argv",
    [
        ["--log", "x.out", "--video", "x.out"],
        ["--log", "x.out", "--summary", "x.out"],
        ["--plot", "x.out", "--summary", "./x.out"],
        ["--log", "x.out", "--summary", "link.out"],  # a symlink to x.out
        ["--log", "x.out", "--summary", "{abs}"],  # the same file by its absolute path
    ],
)
def test_two_outputs_one_file_refused_before_the_episode(work: Path, argv: list[str], capsys) -> None:  # type: ignore[no-untyped-def]
    (work / "link.out").symlink_to(work / "x.out")
    argv = [a.replace("{abs}", str(work / "x.out")) for a in argv]
    for force in ([], ["--force"]):
        _one_line_exit_2(["run", "u_trap", "--quiet", *argv, *force], "are the same file", capsys)
    assert not (work / "x.out").exists()


def test_non_regular_outputs_refused_even_with_force(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    os.mkfifo(work / "fifo")
    for flag in ("--log", "--summary", "--plot", "--video"):
        _one_line_exit_2(["run", "u_trap", "--quiet", flag, "fifo", "--force"], "is a FIFO", capsys)
    _one_line_exit_2(["run", "u_trap", "--quiet", "--summary", "/dev/null", "--force"], "device node", capsys)
    args = ["plan", "--map", "ok.txt", "--start", "0,0", "--goal", "2,2", "--png", "fifo", "--force"]
    _one_line_exit_2(args, "is a FIFO", capsys)
    import stat

    assert stat.S_ISFIFO(os.stat(work / "fifo").st_mode)


def test_video_that_is_not_mp4_refused_before_the_episode(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    _one_line_exit_2(
        ["run", "u_trap", "--quiet", "--video", "v.txt"],
        "a video must be written as .mp4, .mov, .mkv",
        capsys,
    )
    assert not (work / "v.txt").exists()


def test_log_keeps_the_earlier_file_until_the_new_one_is_finished(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """A log that dies (no close) or fails to write leaves the earlier file whole, the partial one beside it
    for `inspect --recover`."""
    from sim.log import EpisodeLog, LogError, partial_log_path

    old = work / "run.mcap"
    old.write_bytes(b"an earlier good log")
    log = EpisodeLog(old, {"scenario": "x"}, flush_every_s=0.1)
    for k in range(30):
        log.pose(k * 0.1, 0.01 * k, 0.0, 0.0, 0.1, 0.0)
    log._stream.flush()  # what a killed process leaves: flushed chunks, no footer
    assert old.read_bytes() == b"an earlier good log"
    partial = partial_log_path(old)
    assert partial.name == ".run.partial.mcap" and partial.stat().st_size > 0
    _one_line_exit_2(["inspect", "gone.mcap"], "no such file", capsys)
    assert main(["inspect", "run.mcap", "--recover", "back.mcap"]) == 0
    assert "from .run.partial.mcap" in capsys.readouterr().out
    # a full disk: the write fails, one line, the earlier file untouched, nothing renamed
    full = EpisodeLog(work / "full.mcap", {"scenario": "x"})

    class Full:
        def write(self, b: bytes) -> int:
            raise OSError(28, "No space left on device")

        def flush(self) -> None: ...
        def close(self) -> None: ...
        def tell(self) -> int:
            return 0

    full._stream._f = Full()  # type: ignore[assignment]
    with pytest.raises(LogError, match="No space left on device") as e:
        full.close({"outcome": "reached"})
    assert "\n" not in str(e.value) and not (work / "full.mcap").exists()


def test_failed_video_is_reported_never_written(work: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """ffmpeg failing at the end (a full disk: "Error writing trailer") is a RenderError; a good earlier
    video stays and no partial file is left."""
    import mujoco

    from sim.render import RenderError, VideoRecorder, probe_gl

    if not probe_gl().available:
        pytest.skip("no GL backend")
    (work / "v.mp4").write_bytes(b"a good video")
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><geom size='1 1 0.1' type='box'/></worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    rec = VideoRecorder(model, work / "v.mp4", width=32, height=32)
    rec.add_frame(data)
    monkeypatch.setattr(rec._proc, "returncode", 228, raising=False)
    real_close = rec._writer.close

    def close_then_fail() -> None:
        real_close()
        rec._proc.returncode = 228  # what ffmpeg returns after "Error writing trailer"

    rec._writer = type("W", (), {"close": staticmethod(close_then_fail)})()
    with pytest.raises(RenderError, match="ffmpeg exit code 228"):
        rec.close()
    assert (work / "v.mp4").read_bytes() == b"a good video"
    assert sorted(p.name for p in work.iterdir() if "partial" in p.name) == []


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_end_like_ctrl_c(work: Path, sig: str) -> None:
    import signal
    import time

    (work / "long.toml").write_text(SCENARIO + "time_limit = 600.0\nwalls = false\n")
    (work / "v.mp4").write_bytes(b"a good video")
    argv = ["run", "long.toml", "--log", "l.mcap", "--video", "v.mp4", "--force"]
    proc = subprocess.Popen([sys.executable, "-c", CLI, *argv], env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while not (work / ".l.partial.mcap").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(1.0)
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert f"interrupted ({sig})" in err and "Traceback" not in err
    from sim.log import read_log

    assert read_log(work / "l.mcap").outcome == {"outcome": "aborted"}
    assert (work / "v.mp4").read_bytes() == b"a good video"
    assert not [p.name for p in work.iterdir() if "partial" in p.name]


# ------------------------------------------------------------------ issue 16: sweeps
def _sweep_file(work: Path, extra: str = "", seeds: int = 2) -> Path:
    (work / "tiny.toml").write_text(TINY)
    f = work / "sw.toml"
    f.write_text(f'name = "sw"\nscenarios = ["tiny.toml"]\nplanners = ["dwa"]\nseeds = {seeds}\n{extra}')
    return f


def test_two_sweeps_on_one_ledger_never_run_one_episode_twice(work: Path) -> None:
    f = _sweep_file(work, seeds=4)
    argv = ["sweep", str(f), "--ledger", "l.sqlite", "--quiet"]
    procs = [
        subprocess.Popen([sys.executable, "-c", CLI, *argv], env=_env(), stdout=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    import re

    ran = [int(re.search(r"(\d+) done now", o).group(1)) for o in outs]  # type: ignore[union-attr]
    assert sum(ran) == 4, outs  # each episode ran in exactly one of the two
    from experiments.ledger import Ledger

    with Ledger.open_readonly(work / "l.sqlite") as led:
        rows = led.rows()
    assert len(rows) == 4 and all(r.status == "done" for r in rows)


def test_sweep_resumes_on_content_not_on_the_file_name(work: Path) -> None:
    from experiments.sweep import load_sweep

    f = _sweep_file(work)
    before = {e.hash for e in load_sweep(f).episodes}
    assert before == {e.hash for e in load_sweep(f).episodes}
    (work / "tiny.toml").write_text(TINY.replace("goal = [2.5, 0.5]", "goal = [2.5, 1.5]"))
    assert before.isdisjoint({e.hash for e in load_sweep(f).episodes})  # an edited goal reruns
    (work / "tiny.toml").write_text(TINY)
    (work / "ok.txt").write_text("0 0 0\n0 0 0\n0 0 0\n")  # so does an edited map
    assert before.isdisjoint({e.hash for e in load_sweep(f).episodes})


def test_sweep_summary_never_writes_to_its_input(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    import sqlite3

    (work / "text.sqlite").write_text("some notes\n")
    (work / "empty.sqlite").write_bytes(b"")
    db = sqlite3.connect(work / "other.sqlite")
    db.execute("CREATE TABLE things (a)")
    db.commit()
    db.close()
    db = sqlite3.connect(work / "own.sqlite")
    db.execute("CREATE TABLE episodes (id INTEGER, name TEXT)")
    db.commit()
    db.close()
    cases = {"text.sqlite": "not a SQLite file", "empty.sqlite": "an empty file",
             "other.sqlite": "without an 'episodes' table", "own.sqlite": "other columns"}  # fmt: skip
    before = {n: (work / n).read_bytes() for n in cases}
    for name, needle in cases.items():
        _one_line_exit_2(["sweep", "--summary", name], needle, capsys)
        # the sweep itself refuses them as a ledger too
        f = _sweep_file(work)
        _one_line_exit_2(["sweep", str(f), "--ledger", name, "--quiet"], needle, capsys)
    assert {n: (work / n).read_bytes() for n in cases} == before
    assert not [p.name for p in work.iterdir() if p.name.endswith(("-wal", "-shm", "-journal"))]


def test_sweep_summary_keeps_different_settings_apart(work: Path) -> None:
    from experiments.ledger import Ledger
    from experiments.sweep import summary_rows

    base = {"sweep": "s", "scenario": "u_trap", "planner": "dwa", "seed": 0, "params": "{}", "status": "done",
            "outcome": "reached", "metrics": '{"time_s": 1.0, "path_length_m": 1.0}'}  # fmt: skip
    with Ledger(work / "l.sqlite") as led:
        led.record({**base, "hash": "a", "settings": '{"scenario_digest":"11111111","time_limit":10.0}'})
        led.record({**base, "hash": "b", "settings": '{"scenario_digest":"11111111","time_limit":30.0}'})
        led.record({**base, "hash": "c", "settings": '{"scenario_digest":"22222222","time_limit":30.0}'})
        rows = summary_rows(led.rows())
    assert len(rows) == 3 and all(r["episodes"] == 1 for r in rows)


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ('[grid]\n"dwa.v_max" = [0.3, -1.0]\n', "DWAParams.v_max must be a positive finite number"),
        ('[params]\n"fault.push_force" = -5.0\n', "FaultParams.push_force must be"),
        ('[params]\n"dwa.speed" = 1.0\n', "DWAParams has no parameter 'speed'"),
        ('planners = ["rrt"]\n', "unknown planner 'rrt'"),
    ],
)
def test_whole_sweep_validated_before_the_first_episode(work: Path, extra: str, needle: str, capsys) -> None:  # type: ignore[no-untyped-def]
    f = _sweep_file(work)
    text = f.read_text()
    if extra.startswith("planners"):
        text = text.replace('planners = ["dwa"]\n', "")
    f.write_text(text + extra)
    _one_line_exit_2(["sweep", str(f), "--ledger", "l.sqlite", "--quiet"], needle, capsys)
    assert not (work / "l.sqlite").exists()


def test_sweep_video_without_gl_is_refused(work: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    import sim.render
    from sim.render import GlStatus

    monkeypatch.setattr(
        sim.render, "probe_gl", lambda: GlStatus(False, "egl", "offscreen rendering unavailable")
    )
    f = _sweep_file(work, "video = true\n")
    _one_line_exit_2(
        ["sweep", str(f), "--ledger", "l.sqlite", "--quiet"], "video = true, but offscreen", capsys
    )


def test_failed_sweep_episodes_show_their_reasons(
    work: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:  # type: ignore[no-untyped-def]
    import sim.episode

    def boom(*a: object, **k: object) -> None:
        raise RuntimeError("the wheels fell off")

    monkeypatch.setattr(sim.episode, "run_episode", boom)
    f = _sweep_file(work)
    assert main(["sweep", str(f), "--ledger", "l.sqlite", "--quiet"]) == 1
    assert "failed 2x: RuntimeError: the wheels fell off" in capsys.readouterr().err


# ------------------------------------------------------------------ issue 16: inspect
def _small_log(path: Path) -> None:
    from sim.log import EpisodeLog

    with EpisodeLog(path, {"scenario": "x"}, flush_every_s=0.5, compression="none") as log:
        for k in range(40):
            log.pose(k * 0.1, 0.01 * k, 0.0, 0.0, 0.1, 0.0)
            log.event(k * 0.1, "tick", "x" * 50)
        log.close({"outcome": "reached"})


def test_inspect_names_a_damaged_chunk(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    from mcap.reader import make_reader

    _small_log(work / "l.mcap")
    assert main(["inspect", "l.mcap"]) == 0
    capsys.readouterr()
    with open(work / "l.mcap", "rb") as fh:
        chunks = sorted(make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)  # type: ignore[union-attr]
    raw = bytearray((work / "l.mcap").read_bytes())
    c = chunks[2]
    raw[c.chunk_start_offset + c.chunk_length - 10] ^= 0xFF  # a flipped byte inside chunk 3's records
    (work / "l.mcap").write_bytes(bytes(raw))
    _one_line_exit_2(["inspect", "l.mcap"], f"chunk 3 of {len(chunks)} is damaged", capsys)


def test_inspect_foreign_mcap_with_our_topic_names(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    from mcap.writer import Writer

    with open(work / "f.mcap", "wb") as fh:
        w = Writer(fh)
        w.start()
        sid = w.register_schema("my.Pose", "jsonschema", b"{}")
        cid = w.register_channel("/robot/pose", "json", sid)
        w.add_message(cid, log_time=1, data=b'{"x": 1}', publish_time=1)
        w.finish()
    _one_line_exit_2(["inspect", "f.mcap"], "not a log written by iaco-dwa (topic /robot/pose", capsys)


# ------------------------------------------------------------------ issue 16: tracebacks
@pytest.mark.parametrize(
    "argv",
    [
        ["run", "u_trap", "--seed", "-1"],
        ["plan", "--map", "ok.txt", "--start", "0,0", "--goal", "2,2", "--seed=-1"],
        ["experiment", "table1", "--seed=-1"],
        ["bench", "movingai", "--seed=-1"],
    ],
)
def test_negative_seed_is_a_usage_error(work: Path, argv: list[str], capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "a seed must be a whole number >= 0" in err, err


def test_negative_seed_in_toml_and_sweep(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    (work / "s.toml").write_text(SCENARIO + "seed = -1\n")
    _one_line_exit_2(["run", "s.toml", "--quiet"], "seed must be a whole number >= 0, got -1", capsys)
    f = _sweep_file(work)
    f.write_text(f.read_text().replace("seeds = 2", "seeds = [0, -3]"))
    _one_line_exit_2(["sweep", str(f), "--quiet"], "'seeds' must be whole numbers >= 0, got -3", capsys)


def test_utf8_bom_in_map_and_toml_is_accepted(work: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    (work / "bom.txt").write_bytes(b"\xef\xbb\xbf" + OPEN_3X3.encode())
    assert main(["plan", "--map", "bom.txt", "--start", "0,0", "--goal", "2,2", "--algo", "astar"]) == 0
    (work / "bom.toml").write_bytes(b"\xef\xbb\xbf" + SCENARIO.replace("ok.txt", "bom.txt").encode())
    from sim.scenarios import get_scenario

    assert get_scenario(str(work / "bom.toml")).grid.occupancy.shape == (3, 3)
    f = _sweep_file(work)
    f.write_bytes(b"\xef\xbb\xbf" + f.read_bytes())
    from experiments.sweep import load_sweep

    assert len(load_sweep(f).episodes) == 2


@pytest.mark.parametrize("value", ["EGL", " egl ", ""])
def test_mujoco_gl_normalised_before_mujoco_and_dm_control(work: Path, value: str) -> None:
    code = "import sim, os, dm_control.mujoco; print(os.environ['MUJOCO_GL'])"
    p = subprocess.run([sys.executable, "-c", code], env=_env(MUJOCO_GL=value), capture_output=True, text=True,
                       timeout=120)  # fmt: skip
    assert p.returncode == 0 and p.stdout.strip() == "egl", p.stderr
    p = subprocess.run([sys.executable, "-c", CLI, "plan", "--map", "ok.txt", "--start", "0,0", "--goal", "2,2"],
                       env=_env(MUJOCO_GL=value), capture_output=True, text=True, timeout=120)  # fmt: skip
    assert p.returncode == 0 and p.stderr == "", p.stderr


def test_video_through_the_api_after_import_mujoco_never_aborts(work: Path) -> None:
    """mujoco imported first without MUJOCO_GL chose GLFW (no display: an abort when a renderer is made):
    the episode runs and logs, and says why there is no video."""
    (work / "s.toml").write_text(TINY)
    code = (
        "import mujoco\n"
        "from sim.episode import run_episode\nfrom sim.scenarios import get_scenario\n"
        "r = run_episode(get_scenario('s.toml'), log='l.mcap', video='v.mp4')\n"
        "print('video_error:', r.video_error)\n"
    )
    env = {k: v for k, v in _env().items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "mujoco was imported before sim, with the glfw backend" in p.stdout
    from sim.log import read_log

    assert read_log(work / "l.mcap").outcome is not None and not (work / "v.mp4").exists()


def test_broken_pipe_is_quiet(work: Path) -> None:
    p = subprocess.Popen([sys.executable, "-c", CLI, "scenarios"], env=_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)  # fmt: skip
    assert p.stdout is not None
    p.stdout.read(1)
    p.stdout.close()  # what `| head -c 1` does
    _, err = p.communicate(timeout=120)
    assert b"Traceback" not in err and b"BrokenPipeError" not in err, err
    assert p.returncode in (0, 141)


def test_a_negative_seed_through_the_api_is_a_parameter_error() -> None:
    from iaco_dwa.errors import ParameterError
    from sim.env import make_env
    from sim.episode import run_episode
    from sim.scenarios import get_scenario

    with pytest.raises(ParameterError, match="seed must be a whole number >= 0, got -1"):
        run_episode(get_scenario("u_trap"), seed=-1)
    with pytest.raises(ParameterError, match="seed must be a whole number >= 0, got -3"):
        make_env("u_trap", seed=-3)
