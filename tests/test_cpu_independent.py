"""The same episode gives the same bits on every CPU: no result goes through BLAS (iaco_dwa/dots.py).

numpy's OpenBLAS picks its kernels by the CPU; ``OPENBLAS_CORETYPE`` makes one machine run another CPU's
kernels. Before iaco_dwa.dots, ``corridor_blocked`` reached in 47.0 s with the SkylakeX kernels and 45.1 s with
Zen's, and a test's counterfactual reached on one machine and ended stuck on the other.
"""

from __future__ import annotations

import ast
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Prescott (SSE3) runs on every x86-64 CPU; Haswell needs AVX2. The first also turns numpy's own SIMD loops
# above SSE4 off (its arctan2, hypot, ... differ from one instruction set to the next in the last bit).
CORES = ("Prescott", "Haswell")
NO_SIMD = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"

PROBE = """
import numpy as np
r = np.random.default_rng(0)
print(repr(float(r.standard_normal(1001) @ r.standard_normal(1001))))
"""

EPISODES = """
from experiments.fingerprint import fingerprint_line
for job in (("scn", "corridor_blocked", "iaco-dwa", 0), ("scn", "carton_overtaking", "iaco-dwa", 0),
            ("barn", 30, "iaco-dwa", 0)):
    print(fingerprint_line(job))
"""


def _avx2() -> bool:
    try:
        return " avx2" in Path("/proc/cpuinfo").read_text()
    except OSError:
        return False


def _run(code: str, core: str, simd: bool = True) -> str:
    env = {**os.environ, "OPENBLAS_CORETYPE": core, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    if not simd:
        env["NPY_DISABLE_CPU_FEATURES"] = NO_SIMD
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


needs_x86 = pytest.mark.skipif(
    platform.machine() not in ("x86_64", "AMD64") or not _avx2(), reason="OpenBLAS x86 core types (AVX2)"
)


@needs_x86
def test_the_two_core_types_sum_a_blas_dot_differently() -> None:
    # what makes the test below able to fail: the same numpy dot, different bits on the two kernels
    assert _run(PROBE, CORES[0]) != _run(PROBE, CORES[1])


@needs_x86
def test_episodes_are_the_same_bits_with_either_cores_blas_and_numpys_simd() -> None:
    a, b = _run(EPISODES, CORES[0], simd=False), _run(EPISODES, CORES[1])
    assert len(a.splitlines()) == 3 and a == b


def _blas_calls(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
            found.append(f"{path.name}:{node.lineno} @")
        elif isinstance(node, ast.Attribute) and node.attr in (
            "dot",
            "matmul",
            "inner",
            "vdot",
            "einsum",
            "tensordot",
        ):
            # np.dot(...), numpy.einsum(...), and an array's own a.dot(b)
            if node.attr == "dot" or (isinstance(node.value, ast.Name) and node.value.id in ("np", "numpy")):
                found.append(f"{path.name}:{node.lineno} np.{node.attr}")
        elif isinstance(node, ast.Attribute) and node.attr == "linalg":
            found.append(f"{path.name}:{node.lineno} linalg")
    return found


def test_no_code_that_drives_the_robot_or_plans_calls_blas() -> None:
    files = [p for d in ("iaco_dwa", "sim", "examples") for p in sorted((ROOT / d).rglob("*.py"))]
    assert len(files) > 50
    assert [hit for p in files for hit in _blas_calls(p)] == []


def test_the_check_finds_a_matrix_product(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("import numpy as np\nx = np.ones(2) @ np.ones(2)\ny = np.dot(x, x)\nz = x.dot(x)\n")
    assert _blas_calls(f) == ["m.py:2 @", "m.py:3 np.dot", "m.py:4 np.dot"]
