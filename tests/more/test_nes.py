"""xNES and SNES (more.baselines.nes): utilities and one update by hand."""

import math

import numpy as np
import pytest

from more.baselines.nes import SNES, XNES, nes_utilities

# n = 4: max(0, ln 3 - ln k), k = 1..4, normalised, minus 1/4
RAW = np.array([math.log(3), math.log(1.5), 0.0, 0.0])
U = RAW / RAW.sum() - 0.25
S = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
RETURNS = np.array([4.0, 3.0, 2.0, 1.0])  # ranks 1..4 in order


def test_utilities_derived_by_hand():
    np.testing.assert_allclose(nes_utilities(RETURNS), U)
    np.testing.assert_allclose(nes_utilities(np.array([1.0, 4.0, 2.0, 3.0])),
                               U[[3, 0, 2, 1]])
    assert nes_utilities(np.arange(9.0)).sum() == pytest.approx(0.0)


def test_learning_rates_of_the_papers():
    assert XNES.default_eta_sigma(10) == pytest.approx(3 * (3 + math.log(10)) / (50 * 10**0.5))
    assert SNES.default_eta_sigma(10) == pytest.approx((3 + math.log(10)) / (5 * 10**0.5))
    assert XNES(10).samples == SNES(10).samples == 10  # 4 + floor(3 ln 10)


def test_xnes_update_derived_by_hand():
    """B = I and the samples on the axes: G_M = diag(u1 + u3, u2 + u4), trace 0, so sigma
    stays and B = expm(eta/2 G_B) is the elementwise exp of a diagonal."""
    opt = XNES(2, np.zeros(2), 0.5, seed=0, samples=4)
    opt.ask()
    opt.tell(0.5 * S, RETURNS)
    eta = XNES.default_eta_sigma(2)
    np.testing.assert_allclose(opt.mean, 0.5 * np.array([U[0] - U[2], U[1] - U[3]]))
    assert opt.sigma == pytest.approx(0.5)
    g = np.array([U[0] + U[2], U[1] + U[3]])
    np.testing.assert_allclose(opt.B, np.diag(np.exp(0.5 * eta * g)), atol=1e-12)
    assert np.linalg.det(opt.B) == pytest.approx(1.0)
    np.testing.assert_allclose(opt.cov, 0.25 * np.diag(np.exp(eta * g)), atol=1e-12)


def test_snes_update_derived_by_hand():
    opt = SNES(2, np.zeros(2), 0.5, seed=0, samples=4)
    opt.ask()
    opt.tell(0.5 * S, RETURNS)
    eta = SNES.default_eta_sigma(2)
    np.testing.assert_allclose(opt.mean, 0.5 * np.array([U[0] - U[2], U[1] - U[3]]))
    # sum_k u_k (s_k^2 - 1): coordinate 0 gets -(u2 + u4), coordinate 1 -(u1 + u3)
    np.testing.assert_allclose(opt.sigmas, 0.5 * np.exp(0.5 * eta * np.array(
        [-(U[1] + U[3]), -(U[0] + U[2])])))


@pytest.mark.parametrize("cls", [XNES, SNES])
def test_restart_keeps_given_rates_and_grows_the_batch(cls):
    opt = cls(5, seed=0, eta_sigma=0.3)
    nxt = opt.restarted(2.0)
    assert nxt.samples == 2 * opt.samples and nxt.eta_sigma == 0.3 and nxt.rng is opt.rng


@pytest.mark.parametrize("cls", [XNES, SNES])
@pytest.mark.parametrize(("options", "message"), [
    ({"eta_sigma": -1.0}, "eta_sigma: expected a positive"),
    ({"samples": 1}, "samples: expected an integer >= 2"),
])
def test_bad_options_are_refused(cls, options, message):
    with pytest.raises(ValueError, match=message):
        cls(3, **options)
