"""PI^BB (more.baselines.pibb): weights, mean and covariance of one update by hand."""

import math

import numpy as np
import pytest

from more.baselines.pibb import PIBB, pibb_weights

X = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])
R = np.array([3.0, 1.0, 0.0])  # costs -3, -1, 0: (J - min J) / (max J - min J) = 0, 2/3, 1
RAW = np.array([1.0, math.exp(-20 / 3), math.exp(-10.0)])
P = RAW / RAW.sum()


def test_weights_derived_by_hand():
    np.testing.assert_allclose(pibb_weights(R, 10.0), P)
    np.testing.assert_allclose(pibb_weights(np.ones(4), 10.0), np.full(4, 0.25))


def told(cls=PIBB, **options):
    opt = cls(2, np.zeros(2), 1.0, seed=0, samples=3, **options)
    opt.ask()
    opt.tell(X, R)
    return opt


def test_one_update_derived_by_hand_diagonal():
    """Mean sum P_k theta_k; the diagonal of sum P_k theta_k theta_k^T (old mean 0)."""
    opt = told()
    np.testing.assert_allclose(opt.mean, [P[0] - P[2], P[1] - P[2]])
    var = np.array([P[0] + P[2], P[1] + P[2]])
    var = np.maximum(var, 0.01 * var.max())  # the relative lower bound
    np.testing.assert_allclose(opt.cov, np.diag(var))


class Filtered(PIBB):
    """PI^BB with other constants of the class: a low-pass filter, no lower bound."""

    covar_learning_rate, covar_lower_bound = 0.5, 0.0


class Bounded(PIBB):
    covar_lower_bound = 0.2


def test_one_update_derived_by_hand_full_with_learning_rate():
    opt = told(Filtered, diagonal=False)
    full = np.array([[P[0] + P[2], P[2]], [P[2], P[1] + P[2]]])
    np.testing.assert_allclose(opt.cov, 0.5 * np.eye(2) + 0.5 * full)


def test_lower_bound_raises_small_eigenvalues_relative_to_the_largest():
    opt = told(Bounded, diagonal=False)
    assert type(opt.restarted(2.0)) is Bounded  # a restart keeps the constants
    vals = np.linalg.eigvalsh(opt.cov)
    assert vals.min() == pytest.approx(0.2 * vals.max())


@pytest.mark.parametrize(("options", "message"), [
    ({"eliteness": 0.0}, "eliteness: expected a positive"),
    ({"samples": 1}, "samples: expected an integer >= 2"),
    ({"diagonal": 1}, "diagonal: expected true or false"),
])
def test_bad_options_are_refused(options, message):
    with pytest.raises(ValueError, match=message):
        PIBB(3, **options)
