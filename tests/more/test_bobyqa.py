"""The BOBYQA bridge: the same points as nlopt called directly, restarts, bounds, cleanup."""

import gc
import threading

import nlopt
import numpy as np
import pytest

from more import make_optimizer
from more.baselines.bobyqa import BOBYQA


def rosenbrock(x):
    return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


def direct_nlopt(f, x0, step, lower=None, upper=None):
    """Every point nlopt's BOBYQA evaluates when it drives the loop itself."""
    points = []

    def objective(x, grad):
        points.append(np.array(x, dtype=np.float64))
        return f(x)

    opt = nlopt.opt(nlopt.LN_BOBYQA, len(x0))
    if lower is not None:
        opt.set_lower_bounds(lower)
    if upper is not None:
        opt.set_upper_bounds(upper)
    opt.set_min_objective(objective)
    opt.set_initial_step(step)
    try:
        opt.optimize(np.array(x0, dtype=np.float64))
    except nlopt.RoundoffLimited:
        pass
    return points


def bridged(f, n, **kwargs):
    opt = make_optimizer("bobyqa", **kwargs)  # BOBYQA in the restart wrapper
    points = []
    for _ in range(n):
        X = opt.ask()
        assert X.shape == (1, opt.dim)
        points.append(X[0])
        opt.tell(X, np.array([-f(X[0])]))
    return opt, points


def test_same_points_as_nlopt_called_directly():
    x0 = np.zeros(6)
    direct = direct_nlopt(rosenbrock, x0, 0.7)
    assert len(direct) > 100  # nlopt ran to its end (roundoff-limited)
    opt, points = bridged(rosenbrock, len(direct), dim=6, mean=x0, sigma=0.7)
    assert len(points) == len(direct)
    for a, b in zip(points, direct, strict=True):
        assert np.array_equal(a, b)
    best = min(direct, key=rosenbrock)
    assert np.array_equal(opt.mean, best)  # the centre is the best point of the run


def test_restart_from_the_best_point_with_the_initial_step():
    x0 = np.zeros(3)
    first = direct_nlopt(rosenbrock, x0, 0.5)
    best = min(first, key=rosenbrock)
    second = direct_nlopt(rosenbrock, best, 0.5)
    opt, points = bridged(rosenbrock, len(first) + 20, dim=3, mean=x0, sigma=0.5)
    for a, b in zip(points, first + second[:20], strict=True):
        assert np.array_equal(a, b)
    assert opt.restarts == 1 and opt.last_result == "ROUNDOFF_LIMITED"
    assert opt.stop() is None


def test_stop_gives_nlopt_reason_when_restarts_are_used_up():
    opt = make_optimizer("bobyqa", dim=2, sigma=0.5, max_restarts=0)
    evaluations = 0
    while opt.stop() is None and evaluations < 5000:
        X = opt.ask()
        opt.tell(X, -np.sum((X - 1.0) ** 2, axis=1))
        evaluations += 1
    assert opt.stop().startswith("converged: nlopt BOBYQA finished (")
    assert np.allclose(opt.mean, 1.0)
    with pytest.raises(RuntimeError, match="nothing to ask"):
        opt.ask()


def test_bounds_give_the_same_points_as_nlopt():
    lower, upper = np.full(4, -0.5), np.full(4, 0.8)
    direct = direct_nlopt(rosenbrock, np.zeros(4), 0.3, lower, upper)
    _, points = bridged(
        rosenbrock, len(direct), dim=4, mean=np.zeros(4), sigma=0.3, lower=-0.5, upper=0.8
    )
    for a, b in zip(points, direct, strict=True):
        assert np.array_equal(a, b)
    assert np.all(np.vstack(points) >= -0.5) and np.all(np.vstack(points) <= 0.8)


def test_maximises_and_reports_mean_and_cov():
    opt = make_optimizer("bobyqa", dim=3, mean=np.ones(3), sigma=0.5, seed=0)
    assert np.allclose(opt.cov, 0.25 * np.eye(3))  # sigma^2 I before any value
    for _ in range(200):
        X = opt.ask()
        opt.tell(X, -np.sum(X**2, axis=1))  # maximum at 0
    assert np.sum(opt.mean**2) < 1e-10
    assert opt.cov.shape == (3, 3) and np.allclose(opt.cov, opt.step**2 * np.eye(3))
    assert opt.step < 0.5


def test_bad_input():
    with pytest.raises(ValueError, match=r"lower, upper: expected lower < upper"):
        BOBYQA(2, lower=1.0, upper=0.0)
    with pytest.raises(ValueError, match=r"mean: expected a point inside the bounds"):
        BOBYQA(2, mean=np.array([2.0, 0.0]), upper=1.0)
    with pytest.raises(ValueError, match=r"lower: expected a number or 2 numbers"):
        BOBYQA(2, lower=[0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"max_restarts: expected an integer >= 0, got -1"):
        make_optimizer("bobyqa", dim=2, max_restarts=-1)
    opt = BOBYQA(2)
    X = opt.ask()
    with pytest.raises(ValueError, match=r"X: expected the point of the last ask\(\)"):
        opt.tell(X + 1.0, np.zeros(1))
    with pytest.raises(ValueError, match=r"option 'lower' of bobyqa: expected a number or a list"):
        make_optimizer("bobyqa", dim=2, lower="low")


def test_worker_thread_ends_when_the_optimiser_is_dropped():
    def nlopt_threads() -> list[threading.Thread]:
        return [t for t in threading.enumerate() if t.name == "bobyqa-nlopt"]

    before = set(nlopt_threads())  # other tests' optimisers may still be collected
    opt = BOBYQA(3)
    opt.ask()  # nlopt's thread now waits for a value
    (mine,) = set(nlopt_threads()) - before
    del opt
    gc.collect()
    mine.join(timeout=5.0)
    assert not mine.is_alive()


def test_close_joins_the_worker_thread():
    opt = make_optimizer("bobyqa", dim=3, seed=0)
    opt.ask()
    thread = opt.search._run._thread
    assert thread.is_alive()
    opt.close()  # returns once nlopt has unwound: the thread has ended
    assert not thread.is_alive()
    opt.close()  # idempotent
