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


@njit(cache=True, no_cfunc_wrapper=True)
def condition_number6(J, W) -> float:
    """The 2-norm condition number of ``J (6, 6)``: the ratio of its largest to its smallest singular value, by
    one-sided Jacobi rotations on a copy in ``W (6, 6)`` (accurate singular values to a few ulp relative; a few
    times faster than LAPACK's ``gesdd`` on a 6 x 6 through numba). ``sigma_max / tiny`` when singular."""
    for r in range(6):
        for c in range(6):
            W[r, c] = J[r, c]
    for _sweep in range(60):
        rotated = False
        for p in range(5):
            for q in range(p + 1, 6):
                alpha = beta = gamma = 0.0
                for r in range(6):
                    alpha += W[r, p] * W[r, p]
                    beta += W[r, q] * W[r, q]
                    gamma += W[r, p] * W[r, q]
                if gamma == 0.0 or abs(gamma) <= 1e-16 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.hypot(1.0, zeta))
                c_ = 1.0 / math.sqrt(1.0 + t * t)
                s_ = c_ * t
                for r in range(6):
                    wp, wq = W[r, p], W[r, q]
                    W[r, p] = c_ * wp - s_ * wq
                    W[r, q] = s_ * wp + c_ * wq
        if not rotated:
            break
    hi, lo = 0.0, math.inf
    for c in range(6):
        acc = 0.0
        for r in range(6):
            acc += W[r, c] * W[r, c]
        sv = math.sqrt(acc)
        hi, lo = max(hi, sv), min(lo, sv)
    return hi / max(lo, 2.2250738585072014e-308)


@njit(cache=True, no_cfunc_wrapper=True)
def condition_bound6(J, W) -> float:
    """An upper bound on the 2-norm condition number of ``J (6, 6)``, at most 6 times it: ``||J||_F ||J^-1||_F``
    (the inverse by Gauss-Jordan elimination with partial pivoting in ``W (6, 6)``, its columns left permuted: the
    Frobenius norm does not see it), inflated by ``1e-12`` relative for round-off; ``inf`` when singular."""
    nj = 0.0
    for r in range(6):
        for c in range(6):
            W[r, c] = J[r, c]
            nj += J[r, c] * J[r, c]
    for c in range(6):
        p, big = c, abs(W[c, c])
        for r in range(c + 1, 6):
            if abs(W[r, c]) > big:
                p, big = r, abs(W[r, c])
        if not big > 0.0:
            return math.inf
        if p != c:
            for k in range(6):
                W[c, k], W[p, k] = W[p, k], W[c, k]
        inv = 1.0 / W[c, c]
        W[c, c] = 1.0
        for k in range(6):
            W[c, k] *= inv
        for r in range(6):
            if r != c:
                f = W[r, c]
                W[r, c] = 0.0
                for k in range(6):
                    W[r, k] -= f * W[c, k]
    ni = 0.0
    for r in range(6):
        for c in range(6):
            ni += W[r, c] * W[r, c]
    return math.sqrt(nj * ni) * (1.0 + 1e-12)
