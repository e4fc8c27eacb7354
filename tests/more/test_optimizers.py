"""Registry, reproducibility, convergence and input validation of every optimiser."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from kernels import numeric_platform

from more import OPTIMIZERS, make_optimizer
from more.core import MORE
from more.preprocessing import Preprocessing
from more.registry import (
    describe,
    is_available,
    keyword_options,
    recursive_epsilon,
    recursive_gamma,
    recursive_prior_curvature,
    recursive_samples,
)
from more.restarts import Restarts
from more.rewards import DEFAULT_CLIP
from more.updates.schedules import PathSchedule, default_gamma
from suite.objectives.testfunctions import make_test_function
from suite.runner.loop import iterate

# every built-in whose optional extra is installed (ngopt needs nevergrad)
AVAILABLE = sorted(n for n in OPTIMIZERS if is_available(n))
DETERMINISTIC = {"bobyqa"}  # the same run for every seed on a noise-free objective


def sphere(X):
    return np.sum(X**2, axis=1)


def minimise(name, function, dim, mean, sigma, budget, seed=0, **options):
    """Run through the suite's driver loop until f(mean) < 1e-8 or the budget; return
    f(mean) and the evaluations used."""
    obj = make_test_function(f"{function}-{dim}")
    opt = make_optimizer(name, dim=dim, mean=mean, sigma=sigma, seed=seed, **options)
    loop = iterate(opt, obj, budget)
    for _ in loop:
        if obj.f(np.asarray(opt.mean)[None])[0] < 1e-8:
            break
    return float(obj.f(np.asarray(opt.mean)[None])[0]), loop.episodes


def test_registry_names():
    assert set(OPTIMIZERS) == {
        "more-rls", "more-rls-opt", "more-ls", "more-blr-published", "more-kf",
        "cmaes", "lq-cmaes", "random", "bobyqa", "ngopt",
        "more-ls-block", "more-ls-auto",
        "more-rls-auto", "cas-more", "more-ls-lowrank", "more-rls-lowrank", "more-ls-lowrank-opt",
        "reps", "power", "pibb", "xnes", "snes", "turbo",
    }  # fmt: skip


@pytest.mark.parametrize("name", ["more-rls", "cmaes"])
def test_solves_sphere(name):
    value, _ = minimise(name, "sphere", 5, np.ones(5), 1.0, 5000)
    assert value < 1e-8


@pytest.mark.parametrize("name", ["more-rls", "cmaes"])
def test_solves_rosenbrock_8(name):
    """f of the search distribution's mean reaches 1e-8 on 8-d Rosenbrock."""
    value, _ = minimise(name, "rosenbrock", 8, np.zeros(8), 1.0, 15000)
    assert value < 1e-8


def test_more_rls_best_sample_solves_rosenbrock_8():
    """The evaluated samples (not only the mean) reach f < 1e-8: at the optimum the path
    schedule shrinks the distribution faster than the thesis's pace."""
    opt = make_optimizer("more-rls", dim=8, mean=np.zeros(8), sigma=1.0, seed=0)
    loop = iterate(opt, make_test_function("rosenbrock-8"), 15000)
    for _ in loop:
        if loop.solved_at is not None:
            break
    assert loop.best_error < 1e-8


@pytest.mark.parametrize("name", ["more-ls", "more-blr-published"])
def test_other_surrogates_make_progress_on_sphere(name):
    value, _ = minimise(name, "sphere", 3, np.ones(3), 1.0, 3000)
    assert value < 1e-3


@pytest.mark.parametrize("name", AVAILABLE)
def test_same_seed_same_run(name):
    def run(seed):
        opt = make_optimizer(name, dim=4, mean=np.ones(4), sigma=0.5, seed=seed)
        out = []
        for _ in range(12):
            X = opt.ask()
            opt.tell(X, -sphere(X))
            out.append(X)
        return np.concatenate(out), opt.mean, opt.cov

    a, b, c = run(3), run(3), run(4)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    if name not in DETERMINISTIC:
        assert not np.array_equal(a[0], c[0])


