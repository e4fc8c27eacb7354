"""IPOP restarts on convergence: the one wrapper (more.restarts) around MORE, CMA-ES, BOBYQA."""

import math

import numpy as np
import pytest

from more import make_optimizer
from more.core import MORE
from more.estimators.ls import LS
from more.preprocessing import Preprocessing
from more.restarts import Restarts
from more.updates.joint import JointUpdate
from more.updates.schedules import RelativeSchedule
from suite.objectives.testfunctions import make_test_function
from suite.runner.loop import iterate
from suite.runner.spec import derive_seeds


def converge_on_sphere(max_restarts=None, **options) -> tuple[Restarts, list[dict]]:
    """MORE-LS maximising -|x - 3|^2 in 2-d from x = 0 until it restarts or stops."""
    search = MORE(2, np.zeros(2), 1.0, seed=0,
                  surrogate=LS(Preprocessing(reward_transform="standardize")), samples=6,
                  pool_size=12, epsilon=0.5, update=JointUpdate(RelativeSchedule(gamma=0.9)),
                  evaluate_mean=False, **options)
    opt = Restarts(search, max_restarts=max_restarts, restart_growth=2.0)
    infos = []
    for _ in range(3000):
        X = opt.ask()
        opt.tell(X, -np.sum((X - 3.0) ** 2, axis=1))
        infos.append(opt.last_update_info)
        if "restart" in opt.last_update_info or opt.stop():
            break
    return opt, infos


def test_tol_fun_restart_resets_the_distribution_and_doubles_the_batch():
    opt, infos = converge_on_sphere()
    info = infos[-1]
    assert info["restart"] == 1 == opt.restarts
    assert info["restart_reason"].startswith("returns of the last")
    # the search had found the optimum before it restarted
    assert np.linalg.norm(opt.best_x - 3.0) < 1e-5
    best = opt.best_return
    # IPOP: the initial distribution again, twice the samples, pool and first batch
    assert np.array_equal(opt.mean, np.zeros(2))
    assert np.array_equal(opt.cov, np.eye(2))
    assert opt.last_model is None  # the new search has fitted nothing yet
    assert (opt.samples, opt.pool_size) == (12, 24)
    assert len(opt.pool) == 0 and opt.stop() is None
    X = opt.ask()
    assert X.shape == (12, 2)  # the new first batch
    opt.tell(X, -np.sum((X - 3.0) ** 2, axis=1))
    assert opt.ask().shape == (12, 2)
    assert opt.best_return == best  # the best sample survives the restart
    assert opt.evaluations == sum(6 for _ in infos) + 12


def test_tol_fun_window_is_cmaes_history_length():
    """10 + ceil(30 d / n) iterations (Hansen 2016, appendix B.3): no restart before it."""
    opt, infos = converge_on_sphere()
    assert len(infos) >= 10 + math.ceil(30 * 2 / 6)


def test_without_restarts_the_run_goes_on_to_tol_std():
    """max_restarts=0 is the MORE of before restarts: TolFun does not stop it."""
    opt, infos = converge_on_sphere(max_restarts=0, tol_std=1e-7)
    assert all("restart" not in i for i in infos) and opt.restarts == 0
    assert opt.converged().startswith("every standard deviation")
    assert opt.stop() == "converged: every standard deviation below tol_std=1e-07"
    assert len(infos) > 10 + math.ceil(30 * 2 / 6)


def test_surrogate_forgets_its_carried_state_on_restart():
    opt = make_optimizer("more-rls", dim=2, mean=np.zeros(2), sigma=1.0, seed=1,
                         tol_fun=1e-3)
    while opt.restarts == 0:
        X = opt.ask()
        opt.tell(X, -np.sum((X - 3.0) ** 2, axis=1))
        assert opt.evaluations < 5000
    assert opt.surrogate.state.m is None and opt.surrogate.state.P is None


@pytest.mark.parametrize("bad, message", [
    ({"restart_growth": 0.5}, r"restart_growth: expected a number >= 1, got 0.5"),
    ({"max_restarts": -1}, r"max_restarts: expected an integer >= 0, got -1"),
    ({"tol_fun": 0.0}, r"tol_fun: expected a positive finite number, got 0.0"),
])
def test_bad_restart_options(bad, message):
    with pytest.raises(ValueError, match=message):
        make_optimizer("more-rls", dim=3, **bad)


