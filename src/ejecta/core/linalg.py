"""Small dense linear algebra for the jitted filters: Cholesky factor and solve in place.

Leading m x m blocks of preallocated arrays, so that a filter cycle allocates nothing (Golub &
Van Loan, *Matrix Computations*, 4th ed. 2013, Alg. 4.2.1, and forward/back substitution).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def cholesky_inplace(A: np.ndarray, m: int) -> bool:
    """Lower Cholesky factor of the leading m x m block of A, in place; False if not PD."""
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, m):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
        for i in range(j):
            A[i, j] = 0.0
    return True


@njit(cache=True)
def chol_solve(L: np.ndarray, m: int, b: np.ndarray, out: np.ndarray) -> None:
    """Solve (L L^T) out = b for the leading m x m factor L."""
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(m - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, m):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@njit(cache=True)
def chol_solve_rows(L: np.ndarray, m: int, B: np.ndarray, n: int, X: np.ndarray) -> None:
    """Solve (L L^T) X[i, :m] = B[i, :m] for the rows i < n (the gain K = P H^T S^-1 of a
    symmetric S = L L^T, one row at a time); the same arithmetic as :func:`chol_solve` per row,
    in one call."""
    for i in range(n):
        for r in range(m):
            s = B[i, r]
            for c in range(r):
                s -= L[r, c] * X[i, c]
            X[i, r] = s / L[r, r]
        for r in range(m - 1, -1, -1):
            s = X[i, r]
            for c in range(r + 1, m):
                s -= L[c, r] * X[i, c]
            X[i, r] = s / L[r, r]
