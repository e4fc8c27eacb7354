"""Test functions as objectives."""

import numpy as np
import pytest

from suite.objectives.testfunctions import TEST_FUNCTIONS, make_test_function


@pytest.mark.parametrize("name", ["rosenbrock-15", "sphere-10", "ellipsoid-8", "rastrigin-5"])
def test_minimum_is_zero_and_returns_are_negated(name):
    obj = make_test_function(name)
    x_star = np.ones((1, obj.dim)) if name.startswith("rosenbrock") else np.zeros((1, obj.dim))
    assert obj.f(x_star)[0] == pytest.approx(obj.f_min, abs=1e-12)
    X = obj.initial_mean + obj.initial_sigma * np.random.default_rng(0).standard_normal(
        (6, obj.dim)
    )
    np.testing.assert_array_equal(obj(X), -obj.f(X))
    assert np.all(obj.f(X) > 0)
    assert obj(X).shape == (6,) and obj.initial_mean.shape == (obj.dim,) and obj.initial_sigma > 0


def test_rosenbrock_formula():
    obj = make_test_function("rosenbrock-2")
    assert obj.f(np.array([[0.0, 0.0]]))[0] == 1.0
    assert obj.f(np.array([[1.0, 2.0]]))[0] == 100.0


def test_listing_builds():
    for name in TEST_FUNCTIONS:
        assert make_test_function(name, seed=0).name == name


def test_noisy_variant_is_seeded():
    X = np.zeros((5, 15))
    a, b, c = (make_test_function("rosenbrock-15-noisy", seed=s) for s in (1, 1, 2))
    ya, yb, yc = a(X), b(X), c(X)
    np.testing.assert_array_equal(ya, yb)
    assert not np.array_equal(ya, yc)
    assert not np.array_equal(a(X), ya)  # the noise sequence goes on
    np.testing.assert_array_equal(a.f(X), make_test_function("rosenbrock-15").f(X))
    assert 0 < np.std(ya - (-a.f(X))) < 1.0


def test_deterministic_without_noise():
    obj = make_test_function("sphere-3")
    X = np.random.default_rng(1).standard_normal((4, 3))
    np.testing.assert_array_equal(obj(X), obj(X))


@pytest.mark.parametrize(
    "thetas, message",
    [
        (np.zeros((2, 4)), r"thetas: expected shape \(N, 3\), got \(2, 4\)"),
        (np.zeros(3), r"thetas: expected shape \(N, 3\), got \(3,\)"),
        (
            np.array([[0.0, np.nan, 0.0]]),
            r"thetas: expected finite values, got nan at index \(0, 1\)",
        ),
        (np.array([[np.inf, 0.0, 0.0]]), r"thetas: expected finite values, got inf"),
    ],
)
def test_bad_thetas(thetas, message):
    with pytest.raises(ValueError, match=message):
        make_test_function("sphere-3")(thetas)


def test_unknown_names():
    with pytest.raises(
        ValueError, match=r"unknown test function 'rosenbrok'; did you mean 'rosenbrock'"
    ):
        make_test_function("rosenbrok-15")
    with pytest.raises(ValueError, match=r"expected a name like 'rosenbrock-15'"):
        make_test_function("rosenbrock")
    with pytest.raises(ValueError,
                       match=r"dim: expected an integer in 2..10000 for rosenbrock, got 1"):
        make_test_function("rosenbrock-1")


def test_evaluate_flags_points_below_the_target_from_noise_free_values():
    from suite.objectives.testfunctions import TARGET_F, make_test_function

    obj = make_test_function("rosenbrock-4-noisy", seed=0)
    X = np.vstack([np.ones(4), np.ones(4) + 1e-3, np.zeros(4)])
    returns, errors, solved = (lambda e: (e.returns, e.errors, e.solved))(obj.evaluate(X))
    assert solved.tolist() == [True, False, False]
    np.testing.assert_array_equal(errors, obj.f(X))  # f* = 0: the error is the noise-free f
    assert obj.f(X)[0] < TARGET_F <= obj.f(X)[1]
    assert returns.shape == (3,) and not np.array_equal(returns, -obj.f(X))  # noise added
