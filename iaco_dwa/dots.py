"""Dot products that give the same bits on every CPU.

numpy hands ``@`` (and ``np.dot``) on float arrays to its BLAS, OpenBLAS, which picks its kernels by the CPU it
finds (Haswell, SkylakeX, Zen, ...) and sums the products in a kernel's own order, with or without fused
multiply-adds. The same episode then drove differently on two machines with the same packages:
``corridor_blocked`` reached in 47.0 s with ``OPENBLAS_CORETYPE=SkylakeX`` and in 45.1 s with ``Zen``
(``tests/test_cpu_independent.py``). These functions sum the products in one fixed order with numpy's
element-wise multiply and add, each rounded once, which no CPU changes.
"""

from __future__ import annotations

import numpy as np

__all__ = ["dot", "matvec_rows", "vdot"]


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(...,)`` the dot product of the last axis of ``a`` ``(..., K)`` with ``b`` ``(K,)``: what ``a @ b``
    gives, summed as ``a[..., 0] * b[0] + a[..., 1] * b[1] + ...`` (left to right)."""
    out = a[..., 0] * b[0]
    for k in range(1, b.shape[0]):
        out = out + a[..., k] * b[k]
    return out


def vdot(a: np.ndarray, b: np.ndarray) -> float:
    """The dot product of two short vectors ``(K,)`` as a float, summed left to right."""
    s = float(a[0]) * float(b[0])
    for k in range(1, len(b)):
        s += float(a[k]) * float(b[k])
    return s


def matvec_rows(a: np.ndarray, m: np.ndarray) -> np.ndarray:
    """``(N, J)``: each row of ``a`` ``(N, K)`` times the matrix ``m`` ``(K, J)`` (what ``a @ m`` gives), each
    entry summed over ``k`` left to right."""
    out = a[:, 0, None] * m[0]  # all J columns at once: per entry the same products and sums as dot's
    for k in range(1, m.shape[0]):
        out = out + a[:, k, None] * m[k]
    return out
