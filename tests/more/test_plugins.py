"""Plug-in optimisers: ``module:factory`` and the ``reach_bench.optimizers`` entry points.

The last test runs a plug-in defined here through a real ``reach run`` and
``reach leaderboard`` in subprocesses.
"""

import importlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from more import make_optimizer
from more.registry import ENTRY_POINT_GROUP, optimizer_names

PLUGIN = textwrap.dedent(
    '''
    """A (1+n) hill climber: the smallest optimiser that keeps the contract."""
    import numpy as np


    class HillClimber:
        def __init__(self, dim, mean=None, sigma=1.0, seed=None, samples=4, shrink=0.8):
            self.rng = np.random.default_rng(seed)
            self._mean = np.zeros(dim) if mean is None else np.array(mean, dtype=float)
            self.sigma, self.samples, self.shrink = float(sigma), samples, shrink
            self.best = -np.inf

        def ask(self):
            noise = self.rng.standard_normal((self.samples, len(self._mean)))
            return self._mean + self.sigma * noise

        def tell(self, X, returns):
            i = int(np.argmax(returns))
            if returns[i] > self.best:
                self.best, self._mean = float(returns[i]), X[i].copy()
            else:
                self.sigma *= self.shrink

        @property
        def mean(self):
            return self._mean.copy()

        @property
        def cov(self):
            return self.sigma**2 * np.eye(len(self._mean))

        def stop(self):
            return None


    def make(dim, mean=None, sigma=1.0, seed=None, samples: int = 4, shrink: float = 0.8):
        """(1+n) hill climber with a shrinking step."""
        return HillClimber(dim, mean, sigma, seed, samples, shrink)


    def make_any(dim, mean=None, sigma=1.0, seed=None, **options):
        return HillClimber(dim, mean, sigma, seed, **options)


    def broken(dim, mean=None, sigma=1.0, seed=None):
        return object()


    def wrong_args(n, start):
        return None
    '''
)


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    """A folder on sys.path with the module ``hillclimb_plugin``."""
    (tmp_path / "hillclimb_plugin.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    yield tmp_path
    sys.modules.pop("hillclimb_plugin", None)


def sphere(X):
    return np.sum(X**2, axis=1)


def test_module_factory_runs_like_a_built_in(plugin_dir):
    opt = make_optimizer("hillclimb_plugin:make", dim=3, mean=np.ones(3), sigma=0.5, seed=0)
    for _ in range(100):
        X = opt.ask()
        opt.tell(X, -sphere(X))
    assert sphere(opt.mean[None])[0] < 1e-2
    opt = make_optimizer("hillclimb_plugin:make", dim=3, seed=0, samples=6)
    assert opt.ask().shape == (6, 3)


def test_plugin_options_are_validated_from_the_factory_signature(plugin_dir):
    with pytest.raises(ValueError, match=r"unknown option for hillclimb_plugin:make 'sample'"):
        make_optimizer("hillclimb_plugin:make", dim=3, sample=6)
    with pytest.raises(ValueError, match=r"option 'samples' of hillclimb_plugin:make: expected"):
        make_optimizer("hillclimb_plugin:make", dim=3, samples="six")
    with pytest.raises(ValueError, match=r"option 'sigma' of hillclimb_plugin:make: expected an"):
        make_optimizer("hillclimb_plugin:make", dim=3, options={"sigma": 2.0})
    # a factory with **options takes any name; its own failure is one line
    assert make_optimizer("hillclimb_plugin:make_any", dim=3, shrink=0.5).shrink == 0.5
    with pytest.raises(ValueError, match=r"its factory failed: TypeError"):
        make_optimizer("hillclimb_plugin:make_any", dim=3, nonsense=1)


def test_contract_is_checked(plugin_dir):
    with pytest.raises(ValueError, match=r"expected an object with ask, tell, stop, mean and cov"):
        make_optimizer("hillclimb_plugin:broken", dim=3)
    with pytest.raises(ValueError, match=r"expected a factory that takes the keywords dim, mean"):
        make_optimizer("hillclimb_plugin:wrong_args", dim=3)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("no_such_module_xyz:make", r"cannot import module 'no_such_module_xyz'"),
        ("hillclimb_plugin:mkae", r"has no attribute 'mkae'; did you mean 'make'"),
        ("hillclimb_plugin:", r"expected 'module:factory'"),
        (":make", r"expected 'module:factory'"),
        ("hillclimb_plugin:np", r"expected a factory \(a callable or an OptimizerSpec\)"),
    ],
)
def test_bad_module_factory_is_one_line(plugin_dir, name, message):
    with pytest.raises(ValueError, match=message) as info:
        make_optimizer(name, dim=3)
    assert "\n" not in str(info.value)


def test_entry_points_are_found_and_suggested(plugin_dir):
    dist = plugin_dir / "hillclimb_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: hillclimb-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        f"[{ENTRY_POINT_GROUP}]\nhillclimb = hillclimb_plugin:make\n"
        "cmaes = hillclimb_plugin:broken\n"  # a built-in's name: the built-in wins
    )
    importlib.invalidate_caches()
    assert "hillclimb" in optimizer_names()
    opt = make_optimizer("hillclimb", dim=2, seed=0)
    assert type(opt).__name__ == "HillClimber"
    assert type(make_optimizer("cmaes", dim=2).search).__name__ == "CMAES"  # in Restarts
    with pytest.raises(ValueError, match=r"unknown optimiser 'hilclimb'; did you mean 'hillclimb'"):
        make_optimizer("hilclimb", dim=2)


def test_plugin_through_reach_run_and_leaderboard(tmp_path):
    """``reach run --optimizers module:factory`` in a subprocess, then its leaderboard."""
    (tmp_path / "hillclimb_plugin.py").write_text(PLUGIN)
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")])),
        "MUJOCO_GL": "egl",
    }
    reach = [sys.executable, "-m", "suite.cli"]
    out = tmp_path / "out"
    run = subprocess.run(
        [*reach, "run", "--optimizers", "hillclimb_plugin:make", "random", "--tasks", "sphere-2",
         "--budget", "120", "--seeds", "0-1", "--instances", "1", "--workers", "1",
         "--out", str(out),
         "--no-render"],
        env=env, cwd=Path(__file__).resolve().parents[2], capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "0 failed" in run.stderr
    board = subprocess.run(
        [*reach, "leaderboard", str(out)], env=env, capture_output=True, text=True, timeout=120
    )
    assert board.returncode == 0, board.stderr
    rows = [line for line in board.stdout.splitlines() if "| hillclimb_plugin:make |" in line]
    assert rows, board.stdout
    assert any(line.split("|")[3].strip() == "2" for line in rows)  # two runs (seeds 0, 1)