@pytest.mark.parametrize("name", AVAILABLE)
def test_contract_shapes_and_copies(name):
    opt = make_optimizer(name, dim=3, mean=np.zeros(3), sigma=1.0, seed=0)
    X = opt.ask()
    assert X.ndim == 2 and X.shape[1] == 3 and X.dtype == np.float64
    opt.tell(X, -sphere(X))
    m = opt.mean
    m[:] = 99.0
    assert not np.array_equal(opt.mean, m)
    assert opt.cov.shape == (3, 3)
    assert opt.stop() is None or isinstance(opt.stop(), str)


def test_more_reports_warm_up_until_pool_is_large_enough():
    opt = make_optimizer("more-ls", dim=3, seed=0, samples=4, pool_size=12)
    X = opt.ask()
    opt.tell(X, -sphere(X))
    info = opt.last_update_info
    assert not info["updated"] and "needs 10" in info["reason"]


# --- bad input ------------------------------------------------------------------------


def test_unknown_optimiser_suggests_close_names():
    with pytest.raises(ValueError, match=r"unknown optimiser 'more-rsl'; did you mean 'more-rls'"):
        make_optimizer("more-rsl", dim=3)


def test_unknown_option_suggests_close_names():
    with pytest.raises(ValueError, match=r"unknown option for more-rls 'epsilom'.*'epsilon'"):
        make_optimizer("more-rls", dim=3, epsilom=0.1)
    with pytest.raises(ValueError, match=r"unknown option for cmaes 'ridge'"):
        make_optimizer("cmaes", dim=3, ridge=0.1)


@pytest.mark.parametrize("name", AVAILABLE)
@pytest.mark.parametrize("sigma", [-1.0, 0.0, float("nan"), float("inf")])
def test_non_positive_sigma(name, sigma):
    with pytest.raises(ValueError, match=r"sigma: expected a positive finite number, got"):
        make_optimizer(name, dim=3, sigma=sigma)


@pytest.mark.parametrize("name", AVAILABLE)
def test_dimension_mismatch(name):
    with pytest.raises(ValueError, match=r"mean: expected shape \(3,\), got \(4,\)"):
        make_optimizer(name, dim=3, mean=np.zeros(4))
    opt = make_optimizer(name, dim=3, seed=0)
    X = opt.ask()
    with pytest.raises(ValueError, match=r"X: expected shape \(.*, 3\), got \(.*, 2\)"):
        opt.tell(X[:, :2], np.zeros(len(X)))
    n = len(X)
    with pytest.raises(ValueError, match=rf"returns: expected shape \({n},\), got \({n - 1},\)"):
        opt.tell(X, np.zeros(n - 1))


@pytest.mark.parametrize("name", AVAILABLE)
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_returns(name, bad):
    opt = make_optimizer(name, dim=3, seed=0)
    X = opt.ask()
    y = np.zeros(len(X))
    y[-1] = bad
    with pytest.raises(
        ValueError, match=rf"returns: expected finite values, got .* at index \({len(X) - 1},\)"
    ):
        opt.tell(X, y)


def test_sample_count_below_surrogate_needs():
    # the LS surrogate needs D = 1 + 15 + 120 = 136 samples in the pool at d = 15
    with pytest.raises(ValueError, match=r"pool_size: the ls surrogate needs at least 136 samples"):
        make_optimizer("more-ls", dim=15, samples=10, pool_size=50)
    with pytest.raises(ValueError, match=r"samples: expected an integer >= 2, got 1"):
        make_optimizer("more-rls", dim=5, samples=1)
    with pytest.raises(ValueError, match=r"samples: expected an integer >= 2, got 1"):
        make_optimizer("cmaes", dim=5, samples=1)


def test_bad_option_values():
    with pytest.raises(ValueError, match=r"epsilon: expected a positive finite number, got -0.1"):
        make_optimizer("more-rls", dim=3, epsilon=-0.1)
    with pytest.raises(ValueError, match=r"gamma: expected a number in \[0, 1\], got 1.5"):
        make_optimizer("more-ls", dim=3, gamma=1.5)
    with pytest.raises(ValueError, match=r"dim: expected an integer >= 1, got 0"):
        make_optimizer("cmaes", dim=0)


