"""The lq-CMA-ES bridge: the same points as ``cma.fmin_lq_surr2`` called directly, bit for bit;
seeds, bad input, the contract's properties, stop conditions and single-threaded BLAS."""

import cma
import numpy as np
import pytest
from threadpoolctl import threadpool_info

from more.baselines.lq_cmaes import LQCMAES, cma_options


def rosenbrock(x):
    x = np.asarray(x, dtype=np.float64)
    return float(np.sum(100.0 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


def direct(f, x0, sigma, seed, samples=None):
    """Every point pycma's lq-CMA-ES evaluates when it drives the loop itself."""
    points = []

    def recorded(x):
        points.append(np.array(x, dtype=np.float64))
        return f(x)

    opts = cma_options(samples, seed=seed)
    _, es = cma.fmin_lq_surr2(recorded, np.array(x0, dtype=np.float64), sigma, opts)
    return points, es


def bridged(opt, f, n):
    """The first ``n`` points the adapter asks for, told ``-f``; and the ask sizes."""
    points, sizes = [], []
    while len(points) < n:
        X = opt.ask()
        assert X.ndim == 2 and X.shape[1] == opt.dim and X.dtype == np.float64
        points.extend(X)
        sizes.append(len(X))
        opt.tell(X, np.array([-f(x) for x in X]))
    return points, sizes


def test_same_points_as_fmin_lq_surr2_called_directly():
    x0 = np.full(4, 0.3)
    opt = LQCMAES(4, x0, 0.5, seed=7)
    ref, es = direct(rosenbrock, x0, 0.5, opt.cma_seed)
    assert "tolfun" in es.stop() or "tolx" in es.stop()  # pycma ran to convergence
    assert len(ref) > 200
    points, sizes = bridged(opt, rosenbrock, len(ref))
    assert len(points) == len(ref)
    for a, b in zip(points, ref, strict=True):
        assert np.array_equal(a, b)
    assert min(sizes) == 1 and max(sizes) > 1  # one to a few points per ask
    assert opt.stop() is not None and opt.stop().startswith("converged: pycma")
    assert np.array_equal(opt.mean, es.mean)
    assert opt.generations == es.countiter
    assert opt.evaluations == es.countevals == len(ref)
    assert opt.best_return == -min(rosenbrock(x) for x in ref)


def test_same_points_with_another_population():
    x0 = np.zeros(3)
    opt = LQCMAES(3, x0, 0.8, seed=11, samples=9)
    ref, _ = direct(rosenbrock, x0, 0.8, opt.cma_seed, samples=9)
    points, _ = bridged(opt, rosenbrock, len(ref))
    for a, b in zip(points, ref, strict=True):
        assert np.array_equal(a, b)
    assert opt.popsize == 9


def test_same_seed_same_run_and_no_global_random_state():
    state = np.random.get_state()

    def run(seed):
        opt = LQCMAES(5, np.ones(5), 0.5, seed=seed)
        points, _ = bridged(opt, rosenbrock, 60)
        return np.array(points), opt.mean, opt.cov

    a, b, c = run(3), run(3), run(4)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    assert not np.array_equal(a[0][0], c[0][0])
    after = np.random.get_state()
    assert all(np.array_equal(u, v) for u, v in zip(state[1:], after[1:], strict=True))
    assert np.array_equal(state[1], after[1])


def test_ask_again_untold_gives_the_same_points():
    opt = LQCMAES(3, seed=0)
    X = opt.ask()
    assert np.array_equal(opt.ask(), X)


def test_tell_before_ask_is_refused():
    opt = LQCMAES(3, seed=0)
    with pytest.raises(ValueError, match=r"tell: expected the points of an ask\(\) first"):
        opt.tell(np.zeros((1, 3)), np.zeros(1))
    X = opt.ask()
    opt.tell(X, -np.array([rosenbrock(x) for x in X]))
    with pytest.raises(ValueError, match=r"tell\(\) before ask\(\)"):  # told twice
        opt.tell(X, np.zeros(len(X)))


def test_other_points_are_refused():
    opt = LQCMAES(3, seed=0)
    X = opt.ask()
    with pytest.raises(ValueError, match=r"X: expected the \d+ point\(s\) of the last ask"):
        opt.tell(X + 1.0, np.zeros(len(X)))
    with pytest.raises(ValueError, match=r"returns: expected shape"):
        opt.tell(X, np.zeros(len(X) + 1))
    with pytest.raises(ValueError, match=r"returns: expected finite values"):
        opt.tell(X, np.full(len(X), np.nan))
    opt.tell(X, np.zeros(len(X)))  # the refused tells changed nothing


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dim": 0}, r"dim: expected an integer >= 1"),
        ({"dim": 3, "mean": np.zeros(4)}, r"mean: expected shape \(3,\), got \(4,\)"),
        ({"dim": 3, "sigma": 0.0}, r"sigma: expected a positive finite number"),
        ({"dim": 3, "samples": 1}, r"samples: expected an integer >= 2"),
        ({"dim": 3, "samples": 4.5}, r"samples: expected an integer"),
    ],
)
def test_bad_input_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LQCMAES(**kwargs)


