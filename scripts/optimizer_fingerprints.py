"""A fingerprint of every registered optimiser's runs, restarts included.

``python scripts/optimizer_fingerprints.py > FILE`` from a checkout (with ``PYTHONPATH=.``):
each optimiser on the test functions ``sphere-2`` and ``rosenbrock-3`` for 3000
evaluations through the runner's loop (:func:`suite.runner.loop.iterate`) with no target
stop, so that the MORE variants, CMA-ES and BOBYQA restart several times; one line per run
with the evaluations, the restarts, the stop reason and a hash of every evaluated point and
of the final distribution.  Two checkouts that print the same file run the same numbers
(issue 21: the restart wrapper checked against the restarts written into each optimiser).
The suite's sweeps stop at the final target and rarely reach a restart; this does.
"""

from __future__ import annotations

import hashlib

import numpy as np

from more import OPTIMIZERS, make_optimizer
from suite.objectives.testfunctions import make_test_function
from suite.runner.loop import iterate

FUNCTIONS = ("sphere-2", "rosenbrock-3")
BUDGET = 3000


class Hashed:
    """An objective that hashes every batch it evaluates (the points the loop told)."""

    def __init__(self, objective) -> None:
        self.objective, self.ladder, self.hash = objective, objective.ladder, hashlib.sha256()

    def evaluate(self, X: np.ndarray):
        """The wrapped objective's evaluation of ``X``, after hashing ``X``."""
        self.hash.update(np.ascontiguousarray(X, dtype=np.float64).tobytes())
        return self.objective.evaluate(X)


def fingerprint(function: str, name: str, seed: int) -> str:
    """One line: function, optimiser, seed, evaluations, restarts, stop reason, hash."""
    obj = Hashed(make_test_function(function))
    opt = make_optimizer(name, dim=obj.objective.dim, mean=obj.objective.initial_mean,
                         sigma=obj.objective.initial_sigma, seed=seed, budget=BUDGET)
    try:
        loop = iterate(opt, obj, BUDGET)
        for _ in loop:
            pass
        obj.hash.update(np.asarray(opt.mean, dtype=np.float64).tobytes())
        obj.hash.update(np.asarray(opt.cov, dtype=np.float64).tobytes())
        restarts = getattr(opt, "restarts", "-")
        return (f"{function} {name} {seed} {loop.episodes} {restarts} {loop.stop_reason} "
                f"{obj.hash.hexdigest()[:16]}")
    finally:
        if hasattr(opt, "close"):
            opt.close()


def main() -> None:
    """Print the fingerprint of every registered optimiser, seeds 0 and 1."""
    for function in FUNCTIONS:
        for name in OPTIMIZERS:
            for seed in (0, 1):
                print(fingerprint(function, name, seed), flush=True)


if __name__ == "__main__":
    main()