def test_more_defaults_reward_transforms():
    """"auto" for the recursive and Bayesian surrogates, "select" for the pool-fitted least
    squares (issue 31); the robust clip is shared."""
    for name, transform in (("more-rls", "auto"), ("more-blr-published", "auto"),
                            ("more-ls", "select")):
        opt = make_optimizer(name, dim=3, seed=0)
        assert opt.surrogate.preprocessing.reward_transform == transform
        assert opt.surrogate.preprocessing.reward_clip == DEFAULT_CLIP == 5.0
    opt = make_optimizer("more-rls", dim=3, seed=0, reward_transform="standardize")
    assert opt.surrogate.preprocessing.reward_transform == "standardize"


def test_the_recursive_batch_is_half_the_dimension_up_to_cma_es_batch():
    """``more.registry.recursive_samples``: ``max(4, ceil(d / 2))`` wherever that is at most
    CMA-ES's ``4 + floor(3 ln d)`` (every d <= 26: the dimensions it was tuned at, bit for
    bit), CMA-ES's batch above; values by hand: ``3 ln 27 = 9.89``, ``3 ln 50 = 11.7``,
    ``3 ln 100 = 13.8``. The recursive rows' batch and pool (five batches) follow it; more-kf
    keeps ``max(4, ceil(d / 2))``."""
    assert all(recursive_samples(d) == max(4, math.ceil(d / 2)) for d in range(1, 27))
    assert [recursive_samples(d) for d in (8, 25, 26, 27, 50, 100)] == [4, 13, 13, 13, 15, 17]
    for name in ("more-rls", "more-rls-opt", "more-rls-lowrank", "more-rls-auto"):
        for d, n in ((25, 13), (50, 15), (100, 17)):
            opt = make_optimizer(name, dim=d, seed=0).search
            assert (opt.samples, opt.pool_size) == (n, 5 * n), (name, d)
    # more-kf, pool-free, keeps half the dimension (more.registry.table.pool_free_samples)
    for d, n in ((25, 13), (50, 25)):
        opt = make_optimizer("more-kf", dim=d, seed=0).search
        assert (opt.samples, opt.pool_size) == (n, n)


def test_the_recursive_pace_is_twice_the_default_above_d_26_six_times_for_the_full_model():
    """``more.registry.recursive_gamma``: MORE's ``1 - 0.015 / d`` at every d <= 26 (the
    dimensions it was tuned at, bit for bit), ``1 - 0.03 / d`` above: by hand
    ``1 - 0.03 / 50 = 0.9994`` and ``1 - 0.03 / 100 = 0.9997``; ``1 - 0.09 / d`` for the
    full quadratic on a pool at 26 < d <= 50 (``1 - 0.09 / 50 = 0.9982``), the low-rank
    pace above, where more-rls's map is the low-rank one. more-rls and -opt get the full
    model's pace; -lowrank, -auto and more-kf the recursive one; the pool-fitted rows keep
    MORE's pace."""
    assert all(recursive_gamma(d) == default_gamma(d) for d in range(1, 27))
    assert all(recursive_gamma(d, True) == default_gamma(d) for d in range(1, 27))
    assert recursive_gamma(27) == 1.0 - 0.03 / 27
    assert recursive_gamma(27, True) == 1.0 - 0.09 / 27
    assert math.isclose(recursive_gamma(50), 0.9994, rel_tol=0, abs_tol=1e-15)
    assert math.isclose(recursive_gamma(50, True), 0.9982, rel_tol=0, abs_tol=1e-15)
    assert math.isclose(recursive_gamma(100), 0.9997, rel_tol=0, abs_tol=1e-15)
    assert recursive_gamma(51, True) == recursive_gamma(51)
    assert recursive_gamma(100, True) == recursive_gamma(100)
    for d in (25, 50, 100):
        for name in ("more-rls", "more-rls-opt"):
            opt = make_optimizer(name, dim=d, seed=0)
            assert opt.search.update.schedule.gamma == recursive_gamma(d, True), (name, d)
        for name in ("more-rls-lowrank", "more-rls-auto", "more-kf"):
            opt = make_optimizer(name, dim=d, seed=0)
            assert opt.search.update.schedule.gamma == recursive_gamma(d), (name, d)
        for name in ("more-ls", "more-ls-lowrank-opt", "more-ls-auto"):
            opt = make_optimizer(name, dim=d, seed=0)
            assert opt.search.update.schedule.gamma == default_gamma(d), (name, d)
    assert make_optimizer("more-rls", dim=50, seed=0).search.update.schedule.gamma == 0.9982


