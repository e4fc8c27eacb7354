"""nevergrad's NGOpt behind the contract: the same points as nevergrad's own ask/tell."""

import sys

import numpy as np
import pytest

from more import make_optimizer

ng = pytest.importorskip(
    "nevergrad", reason="nevergrad is an optional extra (pip install reach-bench[nevergrad])"
)

from more.baselines.ngopt import NGOpt, _import_nevergrad  # noqa: E402


def sphere(X):
    return np.sum((X - 0.5) ** 2, axis=1)


def test_same_points_as_nevergrad_called_directly():
    _import_nevergrad()  # the same numpy compatibility shim for both
    opt = NGOpt(4, np.zeros(4), 0.7, seed=5, budget=300)
    seed = int(np.random.default_rng(5).integers(2**31 - 1))  # how the adapter seeds it
    param = ng.p.Array(init=np.zeros(4)).set_mutation(sigma=0.7)
    param.random_state = np.random.RandomState(seed)
    direct = ng.optimizers.NGOpt(parametrization=param, budget=300, num_workers=1)
    for _ in range(300):
        X = opt.ask()
        c = direct.ask()
        assert np.array_equal(X[0], c.value)
        direct.tell(c, float(sphere(c.value[None])[0]))
        opt.tell(X, -sphere(X))
    assert np.array_equal(opt.mean, direct.recommend().value)
    assert opt.stop().startswith("budget:")


def test_minimises_the_loss_minus_return():
    opt = make_optimizer("ngopt", dim=3, sigma=1.0, seed=0, budget=400)
    while opt.stop() is None:
        X = opt.ask()
        opt.tell(X, -sphere(X))
    assert float(sphere(opt.mean[None])[0]) < 1e-3


def test_budget_comes_from_make_optimizer_unless_an_option_sets_it():
    assert make_optimizer("ngopt", dim=3, budget=77).budget == 77
    assert make_optimizer("ngopt", dim=3, budget=77, options={"budget": 50}).budget == 50
    assert make_optimizer("ngopt", dim=3).budget == 3000  # 1000 dim without one


def test_batch_of_samples_and_tell_of_other_points():
    opt = make_optimizer("ngopt", dim=5, seed=1, budget=200, samples=4)
    X = opt.ask()
    assert X.shape == (4, 5) and np.array_equal(opt.ask(), X)  # untold: the same batch
    opt.tell(X, -sphere(X))
    opt.tell(np.zeros((2, 5)), np.zeros(2))  # not asked: told to nevergrad as such
    assert opt.evaluations == 6 and opt.cov.shape == (5, 5)


def test_missing_nevergrad_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "nevergrad", None)  # import nevergrad -> ImportError
    with pytest.raises(ValueError, match=r"pip install reach-bench\[nevergrad\]") as info:
        make_optimizer("ngopt", dim=3)
    assert "\n" not in str(info.value)


def test_bad_options():
    with pytest.raises(ValueError, match=r"option 'budget' of ngopt: expected an integer"):
        make_optimizer("ngopt", dim=3, options={"budget": "many"})
    with pytest.raises(ValueError, match=r"budget: expected an integer >= 1, got 'many'"):
        make_optimizer("ngopt", dim=3, budget="many")  # make_optimizer's own argument
    with pytest.raises(ValueError, match=r"samples: expected an integer >= 1, got 0"):
        make_optimizer("ngopt", dim=3, samples=0)
