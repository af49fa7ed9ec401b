"""The C build of the native control callback (sim/native_c.py, sim/_native.c): used only when it is built from
this tree's source for this MuJoCo, numba's cfunc next, the Python loop last, each saying why."""

from __future__ import annotations

import ctypes
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sim.episode as episode
from sim import native, native_c
from sim.scenarios import get_scenario


def _compile(target: Path, key: int) -> ctypes.CDLL:
    cmd = ["cc", *native_c.FLAGS, f"-I{native_c.include_dir()}", f"-DIACO_DWA_NATIVE_KEY={key}LL"]
    subprocess.run([*cmd, str(native_c.SOURCE), "-o", str(target)], check=True)
    return ctypes.CDLL(str(target))


def test_a_library_from_other_sources_is_not_used(compiled_native: Any, tmp_path: Path) -> None:
    assert native_c.unusable(compiled_native) == ""
    stale = _compile(tmp_path / "stale.so", native_c.source_key() ^ 1)
    assert native_c.unusable(stale) == "it was built from another sim/_native.c (run make setup)"


def test_the_build_is_replaced_in_one_step_and_a_failure_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "lib.so"
    assert native_c.main([str(target)]) == 0
    assert native_c.unusable(ctypes.CDLL(str(target))) == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib.so"]  # no build folder left behind
    capsys.readouterr()
    monkeypatch.setenv("CC", "false")
    assert native_c.main([str(tmp_path / "other.so")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("sim.native_c: false -O2") and "failed" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lib.so"]


def test_switched_off_or_missing_the_library_is_not_loaded(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(native_c, "_loaded", [])
    monkeypatch.setenv(native_c.ENV, "0")
    assert native_c.load() == (None, f"${native_c.ENV} is 0")
    monkeypatch.setattr(native_c, "_loaded", [])
    monkeypatch.delenv(native_c.ENV)
    monkeypatch.setattr(native_c, "LIBRARY", tmp_path / "_native_control.so")
    assert native_c.load() == (None, "_native_control.so is not built (make setup)")


def _fallback(monkeypatch: pytest.MonkeyPatch, makers: dict[str, Any]) -> Any:
    """An episode's first tick with the builds of ``makers``, chosen afresh."""
    monkeypatch.setattr(native, "_MAKERS", makers)
    monkeypatch.setattr(native, "_BACKEND", [])
    monkeypatch.setattr(native, "_NO_BACKEND", [])
    monkeypatch.setattr(native, "_LAYOUT_PROBLEM", [])
    w = episode.build_world(get_scenario("carton_room"), 0)
    w.env.reset()
    w.env.step(np.array([0.3, 0.0]))
    return w.physics


def test_the_builds_in_order_of_preference(compiled_native: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    makers = dict(native._MAKERS)
    assert _fallback(monkeypatch, makers).native_backend == "c"

    def no_c() -> tuple[None, str]:
        return None, "the C callback is not used: it is not built"

    p = _fallback(monkeypatch, {**makers, "c": no_c})
    assert p.native_backend == "numba" and p.python_reason == ""

    def no_numba() -> tuple[None, str]:
        return None, "the numba callback needs numba (No module named 'numba')"

    p = _fallback(monkeypatch, {"c": no_c, "numba": no_numba})
    assert p.native_backend == ""
    assert p.python_reason == (
        "no native callback: the C callback is not used: it is not built; "
        "the numba callback needs numba (No module named 'numba')"
    )


def test_the_c_build_reads_the_struct_offsets_of_the_headers(compiled_native: Any) -> None:
    chosen, why = native.make_backend("c")
    assert chosen is not None, why
    assert native.check_layout(chosen.layout) == ""