def test_the_recursive_kl_bound_is_four_times_larger_above_d_26():
    """``more.registry.recursive_epsilon``: 0.3 at d <= 26, where it was tuned, 1.2 above,
    for the five recursive rows, whatever their prior; the pool-fitted rows keep MORE's
    0.5."""
    assert [recursive_epsilon(d) for d in (1, 8, 25, 26, 27, 50, 51, 100)] == [
        0.3, 0.3, 0.3, 0.3, 1.2, 1.2, 1.2, 1.2]
    for d in (8, 25, 50, 100):
        for name in ("more-rls", "more-rls-opt", "more-rls-lowrank", "more-rls-auto",
                     "more-kf"):
            opt = make_optimizer(name, dim=d, seed=0).search
            assert opt.epsilon == recursive_epsilon(d), (name, d)
        assert make_optimizer("more-ls", dim=d, seed=0).search.epsilon == 0.5


def test_the_recursive_models_start_flat_up_to_d_50():
    """``more.registry.recursive_prior_curvature``: the flat prior (``R0 = 0``) at d <= 50,
    the thesis's prior ``R0 = -I`` above; the recursive rows' surrogates get it
    (more-rls-auto keeps the thesis's at every d), and the first fit starts from it."""
    assert [recursive_prior_curvature(d) for d in (1, 8, 25, 26, 27, 50, 51, 100)] == [
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    for d in (8, 25, 50, 100):
        for name in ("more-rls", "more-rls-opt", "more-rls-lowrank", "more-kf"):
            sur = make_optimizer(name, dim=d, seed=0).search.surrogate
            assert sur.prior_curvature == recursive_prior_curvature(d), (name, d)
        auto = make_optimizer("more-rls-auto", dim=d, seed=0).search.surrogate
        assert auto.prior_curvature == 1.0
    # the first fit at d = 8 and 50 starts from the flat prior: R0 = 0 before any sample
    for d in (8, 50):
        sur = make_optimizer("more-rls", dim=d, seed=0).search.surrogate
        fmap = sur.maps.at(d)
        sur.state.start(fmap, sur.prior_var, sur.prior_curvature)
        assert not np.any(fmap.to_quadratic(sur.state.m).R)


def test_every_more_variant_shares_one_entropy_schedule():
    """The surrogate is the only difference of schedule between the MORE rows (issue 10)."""
    for d in (3, 8, 25):
        for name in ("more-rls", "more-ls", "more-blr-published", "more-kf"):
            opt = make_optimizer(name, dim=d, seed=0)
            assert isinstance(opt.update.schedule, PathSchedule)
            assert opt.update.schedule.damp == 4.0
            assert opt.update.schedule.gamma == default_gamma(d) == 1.0 - 0.015 / d
            assert opt.restart_growth == 1.5
            assert opt.tol_fun == 1e-12 and opt.max_restarts is None
            assert opt.evaluate_mean is True


@pytest.mark.parametrize("key", ["sigma", "seed", "mean", "dim"])
def test_own_arguments_given_as_options_are_refused(key):
    with pytest.raises(
        ValueError, match=rf"option '{key}' of cmaes: expected an option of the optimiser"
    ):
        make_optimizer("cmaes", dim=3, options={key: 1})


@pytest.mark.parametrize(
    ("name", "options", "message"),
    [
        ("more-rls", {"normalize": 3}, r"'normalize' of more-rls: expected a bool .*got 3 \(int\)"),
        ("more-ls", {"ridge": "small"}, r"'ridge' of more-ls: expected a number, got 'small'"),
        ("more-blr-published", {"n_projections": 1.5},
         r"'n_projections' of more-blr-published: expected an integer"),
        ("more-rls", {"reward_transform": 1}, r"'reward_transform' of more-rls: expected a string"),
        ("cmaes", {"samples": True}, r"'samples' of cmaes: expected an integer or"),
        ("more-rls", {"epsilon": None}, r"'epsilon' of more-rls: expected a number, got None"),
    ],
)
def test_options_of_the_wrong_type_are_refused(name, options, message):
    with pytest.raises(ValueError, match=message):
        make_optimizer(name, dim=3, options=options)


def test_options_of_the_right_type_pass():
    opt = make_optimizer("more-rls", dim=3, options={"epsilon": 1, "normalize": False}, samples=4.0)
    assert opt.ask().shape == (4, 3)


# --- one place per option (issue 21) ---------------------------------------------------

_SKYLAKEX = {
    'more-rls': (400, 269.72158776321186, 1.6936945756226733, 0.00019351650268095081),
    'more-ls': (400, 720.5997285423514, 3.704820470492592, 0.010812004872259957),
    'more-blr-published': (400, 44.67100691611215, 0.2971383679168999, 0.0003571165162076762),
    'more-kf': (400, 486.5472737742684, 2.8831563436505254, 0.0006026718358608314),
    'cmaes': (400, 514.5100332267627, 2.295912190609598, 0.006248805592457577),
    'random': (400, 32.03650895592337, 0.0, 1.0),
    'bobyqa': (400, 1282.5182986456052, 3.9999999999999982, 0.0),
    'ngopt': (400, 609.816496452938, 2.442409788063731, 0.007790227749967693),
}  # fmt: skip
_HASWELL = {
    'more-rls': (400, 269.7215878232065, 1.6936945764331761, 0.00019351650389986283),
    'more-ls': (400, 720.5996232673147, 3.704819992959561, 0.01081201674610486),
    'more-blr-published': (400, 44.671006910078795, 0.2971383679258986, 0.00035711651609786924),
    'more-kf': (400, 486.5472696247852, 2.883156315480278, 0.0006026718124992924),
    'cmaes': (400, 514.5100332267618, 2.2959121906095943, 0.006248805592457536),
    'random': (400, 32.03650895592337, 0.0, 1.0),
    'bobyqa': (400, 1282.5182986456052, 3.9999999999999982, 0.0),
    'ngopt': (400, 565.7246528255565, 2.353866405852386, 0.014926582435178491),
}  # fmt: skip
ROSENBROCK_4_BY_KERNELS = {"SkylakeX": _SKYLAKEX, "Haswell": _HASWELL}
PLATFORM = numeric_platform()  # read once: machine() asks threadpoolctl
ROSENBROCK_4_RUNS = ROSENBROCK_4_BY_KERNELS.get(PLATFORM, {})
"""400 evaluations on Rosenbrock-4 from 0 (sigma 0.5, seed 3), recorded with the registry
of before issue 21 (commit 7e84ec1) on OpenBLAS's SkylakeX kernels, and at ada2520 on its
Haswell kernels (AMD EPYC; the same code's numbers there, checked by the pinned iterations
of tests/more/test_pinned_iterations.py): (evaluations, sum of every asked coordinate, sum
of the final mean, trace of the final covariance). Other kernels have no record: the test
is skipped there.  The MORE variants ran with the reward
transform of then, ``"robust"`` (the default became ``"log"`` with issue 22), and the
recursive ones with the thesis's prior of then, ``prior_curvature = 1`` (issue 37 made the
prior flat at d <= 50)."""


@pytest.mark.parametrize("name", sorted(set(AVAILABLE) & set(_SKYLAKEX)))
def test_registered_optimisers_repeat_the_runs_of_before_the_refactor(name):
    if name not in ROSENBROCK_4_RUNS:
        pytest.skip(f"no record on this machine's numeric platform ({PLATFORM})")
    def rosen(X):
        return -np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)

    then = {"reward_transform": "robust"} if name.startswith("more-") else {}
    if name in ("more-rls", "more-kf"):  # the thesis's prior of then (flat at d <= 50 now)
        then["prior_curvature"] = 1.0
    opt = make_optimizer(name, dim=4, mean=np.zeros(4), sigma=0.5, seed=3, budget=400, **then)
    total, n = 0.0, 0
    while n < 400:
        X = opt.ask()
        total += float(np.sum(X))
        n += len(X)
        opt.tell(X, rosen(X))
    got = (n, total, float(np.sum(opt.mean)), float(np.trace(opt.cov)))
    assert got == pytest.approx(ROSENBROCK_4_RUNS[name], rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("name", [n for n in OPTIMIZERS if n.startswith("more-")])
def test_more_variant_options_are_the_signatures_of_its_parts(name):
    """Options come from MORE, PathSchedule, Preprocessing, the surrogate (its estimator and
    its map rule) and Restarts."""
    opt = make_optimizer(name, dim=3, seed=0)
    assert isinstance(opt, Restarts) and isinstance(opt.search, MORE)
    rule = getattr(opt.surrogate, "maps", None)
    parts = [keyword_options(MORE, ("surrogate", "update")), keyword_options(PathSchedule),
             keyword_options(Preprocessing),
             keyword_options(type(opt.surrogate), ("preprocessing", "maps", "seed")),
             {} if rule is None else keyword_options(type(rule)),
             keyword_options(Restarts, ("search",))]
    assert set(OPTIMIZERS[name].options) == set().union(*parts)
    # one default per option: what the signature says, unless the variant departs from it
    defaults = describe(name, 3)
    pool_fitted = name in ("more-ls", "more-ls-block", "more-ls-lowrank", "more-ls-auto",
                           "more-ls-lowrank-opt")
    assert defaults["path_damp"] == 4.0
    assert defaults["reward_transform"] == ("select" if pool_fitted else "auto")
    assert defaults["evaluate_mean"] is True


def test_removed_options_are_refused():
    for key, value in [("mirrored", True), ("entropy_loss", 0.1), ("validity_gain", 0.1),
                       ("validity_target", 0.5), ("age_weight", 1.0), ("use_pool", False),
                       ("carry_state", False), ("locality", 0.3), ("step_ref", 0.1),
                       ("max_boost", 3.0), ("warm_start", 10), ("entropy_schedule", "path"),
                       ("max_failures", 3)]:
        with pytest.raises(ValueError, match=rf"unknown option for more-rls {key!r}"):
            make_optimizer("more-rls", dim=3, **{key: value})
    with pytest.raises(ValueError, match=r"reward_transform: expected one of standardize, robu"):
        make_optimizer("more-ls", dim=3, reward_transform="log")


# --- issue 23: bad calls and inputs -----------------------------------------------------


@pytest.mark.parametrize("name", AVAILABLE)
def test_tell_before_ask_is_refused(name):
    opt = make_optimizer(name, dim=3, seed=0)
    X = np.asarray(opt.mean)[None]
    with pytest.raises(ValueError, match=r"tell: .*before (any )?ask\(\)"):
        opt.tell(X, np.zeros(1))
    X = opt.ask()  # and the optimiser still works afterwards
    opt.tell(X, -sphere(X))


@pytest.mark.parametrize("sigma", ["1", True, [1.0]])
def test_sigma_that_is_not_a_number_is_refused(sigma):
    with pytest.raises(ValueError, match=r"sigma: expected a positive finite number, got"):
        make_optimizer("more-rls", dim=3, sigma=sigma)


@pytest.mark.parametrize("name", ["more-rls", "cmaes", "random", "bobyqa", "hillclimb"])
@pytest.mark.parametrize("seed", [-1, "a", 1.5, True, 2**32])
def test_bad_seed_names_the_seed(name, seed):
    if name == "hillclimb":
        name = "more.baselines.random_search:RandomSearch"  # a plug-in: checked too
    with pytest.raises(ValueError, match=r"seed: expected None or an integer in "
                                         r"\[0, 4294967295\], got"):
        make_optimizer(name, dim=3, seed=seed)


BOBYQA_AT_EXIT = [
    "import more; o = more.make_optimizer('bobyqa', dim=5, seed=0)",
    "import more; o = more.make_optimizer('bobyqa', dim=5, seed=0); o.ask(); o.close()",
    "import more, numpy as np; o = more.make_optimizer('bobyqa', dim=3, seed=0)\n"
    "for _ in range(20):\n    X = o.ask(); o.tell(X, -np.sum(X**2, axis=1))",
]


@pytest.mark.slow
@pytest.mark.parametrize("code", BOBYQA_AT_EXIT)
def test_bobyqa_exits_cleanly(code):
    """nlopt's worker thread is ended and joined at exit (issue 23: abort, exit 134)."""
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": str(root)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, cwd=root, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "FATAL" not in done.stderr
