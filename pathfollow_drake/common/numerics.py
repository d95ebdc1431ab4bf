"""Compiled dense numerics shared by every block's kernels: products of small matrices by
plain loops (BLAS calls cost more than the arithmetic at these sizes), Cholesky solves of
small SPD systems, the smallest singular value of a 3-row task, and 3-vector helpers.

Every kernel of the package is a numba ``@njit(cache=True)`` function at module level,
compiled once and loaded from numba's on-disk cache by every later process (the cache
sits in ``__pycache__`` beside each source file; set ``NUMBA_CACHE_DIR`` for a read-only
install). Kernels take and return plain float64 arrays. A kernel that calls kernels of
another file keeps their compiled code in its own cache entry:
:mod:`pathfollow_drake.common.kernel_cache` drops the package's entries when any kernel
file changes.
"""

import math

import numpy as np
from numba import njit

from .kernel_cache import drop_stale_entries

drop_stale_entries()  # before any kernel loads its entry (module docstring)


__all__ = [
    "cholesky",
    "cholesky_solve",
    "smallest_singular_value",
]


@njit(cache=True)
def _mm(A, B):
    """A B."""
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for l in range(k):
            a = A[i, l]
            for j in range(m):
                out[i, j] += a * B[l, j]
    return out


@njit(cache=True)
def _mv(A, x):
    """A x."""
    n, k = A.shape
    out = np.zeros(n)
    for i in range(n):
        v = 0.0
        for l in range(k):
            v += A[i, l] * x[l]
        out[i] = v
    return out


@njit(cache=True)
def _mtv(A, x):
    """A^T x."""
    n, k = A.shape
    out = np.zeros(k)
    for l in range(n):
        a = x[l]
        for j in range(k):
            out[j] += A[l, j] * a
    return out


@njit(cache=True)
def _mtm(A, B):
    """A^T B."""
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((k, m))
    for l in range(n):
        for i in range(k):
            a = A[l, i]
            for j in range(m):
                out[i, j] += a * B[l, j]
    return out


@njit(cache=True)
def _mmt(A, B):
    """A B^T."""
    n, k = A.shape
    m = B.shape[0]
    out = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            v = 0.0
            for l in range(k):
                v += A[i, l] * B[j, l]
            out[i, j] = v
    return out


@njit(cache=True)
def cholesky(A, relative):
    """The Cholesky factor of a small SPD ``A``, ``(L, ok)``; ``ok`` False when a pivot is
    not above ``relative`` times its diagonal entry (0: not positive definite)."""
    n = A.shape[0]
    Lc = np.zeros((n, n))
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= Lc[j, k] * Lc[j, k]
        if not d > relative * A[j, j]:
            return Lc, False
        Lc[j, j] = math.sqrt(d)
        for i in range(j + 1, n):
            v = A[i, j]
            for k in range(j):
                v -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = v / Lc[j, j]
    return Lc, True


@njit(cache=True)
def cholesky_solve(A, b):
    """``x = A^-1 b`` for a small SPD ``A`` by Cholesky; ``(x, ok)``, ``ok`` False if
    ``A`` is not positive definite."""
    n = A.shape[0]
    x = np.empty(n)
    Lc, ok = cholesky(A, 0.0)
    if not ok:
        return x, False
    for i in range(n):  # L u = b
        v = b[i]
        for k in range(i):
            v -= Lc[i, k] * x[k]
        x[i] = v / Lc[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = u
        v = x[i]
        for k in range(i + 1, n):
            v -= Lc[k, i] * x[k]
        x[i] = v / Lc[i, i]
    return x, True


@njit(cache=True)
def smallest_singular_value(A):
    """Smallest singular value of ``L`` from the 3 x 3 ``A = L L^T``: the smallest
    eigenvalue of ``A`` by the trigonometric solution of its characteristic cubic, LAPACK's
    symmetric eigensolver when ``A`` is close to singular (where the closed form loses
    relative accuracy)."""
    a, b, c, d, e, f = A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2]
    mean = (a + d + f) / 3.0
    off = b * b + c * c + e * e
    spread = math.sqrt(((a - mean) ** 2 + (d - mean) ** 2 + (f - mean) ** 2 + 2.0 * off) / 6.0)
    if spread <= 1e-12 * abs(mean):
        smallest = mean  # A is a multiple of the identity
    else:
        a, d, f = (a - mean) / spread, (d - mean) / spread, (f - mean) / spread
        b, c, e = b / spread, c / spread, e / spread
        half_det = 0.5 * (a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c))
        angle = math.acos(min(1.0, max(-1.0, half_det))) / 3.0
        smallest = mean + 2.0 * spread * math.cos(angle + 2.0 * math.pi / 3.0)
    if smallest < 1e-6 * (3.0 * mean):
        smallest = np.linalg.eigvalsh(np.ascontiguousarray(A))[0]
    return math.sqrt(max(smallest, 0.0))


@njit(cache=True)
def _dot(a, b):
    """Dot product of two 3-vectors (tuples or arrays)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _axpy(alpha, x, y):
    """alpha x + y for 3-vectors, as a tuple."""
    return (alpha * x[0] + y[0], alpha * x[1] + y[1], alpha * x[2] + y[2])


@njit(cache=True)
def _scale(alpha, x):
    return (alpha * x[0], alpha * x[1], alpha * x[2])


@njit(cache=True)
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def _cross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def _skew(w):
    """``[w]x``: the matrix of ``v -> w x v``."""
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2], out[1, 2] = -w[2], w[1], -w[0]
    out[1, 0], out[2, 0], out[2, 1] = w[2], -w[1], w[0]
    return out
