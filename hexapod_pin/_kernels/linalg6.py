"""Compiled 6 x 6 linear algebra of the kernels: a Cholesky solve for the symmetric positive definite platform mass
matrix, an LU factorisation with partial pivoting and its solve, and the transposed solve of ``J_p``. Nothing
here checks inputs."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, no_cfunc_wrapper=True)
def solve_spd6(M, b, x) -> None:
    """``x = M^-1 b`` for a symmetric positive definite ``M (6, 6)`` (Cholesky, no allocation but the factor)."""
    L = np.zeros((6, 6))
    for j in range(6):
        acc = M[j, j]
        for k in range(j):
            acc -= L[j, k] * L[j, k]
        L[j, j] = math.sqrt(acc)
        for i in range(j + 1, 6):
            acc = M[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / L[j, j]
    for i in range(6):  # L y = b
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * x[k]
        x[i] = acc / L[i, i]
    for i in range(5, -1, -1):  # L^T x = y
        acc = x[i]
        for k in range(i + 1, 6):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]


@njit(cache=True, no_cfunc_wrapper=True)
def lu_factor6(A: np.ndarray, piv: np.ndarray) -> bool:
    """LU factorisation of ``A (6, 6)`` in place with partial pivoting (row ``c`` swapped with ``piv[c]``);
    ``False`` if a pivot is exactly zero (singular)."""
    for c in range(6):
        p = c
        big = abs(A[c, c])
        for r in range(c + 1, 6):
            if abs(A[r, c]) > big:
                p, big = r, abs(A[r, c])
        piv[c] = p
        if big == 0.0:
            return False
        if p != c:
            for k in range(6):
                A[c, k], A[p, k] = A[p, k], A[c, k]
        for r in range(c + 1, 6):
            f = A[r, c] / A[c, c]
            A[r, c] = f
            for k in range(c + 1, 6):
                A[r, k] -= f * A[c, k]
    return True


@njit(cache=True, no_cfunc_wrapper=True)
def lu_solve6(LU: np.ndarray, piv: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """``x = A^-1 b`` from :func:`lu_factor6`'s ``LU`` and ``piv``."""
    for r in range(6):
        x[r] = b[r]
    for c in range(6):  # the row interchanges first (the multipliers moved with their rows), then L y = P b
        p = piv[c]
        if p != c:
            x[c], x[p] = x[p], x[c]
    for c in range(6):
        for r in range(c + 1, 6):
            x[r] -= LU[r, c] * x[c]
    for r in range(5, -1, -1):
        acc = x[r]
        for k in range(r + 1, 6):
            acc -= LU[r, k] * x[k]
        x[r] = acc / LU[r, r]


@njit(cache=True, no_cfunc_wrapper=True)
def solve_transposed6(J: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """``x (6,) = J^-T b`` for ``J (6, 6)``: Gaussian elimination with partial pivoting on a copy of ``J^T``.

    Raises ``ZeroDivisionError`` naming the singular Jacobian when a pivot is exactly zero (the callers keep
    ``J_p`` away from singularity: the workspace checks, the plant's limits).
    """
    A = np.empty((6, 6))
    for r in range(6):
        for c in range(6):
            A[r, c] = J[c, r]
    piv = np.empty(6, dtype=np.int64)
    if not lu_factor6(A, piv):
        raise ZeroDivisionError("the platform Jacobian J_p is singular: no servo forces balance this state")
    lu_solve6(A, piv, b, x)
