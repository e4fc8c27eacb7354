"""The first iterations of every registered optimiser on Rosenbrock-10, pinned bit for bit.

A refactor of ``more/`` (issue 29) must leave every run unchanged: the same candidates from
``ask()`` and the same ``mean`` and ``cov`` after every ``tell``, to the last bit.  The
reference values are in ``tests/more/data/pinned_iterations.npz``, written by the code as it
was before the refactor (3014dcf), and regenerated once since, at c3bdcf8 (the data's
``commit`` entry), when issue 31 changed MORE's default reward transform and issue 28 added
six names: before that, every name of the 3014dcf data was checked bit for bit with
``reward_transform="log"``, the former default; and again at dabd092 when issue 31's
rank scores replaced the log warp in ``"auto"`` (every name that does not take ``"auto"``,
cas-more and the baselines, was bit for bit before); and again on top of f720f44 when the
pool-fitted variants took the ``"select"`` transform (more-ls, more-ls-block and
more-ls-lowrank moved; the other 18 names, more-ls-auto among them, whose first updates
keep the rank scores, were bit for bit before); and at 67f6f6d and 425722f when issue 37 added
more-rls-opt and more-ls-lowrank-opt (the other names bit for bit before; the Haswell file
does not pin the two yet); and on top of cefb12b when the recursive models took the flat
prior at d <= 50 (more-rls, -opt, -lowrank and more-kf moved, the other 19 names were bit
for bit before; the four were dropped from the Haswell file, which no machine here can
write, so that they are skipped there rather than checked against the old code).  Each name runs on
the pure-numpy Rosenbrock below (``-f``: the optimisers maximise) from ``N(0, 0.5^2 I)``,
seed 0, until its distribution has changed :data:`UPDATES` times (a pool-based surrogate
waits for its pool to hold its features first) or :data:`MAX_ITERATIONS` iterations.

The pins are of one machine's numeric platform (``tests/kernels.py``: BLAS kernels and
numpy's vector extension): the file above holds OpenBLAS's ``SkylakeX`` kernels' (Intel
Xeon), ``pinned_iterations.Haswell.npz`` the ``Haswell`` kernels' (AMD EPYC without
AVX-512; written at ada2520 from the code of then, the last commit before issue 37, whose
numbers issues 38-40 left unchanged), and ``pinned_iterations.Haswell-numpy-AVX-512.npz``
the ``Haswell`` kernels' beside numpy's AVX-512 loops (AMD EPYC, Zen 5, where the
environment sets ``OPENBLAS_CORETYPE=Haswell``; written at e8828c7 from the code of then,
which with ``OPENBLAS_CORETYPE=SkylakeX`` on the same machine gave the SkylakeX file bit
for bit).
Each machine checks the file of its own platform bit for bit; on one without a file
the test is skipped, naming the command that writes one. Across kernels the runs differ
in their last bits at first and, for a few names (more-rls-lowrank's rank choice), far
more later: a tolerance would not make them comparable.

Regenerate (only where a change of the numbers is intended, and say so in the commit; it
writes the file of the machine it runs on; ``tests`` goes last on the path, after the
package ``more``, since ``tests/more`` would shadow it)::

    .venv/bin/python -c "import sys, runpy, more; sys.path.append('tests'); \
        runpy.run_path('tests/more/test_pinned_iterations.py', run_name='__main__')"

A name removed from the registry is dropped from the data on regeneration; a name added is
pinned from then on (a registered name missing from the data, or a pinned name no longer
registered, fails until the data is regenerated).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from kernels import numeric_platform

from more import OPTIMIZERS, make_optimizer
from more.registry import is_available

FOLDER = Path(__file__).parent / "data"
RECORDED = {"SkylakeX": FOLDER / "pinned_iterations.npz",
            "Haswell": FOLDER / "pinned_iterations.Haswell.npz",
            "Haswell+numpy-AVX-512": FOLDER / "pinned_iterations.Haswell-numpy-AVX-512.npz"}
KERNELS = numeric_platform()
DATA = RECORDED.get(KERNELS, FOLDER / f"pinned_iterations.{KERNELS}.npz")
DIM, SIGMA, SEED = 10, 0.5, 0
UPDATES = 3
MAX_ITERATIONS = 40


def rosenbrock(X: np.ndarray) -> np.ndarray:
    """``sum_i 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2`` on rows of ``X``."""
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


def trajectory(name: str) -> dict[str, np.ndarray]:
    """``asked`` (all rows of every ask, stacked), ``means`` (k, d) and ``covs`` (k, d, d)
    after each of the first k tells, k the iteration of the UPDATES-th change (module doc)."""
    opt = make_optimizer(name, dim=DIM, mean=np.zeros(DIM), sigma=SIGMA, seed=SEED)
    asked, means, covs = [], [], []
    changes, previous = 0, opt.mean
    try:
        for _ in range(MAX_ITERATIONS):
            X = opt.ask()
            opt.tell(X, -rosenbrock(X))
            asked.append(X)
            means.append(opt.mean)
            covs.append(opt.cov)
            changes += int(not np.array_equal(means[-1], previous))
            previous = means[-1]
            if changes >= UPDATES:
                break
    finally:
        close = getattr(opt, "close", None)
        if close is not None:
            close()
    return {"asked": np.vstack(asked), "means": np.array(means), "covs": np.array(covs)}


def _pinned(path: Path = DATA) -> dict[str, np.ndarray]:
    if not path.exists():
        return {}
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def _names(path: Path) -> set[str]:
    return {k.split("/")[0] for k in _pinned(path) if "/" in k}


PINNED_NAMES = sorted(set().union(*(_names(p) for p in RECORDED.values())))


@pytest.mark.parametrize("name", PINNED_NAMES)
def test_first_iterations_bit_for_bit(name):
    if name not in OPTIMIZERS:
        pytest.fail(f"{name} is pinned but no longer registered: regenerate the data")
    if not is_available(name):
        pytest.skip(f"{name}: optional dependency missing")
    if not DATA.exists():
        pytest.skip(f"no pins for this machine's numeric platform ({KERNELS}): "
                    "`python tests/more/test_pinned_iterations.py` writes them")
    pinned = _pinned()
    if f"{name}/means" not in pinned:
        pytest.skip(f"{name} is pinned on other platforms only, not on {KERNELS}")
    got = trajectory(name)
    for key, value in got.items():
        want = pinned[f"{name}/{key}"]
        assert value.shape == want.shape, f"{name} {key}: shape {value.shape} != {want.shape}"
        assert np.array_equal(value, want), (
            f"{name} {key}: differs from the pinned run (largest difference "
            f"{np.max(np.abs(value - want)):.3g})"
        )


def test_every_registered_name_is_pinned():
    """A registered name without pinned iterations fails until the data is regenerated."""
    missing = sorted(set(OPTIMIZERS) - set(PINNED_NAMES))
    assert not missing, f"not pinned on any kernels (regenerate {DATA.name}): {missing}"


def test_pinned_runs_move():
    """The pins hold updates, not only initial distributions: every pinned run's mean
    changed within the pinned iterations."""
    for path in RECORDED.values():
        pinned = _pinned(path)
        for name in _names(path):
            if name == "random":  # random search keeps its initial distribution by design
                continue
            means = pinned[f"{name}/means"]
            assert not np.array_equal(means[-1], np.zeros(DIM)), (path.name, name)


def regenerate() -> None:
    """Write :data:`DATA`, the file of this machine's kernels, from the current code
    (module doc)."""
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).parent).stdout.strip()  # fmt: skip
    arrays: dict[str, np.ndarray] = {"commit": np.array(commit)}
    for name in OPTIMIZERS:
        if not is_available(name):
            raise SystemExit(f"{name}: install its optional dependency before regenerating")
        for key, value in trajectory(name).items():
            arrays[f"{name}/{key}"] = value
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, **arrays)
    print(f"wrote {DATA} ({DATA.stat().st_size} bytes, {len(OPTIMIZERS)} names, at {commit}, "
          f"{KERNELS} kernels)")


if __name__ == "__main__":
    sys.exit(regenerate())