def test_mean_and_cov():
    x0 = np.array([0.5, -1.0, 2.0])
    opt = LQCMAES(3, x0, 0.3, seed=0)
    assert np.array_equal(opt.mean, x0)
    # pycma's C starts near I (diagonal within 1e-4), sigma_vec at 1
    assert np.allclose(opt.cov, np.diag(np.full(3, 0.3**2)), rtol=1e-3, atol=0)
    assert np.allclose(np.sqrt(np.diag(opt.cov)), opt._es.result.stds, rtol=1e-12)
    bridged(opt, rosenbrock, 80)
    m, C = opt.mean, opt.cov
    assert m.shape == (3,) and C.shape == (3, 3)
    assert np.all(np.isfinite(C)) and np.allclose(C, C.T)
    assert np.linalg.eigvalsh(C).min() > 0
    m[:] = 99.0
    C[:] = 0.0
    assert not np.array_equal(opt.mean, m) and not np.array_equal(opt.cov, C)  # copies


def test_stop_reports_pycma_convergence_and_asks_go_on():
    def sphere(x):
        return float(np.sum(np.asarray(x) ** 2))

    opt = LQCMAES(2, np.ones(2), 0.5, seed=1)
    assert opt.stop() is None
    for _ in range(2000):
        X = opt.ask()
        opt.tell(X, -np.array([sphere(x) for x in X]))
        if opt.stop():
            break
    reason = opt.stop()
    assert reason is not None and reason.startswith("converged: pycma")
    assert any(k in reason for k in ("tolfun", "tolx", "tolstagnation", "tolfunhist"))
    assert sphere(opt.mean) < 1e-12
    X = opt.ask()  # pycma can be asked on; the restart wrapper decides
    opt.tell(X, -np.array([sphere(x) for x in X]))


def _blas_threads():
    return {i["filepath"]: i["num_threads"] for i in threadpool_info()}


def test_single_threaded_blas_inside_ask_and_tell_only():
    opt = LQCMAES(6, seed=0)
    seen = []
    model = opt._surrogate.model
    add = model.add_data_row

    def spy(x, f, *args, **kwargs):
        seen.append(_blas_threads())
        return add(x, f, *args, **kwargs)

    model.add_data_row = spy  # called by pycma inside tell
    before = _blas_threads()
    bridged(opt, rosenbrock, 10)
    assert seen and all(set(s.values()) == {1} for s in seen if s)
    assert _blas_threads() == before


def test_registered_with_its_options():
    from more import make_optimizer

    opt = make_optimizer("lq-cmaes", dim=3, mean=np.zeros(3), sigma=0.5, seed=2,
                         samples=8)
    assert isinstance(opt.search, LQCMAES) and opt.popsize == 8  # in the IPOP wrapper
    ref = LQCMAES(3, np.zeros(3), 0.5, seed=2, samples=8)
    assert np.array_equal(opt.ask(), ref.ask())


def test_restarts_as_for_cmaes_start_again_with_a_grown_population():
    from more import make_optimizer
    from suite.objectives.testfunctions import make_test_function

    f = make_test_function("sphere-3")
    opt = make_optimizer("lq-cmaes", dim=3, mean=np.ones(3), sigma=0.5, seed=4)
    first = opt.popsize
    evaluations = 0
    while opt.restarts == 0 and evaluations < 5000:
        X = opt.ask()
        opt.tell(X, f(X))
        evaluations += len(X)
    assert opt.restarts == 1 and opt.popsize == 2 * first  # IPOP's default growth 2
    assert np.array_equal(opt.mean, np.ones(3))  # from the initial distribution again
    none = make_optimizer("lq-cmaes", dim=3, mean=np.ones(3), sigma=0.5, seed=4,
                          max_restarts=0)
    while not none.stop():
        X = none.ask()
        none.tell(X, f(X))
    assert none.restarts == 0 and none.stop().startswith("converged: pycma")
    with pytest.raises(ValueError, match=r"option 'samples' of lq-cmaes: expected an"):
        make_optimizer("lq-cmaes", dim=3, samples="8")
    with pytest.raises(ValueError, match=r"unknown option for lq-cmaes 'popsize'"):
        make_optimizer("lq-cmaes", dim=3, popsize=8)