def test_restart_leaves_the_rosenbrock_local_minimum():
    """Rosenbrock-8, seed 15 of a sweep: more-kf converges to the local minimum near
    (-1, 1, ..., 1) (f = 3.9859); the restart then finds the global one (f < 1e-8).  With
    the reward transform of that sweep, ``"robust"`` (with the default ``"log"`` this seed
    finds the global minimum without a restart)."""
    obj = make_test_function("rosenbrock-8")
    _, seed = derive_seeds(15)

    def run(**options):
        opt = make_optimizer("more-kf", dim=8, mean=obj.initial_mean,
                             sigma=obj.initial_sigma, seed=seed, reward_transform="robust",
                             **options)
        loop = iterate(opt, obj, 15000, stop_at_final_target=True)
        for _ in loop:
            pass
        return opt, loop

    opt, loop = run(max_restarts=0, tol_std=1e-6)
    assert opt.stop().startswith("converged: every standard deviation")
    assert abs(loop.best_error - 3.98589) < 1e-4
    opt, loop = run()
    assert opt.restarts == 1 and loop.best_error < 1e-8


def test_cmaes_restarts_with_twice_the_population():
    """IPOP-CMA-ES (more.baselines.cma): on convergence a new CMA from the initial distribution."""
    opt = make_optimizer("cmaes", dim=2, mean=np.zeros(2), sigma=1.0, seed=0)
    n0 = opt.samples
    while opt.restarts == 0:
        X = opt.ask()
        opt.tell(X, -np.sum((X - 3.0) ** 2, axis=1))
        assert opt.evaluations < 20000
    assert opt.stop() is None
    assert opt.samples == 2 * n0 and opt.ask().shape == (2 * n0, 2)
    assert np.array_equal(opt.mean, np.zeros(2)) and np.allclose(opt.cov, np.eye(2))
    assert np.linalg.norm(opt.best_x - 3.0) < 1e-5


def test_cmaes_without_restarts_stops_converged():
    opt = make_optimizer("cmaes", dim=2, mean=np.zeros(2), sigma=1.0, seed=0, max_restarts=0)
    while not opt.stop():
        X = opt.ask()
        opt.tell(X, -np.sum((X - 3.0) ** 2, axis=1))
        assert opt.evaluations < 20000
    assert opt.stop() == "converged: cmaes.CMA.should_stop()" and opt.restarts == 0


def test_evaluate_mean_puts_the_mean_first_in_every_batch():
    opt = make_optimizer("more-rls", dim=3, mean=np.ones(3), sigma=0.5, seed=0,
                         evaluate_mean=True)
    for _ in range(3):
        X = opt.ask()
        assert np.array_equal(X[0], opt.mean) and not np.allclose(X[1], opt.mean)
        opt.tell(X, -np.sum(X**2, axis=1))


class Countdown:
    """A restartable search stub: converged after ``n`` tells; ``restarted`` grows ``size``."""

    def __init__(self, n, size=4, rng=None):
        self.n, self.size, self.told = n, size, 0
        self.rng = np.random.default_rng(0) if rng is None else rng
        self.mean, self.cov = np.zeros(2), np.eye(2)

    def ask(self):
        return self.rng.standard_normal((self.size, 2))

    def tell(self, X, returns):
        self.told += 1

    def stop(self):
        return None

    def converged(self):
        return "countdown" if self.told >= self.n else None

    def restarted(self, growth):
        return Countdown(self.n, math.ceil(self.size * growth), self.rng)


def test_wrapper_restarts_what_reports_convergence_and_keeps_the_best():
    opt = Restarts(Countdown(2), max_restarts=2, restart_growth=1.5)
    sizes, best = [], []
    for k in range(8):
        X = opt.ask()
        sizes.append(len(X))
        opt.tell(X, np.full(len(X), float(k % 3)))
        best.append(opt.best_return)
    # restarts after tells 2 and 4; then used up: the third search goes on
    assert sizes == [4, 4, 6, 6, 9, 9, 9, 9] and opt.restarts == 2
    assert best == [0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
    assert opt.evaluations == sum(sizes) and opt.size == 9  # the search's own attribute


def test_wrapper_does_not_restart_a_non_finite_search():
    search = Countdown(0)
    search.cov = np.full((2, 2), np.nan)
    opt = Restarts(search)
    opt.tell(opt.ask(), np.zeros(4))
    assert opt.restarts == 0 and opt.search is search


def test_wrapper_has_no_update_record_where_the_search_keeps_none():
    """CMA-ES keeps no last_update_info: neither does its wrapper (suite.bench counts on it)."""
    opt = make_optimizer("cmaes", dim=2, seed=0)
    opt.tell(opt.ask(), np.zeros(opt.samples))
    assert getattr(opt, "last_update_info", None) is None
    more = make_optimizer("more-ls", dim=2, seed=0)
    assert more.last_update_info == {}  # the search's, before any tell
    X = more.ask()
    more.tell(X, -np.sum(X**2, axis=1))
    assert more.last_update_info["iteration"] == 1
