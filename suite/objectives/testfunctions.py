"""Optimisation test functions as objectives (returns ``-f(x)``, higher is better).

Names are ``<function>-<dim>`` with an optional ``-noisy`` suffix: ``rosenbrock-15``,
``sphere-10``, ``ellipsoid-8``, ``rastrigin-5``, ``rosenbrock-15-noisy``.  Every function
has its global minimum ``f_min = 0``; :meth:`TestFunction.f` gives the noise-free values so
benchmarks can measure ``f < 1e-8`` on noisy variants too.

==============  ===========================================================  ========  =====
function        f(x)                                                         mean      sigma
==============  ===========================================================  ========  =====
rosenbrock      sum_{i<d} 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2 (thesis 5.2.1)  0         1
sphere          sum x_i^2                                                    1         1
ellipsoid       sum 10^(6 (i-1)/(d-1)) x_i^2                                 1         1
rastrigin       10 d + sum x_i^2 - 10 cos(2 pi x_i)                          3         2
==============  ===========================================================  ========  =====

Instances (as COCO's): instance 1 is the function as written; instance ``k >= 2`` moves
the optimum by a shift ``s`` drawn uniformly from ``[-1, 1]^d`` with
``numpy.random.default_rng(k)``, ``f_k(x) = f(x - s)``, from the same initial mean, so
that a deterministic optimiser meets a different problem on every instance (COCO draws
its optima from ``[-4, 4]^d``; the narrower box keeps the start's distance to the optimum
of the order of the function's own scale).

Noisy variants add i.i.d. Gaussian noise of standard deviation ``noise_std`` (default
``NOISE_STD = 0.1``) to every return, drawn from a ``numpy.random.Generator`` made from the
``seed`` given at construction: the same seed gives the same noise sequence.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import numpy as np

from suite.errors import ReachError, as_finite_array, seed_value, unknown_name
from suite.objectives.evaluation import Evaluation
from suite.objectives.targets import TargetLadder
from suite.tasks.instances import check_instance

NOISE_STD = 0.1
MAX_DIM = 10_000  # a MORE surrogate at d = 100 already needs 0.5 GB (docs/results/bench-scaling.md)
TARGET_F = 1e-8
"""A test function counts as solved by an evaluated point with noise-free ``f < TARGET_F``."""
LADDER = TargetLadder("f - f*", "", tuple(10.0 ** -k for k in range(-1, 9)), TARGET_F)
"""Targets on the noise-free ``f - f*``: 1e1, 1e0, ..., 1e-8 (the last is the headline)."""


def rosenbrock(X: np.ndarray) -> np.ndarray:
    """Rosenbrock's function, rows -> values."""
    a, b = X[:, :-1], X[:, 1:]
    return np.sum(100.0 * (b - a**2) ** 2 + (1.0 - a) ** 2, axis=1)


def sphere(X: np.ndarray) -> np.ndarray:
    return np.sum(X**2, axis=1)


def ellipsoid(X: np.ndarray) -> np.ndarray:
    d = X.shape[1]
    w = 10.0 ** (6.0 * np.arange(d) / max(d - 1, 1))
    return X**2 @ w


def rastrigin(X: np.ndarray) -> np.ndarray:
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2.0 * np.pi * X), axis=1)


# name -> (f, initial mean value, initial sigma, smallest dimension)
FUNCTIONS: dict[str, tuple[Callable[[np.ndarray], np.ndarray], float, float, int]] = {
    "rosenbrock": (rosenbrock, 0.0, 1.0, 2),
    "sphere": (sphere, 1.0, 1.0, 1),
    "ellipsoid": (ellipsoid, 1.0, 1.0, 1),
    "rastrigin": (rastrigin, 3.0, 2.0, 1),
}

TEST_FUNCTIONS: tuple[str, ...] = tuple(
    f"{name}-{d}{suffix}" for name in FUNCTIONS for d in (2, 8, 15, 25) for suffix in ("", "-noisy")
)
"""Listed examples; any dimension works (``sphere-3``, ``rosenbrock-40-noisy`` ...)."""

_NAME = re.compile(r"^(?P<fn>[a-z]+)-(?P<dim>\d+)(?P<noisy>-noisy)?$")


