"""Quadratic feature map and the quadratic model it parameterises (thesis section 4.1.2).

The surrogate is ``f(x) = x^T R x + x^T r + r0`` (section 4.1.1).  The regression uses
``phi(x) = [1, x, tril(x x^T)]`` with ``D = 1 + d + d(d+1)/2`` features (eq. 4.2); the
entry of ``tril(x x^T)`` at (i, j), i >= j, is ``x_i x_j``.  Hence the coefficient of
``x_i^2`` is ``R_ii`` and that of ``x_i x_j`` (i > j) is ``2 R_ij``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np


class Quadratic(NamedTuple):
    """``f(x) = x^T R x + x^T r + r0`` with symmetric ``R`` (unpacks as ``R, r, r0``)."""

    R: np.ndarray
    r: np.ndarray
    r0: float

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Evaluate on rows of ``X`` (n, d) -> (n,)."""
        X = np.atleast_2d(X)
        return np.einsum("ni,ij,nj->n", X, self.R, X) + X @ self.r + self.r0


def n_features(dim: int) -> int:
    """``D = 1 + d + d(d+1)/2``."""
    return 1 + dim + dim * (dim + 1) // 2


@lru_cache(maxsize=64)
def tril_indices(dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices (i >= j) of ``tril(x x^T)`` in feature order."""
    i, j = np.tril_indices(dim)
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def quadratic_features(X: np.ndarray) -> np.ndarray:
    """Design matrix (eq. 4.2): rows ``[1, x, tril(x x^T)]``, shape (n, D)."""
    X = np.atleast_2d(np.asarray(X, dtype=np.float64))
    n, d = X.shape
    i, j = tril_indices(d)
    return np.hstack([np.ones((n, 1)), X, X[:, i] * X[:, j]])


def beta_to_quadratic(beta: np.ndarray, dim: int) -> Quadratic:
    """Coefficients ``beta`` (D,) of ``phi`` -> ``Quadratic(R, r, r0)``."""
    i, j = tril_indices(dim)
    q = beta[1 + dim :]
    R = np.zeros((dim, dim))
    R[i, j] = q
    R = 0.5 * (R + R.T)  # off-diagonal: R_ij = q_ij / 2; diagonal: R_ii = q_ii
    return Quadratic(R, np.array(beta[1 : 1 + dim], dtype=np.float64), float(beta[0]))


def quadratic_to_beta(model: Quadratic) -> np.ndarray:
    """Inverse of :func:`beta_to_quadratic`."""
    R, r, r0 = model
    d = r.shape[0]
    i, j = tril_indices(d)
    Rs = 0.5 * (R + R.T)
    q = np.where(i == j, 1.0, 2.0) * Rs[i, j]
    return np.concatenate([[r0], r, q])


def affine_feature_map(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Matrix ``M`` (D, D) with ``phi(A z + b) . beta == phi(z) . (M @ beta)`` for all z.

    Substituting ``u = A z + b`` into ``c + l^T u + u^T Q u`` gives
    ``c' = c + l^T b + b^T Q b``, ``l' = A^T l + 2 A^T Q b`` and ``Q' = A^T Q A``; this
    function writes that (exact, linear in beta) map as a matrix so that a Gaussian
    belief ``N(m, P)`` over beta maps to ``N(M m, M P M^T)``.  Used by the RLS surrogate
    to carry its state between the whitened coordinates of successive iterations.
    """
    d = A.shape[0]
    i, j = tril_indices(d)
    D = n_features(d)
    M = np.zeros((D, D))
    M[0, 0] = 1.0
    M[0, 1 : 1 + d] = b
    M[1 : 1 + d, 1 : 1 + d] = A.T
    # quadratic basis element (i, j): Q = (e_i e_j^T + e_j e_i^T) / 2
    M[0, 1 + d :] = b[i] * b[j]
    M[1 : 1 + d, 1 + d :] = A[i, :].T * b[j] + A[j, :].T * b[i]
    k, m = i, j  # rows: new quadratic coefficient (k, m), k >= m
    Ak_i = A[i][:, k]  # (nq_old, nq_new) = A[i_old, k_new]
    Am_j = A[j][:, m]
    Am_i = A[i][:, m]
    Ak_j = A[j][:, k]
    scale = np.where(k == m, 0.5, 1.0)
    M[1 + d :, 1 + d :] = (scale[None, :] * (Ak_i * Am_j + Ak_j * Am_i)).T
    return M


def apply_affine_feature_map(
    A: np.ndarray, b: np.ndarray, X: np.ndarray, out: np.ndarray | None = None,
    work: dict[str, np.ndarray] | None = None,
) -> np.ndarray:
    """``affine_feature_map(A, b) @ X`` without the ``D x D`` matrix: each column of ``X``
    (D, n) is a coefficient vector ``[c, l, tril Q]`` and is mapped by the substitution of
    :func:`affine_feature_map` itself, ``c' = c + l^T b + b^T Q b``, ``l' = A^T (l + 2 Q b)``,
    ``Q' = A^T Q A``.

    ``O(n d^3)`` instead of the dense product's ``O(n D^2) = O(n d^4)``; the two agree to
    rounding (``tests/more/test_features_preprocessing.py``). ``out`` (D, n) takes the
    result; ``work`` keeps the temporaries (two of ``d^2`` floats per column, 26 MB each
    for a d = 50 belief) from call to call: a fresh array of that size costs as much in
    page faults as the products themselves (``docs/results/bench-scaling.md``, 'The full
    model's carry-over by substitution'). Neither changes a bit of the result. The columns
    are mapped in chunks of :data:`CHUNK_BYTES` of temporaries (one chunk up to d = 50 for
    a belief: 1,326 columns; 838 columns of the 5,151 at d = 100).
    """
    d = A.shape[0]
    n = X.shape[1]
    out = np.empty_like(X) if out is None else out
    work = {} if work is None else work
    width = max(1, min(n, CHUNK_BYTES // (8 * d * d)))
    for start in range(0, n, width):
        cols = slice(start, min(n, start + width))
        _substitute(A, b, X[:, cols], out[:, cols], work, width)
    return out


CHUNK_BYTES = 64 * 2**20
"""The most memory one of :func:`apply_affine_feature_map`'s two large temporaries takes."""


def _substitute(A: np.ndarray, b: np.ndarray, X: np.ndarray, out: np.ndarray,
                work: dict[str, np.ndarray], width: int) -> None:
    """:func:`apply_affine_feature_map` on the columns of ``X`` (at most ``width``) into
    ``out``, with the temporaries of ``work``."""
    d = A.shape[0]
    i, j = tril_indices(d)
    n = X.shape[1]
    c, lin, q = X[0], X[1 : 1 + d], X[1 + d :]
    factor = _tril_factors(d)
    # Q[i, j, :] = Q[j, i, :] for every column, columns last: the tril coefficient of
    # x_i x_j (i > j) is 2 Q_ij (module doc)
    Q = work_buffer(work, "Q", (d * d * width,))[: d * d * n].reshape(d * d, n)
    half = work_buffer(work, "tril", (len(i) * width,))[: len(i) * n].reshape(len(i), n)
    np.multiply(q, factor[0], out=half)
    Q[i * d + j] = half
    Q[j * d + i] = half
    Qb = (b @ Q.reshape(d, d * n)).reshape(d, n)  # (Q b)[k, :], Q symmetric
    AtQ = work_buffer(work, "AtQ", (d * d * width,))[: d * d * n].reshape(d, d * n)
    np.matmul(A.T, Q.reshape(d, d * n), out=AtQ)
    # [k, m, :] = sum_j A[j, m] (A^T Q)[k, j] = (A^T Q A)[k, m], into Q's memory (used up)
    AtQA = np.matmul(A.T, AtQ.reshape(d, d, n), out=Q.reshape(d, d, n))
    out[0] = c + b @ lin + b @ Qb
    out[1 : 1 + d] = A.T @ (lin + 2.0 * Qb)
    np.take(AtQA.reshape(d * d, n), i * d + j, axis=0, out=half)
    np.multiply(half, factor[1], out=out[1 + d :])


@lru_cache(maxsize=64)
def _tril_factors(dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Per tril coefficient (a column): ``Q_ij`` from it (1 on the diagonal, 1/2 off it) and
    it from ``Q_ij`` (1, 2)."""
    i, j = tril_indices(dim)
    off = (i != j)[:, None]
    half, double = np.where(off, 0.5, 1.0), np.where(off, 2.0, 1.0)
    half.setflags(write=False)
    double.setflags(write=False)
    return half, double


def work_buffer(work: dict[str, np.ndarray], name: str, shape: tuple[int, ...]) -> np.ndarray:
    """The array ``work[name]`` of ``shape``, made anew where it is missing or of another
    shape."""
    buf = work.get(name)
    if buf is None or buf.shape != shape:
        buf = work[name] = np.empty(shape)
    return buf
