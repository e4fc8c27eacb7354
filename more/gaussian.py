"""Entropy and KL divergence of Gaussian search distributions (the bounds of MORE's update)."""

from __future__ import annotations

import math

import numpy as np


def gaussian_entropy(cov: np.ndarray) -> float:
    """``H(N(., cov)) = 1/2 log |2 pi e cov|``."""
    d = cov.shape[0]
    return 0.5 * (d * math.log(2.0 * math.pi * math.e) + float(np.linalg.slogdet(cov)[1]))


def gaussian_kl(mean1, cov1, mean0, cov0) -> float:
    """``KL(N(mean1, cov1) || N(mean0, cov0))``."""
    d = len(mean0)
    L0 = np.linalg.cholesky(cov0)
    A = np.linalg.solve(L0, cov1)
    A = np.linalg.solve(L0, A.T)  # L0^-1 cov1 L0^-T
    dm = np.linalg.solve(L0, np.asarray(mean0) - np.asarray(mean1))
    logdet = 2.0 * np.log(np.diag(L0)).sum() - np.linalg.slogdet(cov1)[1]
    return 0.5 * float(np.trace(A) + dm @ dm - d + logdet)
