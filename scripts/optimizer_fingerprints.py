"""A fingerprint of every registered optimiser's runs, restarts included.

``python scripts/optimizer_fingerprints.py > FILE`` from a checkout (with ``PYTHONPATH=.``):
each optimiser on a 2-d sphere and 3-d Rosenbrock for 3000 evaluations with no target
stop, so that the MORE variants, CMA-ES and BOBYQA restart several times; one line per
run with the evaluations, the restarts, ``stop()`` and a hash of every asked point and of
the final distribution.  Two checkouts that print the same file run the same numbers
(issue 21: the restart wrapper checked against the restarts written into each optimiser).
The suite's sweeps stop at the final target and rarely reach a restart; this does.
"""

import hashlib

import numpy as np

from more import OPTIMIZERS, make_optimizer


def rosenbrock(X: np.ndarray) -> np.ndarray:
    return -np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)


FUNCTIONS = {
    "sphere-2": (2, lambda X: -np.sum((X - 0.3) ** 2, axis=1)),
    "rosen-3": (3, rosenbrock),
}


def main() -> None:
    for fname, (d, f) in FUNCTIONS.items():
        for name in OPTIMIZERS:
            for seed in (0, 1):
                opt = make_optimizer(name, dim=d, seed=seed, budget=3000)
                h, n = hashlib.sha256(), 0
                while n < 3000 and not opt.stop():
                    X = opt.ask()
                    h.update(X.tobytes())
                    n += len(X)
                    opt.tell(X, f(X))
                h.update(opt.mean.tobytes())
                h.update(opt.cov.tobytes())
                restarts = getattr(opt, "restarts", "-")
                print(fname, name, seed, n, restarts, opt.stop(), h.hexdigest()[:16])
                if hasattr(opt, "close"):
                    opt.close()


if __name__ == "__main__":
    main()