class TestFunction:
    """A test function as an objective: ``obj(thetas)`` maps (B, dim) -> (B,) returns ``-f``."""

    __test__ = False  # not a pytest class

    f_min = 0.0

    def __init__(
        self,
        function: str,
        dim: int,
        *,
        noisy: bool = False,
        seed: int | None = None,
        noise_std: float = NOISE_STD,
        instance: int = 1,
    ) -> None:
        if function not in FUNCTIONS:
            raise unknown_name("test function", function, FUNCTIONS)
        fn, mean, sigma, min_dim = FUNCTIONS[function]
        if (isinstance(dim, bool) or not isinstance(dim, (int, np.integer))
                or not min_dim <= dim <= MAX_DIM):
            raise ReachError(f"dim: expected an integer in {min_dim}..{MAX_DIM} for {function}, "
                             f"got {dim!r}")
        self.function = function
        self.dim = int(dim)
        self.noisy = bool(noisy)
        self.noise_std = float(noise_std) if self.noisy else 0.0
        self.name = f"{function}-{self.dim}" + ("-noisy" if self.noisy else "")
        self._fn = fn
        self.initial_mean = np.full(self.dim, mean)
        self.initial_sigma = sigma
        self._rng = np.random.default_rng(seed_value(seed)) if self.noisy else None
        self.instance = check_instance(instance)
        self.shift = (np.zeros(self.dim) if self.instance == 1
                      else np.random.default_rng(self.instance).uniform(-1.0, 1.0, self.dim))

    def __repr__(self) -> str:
        return f"TestFunction({self.name!r})"

    def _check(self, thetas) -> np.ndarray:
        return as_finite_array(thetas, "thetas", (None, self.dim))

    def f(self, thetas) -> np.ndarray:
        """Noise-free function values (B,) (minimum ``f_min = 0``, at the instance's shift)."""
        X = self._check(thetas)
        return self._fn(X - self.shift if self.instance > 1 else X)

    def evaluate(self, thetas) -> Evaluation:
        """Returns ``-f`` (noisy for ``-noisy``), errors ``f - f*`` (noise-free) and solved
        ``f - f* < TARGET_F`` (the ladder's headline) of a batch."""
        values = self.f(thetas)
        errors = values - self.f_min
        return Evaluation(self._returns(values), errors, errors < TARGET_F)

    @property
    def ladder(self) -> TargetLadder:
        """The target ladder on ``f - f*`` (1e1 ... 1e-8; see :mod:`suite.objectives.targets`)."""
        return LADDER

    def __call__(self, thetas) -> np.ndarray:
        """Returns ``-f(thetas)`` (B,), plus Gaussian noise for the noisy variant."""
        return self._returns(self.f(thetas))

    def _returns(self, values: np.ndarray) -> np.ndarray:
        values = -values
        if self._rng is not None:
            values = values + self.noise_std * self._rng.standard_normal(values.shape)
        return values


def describe() -> dict[str, str]:
    """One line per test function, for ``reach tasks --all``."""
    return {
        "rosenbrock": "Rosenbrock's banana valley (thesis 5.2.1), minimum 0 at (1, ..., 1)",
        "sphere": "sum of squares, minimum 0 at the origin",
        "ellipsoid": "axis-scaled sphere, conditioning 1e6",
        "rastrigin": "multimodal: sphere plus a cosine grid, minimum 0 at the origin",
    }


def make_test_function(name: str, seed: int | None = None, instance: int = 1) -> TestFunction:
    """``make_test_function("rosenbrock-15")``; ``seed`` drives the noise of ``-noisy`` ones,
    ``instance`` the optimum's shift (module doc)."""
    m = parse_name(name)
    return TestFunction(m["fn"], int(m["dim"]), noisy=bool(m["noisy"]), seed=seed,
                        instance=instance)


def parse_name(name: str) -> re.Match:
    """The parts (``fn``, ``dim``, ``noisy``) of a test function's name; a ValueError naming
    what is wrong with it otherwise (the dimension's range is checked when it is built)."""
    m = _NAME.match(name) if isinstance(name, str) else None
    if m is None or m["fn"] not in FUNCTIONS:
        fn = m["fn"] if m else str(name)
        known = [f"{k}-<dim>[-noisy]" for k in FUNCTIONS]
        if m is not None:
            raise unknown_name("test function", fn, FUNCTIONS)
        close = [k for k in FUNCTIONS if str(name).startswith(k)]
        hint = f"; did you mean '{close[0]}-<dim>'?" if close else ""
        raise ReachError(
            f"test function: expected a name like 'rosenbrock-15' or 'sphere-10-noisy', "
            f"got {name!r}{hint} (known: {', '.join(known)})"
        )
    return m
