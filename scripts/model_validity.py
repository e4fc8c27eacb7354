"""Does MORE's quadratic model rank what it has not seen?  Two measurements.

Usage:
``python scripts/model_validity.py rank TASK OPTIMIZER SEED BUDGET [OPTIONS_JSON]``: one run
(the runner's seeds, stop at the ladder's final target); per quarter of its updates the
median Kendall tau of the last model on the *next* batch (out of sample: the model fitted
before that batch was drawn) and on the pool it was fitted to (in sample).

``python scripts/model_validity.py fit TASK SEED EPISODES``: more-rls runs until each of
the comma-separated ``EPISODES``; there, 1,200 samples of the search distribution (and of
the same distribution with its standard deviations times 0.3) are evaluated, a quadratic
is fitted by least squares to 900 of them (to the returns, and to normal scores of their
ranks) and ranks the other 300 (tau printed): is the objective quadratic at the scale of
the search distribution?

Example: ``python scripts/model_validity.py rank viapoint more-rls 100 6000`` and
``python scripts/model_validity.py fit viapoint 100 300,1000,2000`` (``docs/lab/more-tuning.md``,
"The model's validity").
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy.stats import kendalltau, norm, rankdata

from more.core import MORE
from more.features import quadratic_features
from suite.errors import ReachError
from suite.runner import RunSpec, derive_seeds
from suite.runner.execute import build_objective, build_optimizer
from suite.runner.loop import iterate


def _setup(task: str, optimizer: str, seed: int, budget: int, options: dict):
    spec = RunSpec(task, optimizer, seed, budget, options=options)
    objective_seed, optimizer_seed = derive_seeds(seed)
    obj = build_objective(task, objective_seed)
    opt = build_optimizer(spec, obj, optimizer_seed)
    if not isinstance(getattr(opt, "search", opt), MORE):  # MORE in the restart wrapper
        raise ReachError(f"{optimizer} is not a MORE variant")
    return obj, opt


def kendall_tau(x: np.ndarray, y: np.ndarray) -> float:
    """Kendall's tau-b (NaN where undefined)."""
    return float(kendalltau(x, y).statistic)


def rank(task: str, optimizer: str, seed: int, budget: int, options: dict) -> None:
    obj, opt = _setup(task, optimizer, seed, budget, options)
    outside, inside = [], []
    before = None  # the model fitted before the latest batch: it ranks that batch
    for _ in iterate(opt, obj, budget, stop_at_final_target=True):
        info = opt.last_update_info
        if before is not None and info.get("updated"):
            X, y = opt.pool.newest(opt.samples)
            outside.append(kendall_tau(before(X), y))
            inside.append(kendall_tau(opt.last_model(opt.pool.X), opt.pool.y))
        before = opt.last_model
    n = len(outside)
    print(f"{task} {optimizer} seed {seed}: {n} updates ranked")
    for q in range(4):
        part = slice(q * n // 4, (q + 1) * n // 4)
        print(f"  quarter {q + 1}: tau on the next batch {np.nanmedian(outside[part]):+.2f}, "
              f"on the pool {np.nanmedian(inside[part]):+.2f}")


def fit(task: str, seed: int, stops: list[int]) -> None:
    obj, opt = _setup(task, "more-rls", seed, max(stops) + 1000, {})
    rng = np.random.default_rng(0)
    loop = iter(iterate(opt, obj, max(stops) + 1000))
    for stop in stops:
        record = next(r for r in loop if r.episodes >= stop)
        L = np.linalg.cholesky(opt.cov)
        for scale in (1.0, 0.3):
            Z = rng.standard_normal((1200, opt.dim))
            R = np.asarray(obj.evaluate(opt.mean + scale * Z @ L.T).returns)
            F = quadratic_features(Z)
            coef, *_ = np.linalg.lstsq(F[:900], R[:900], rcond=None)
            # the same fit to normal scores of the returns' ranks (reward_transform="rank")
            scores = norm.ppf((rankdata(R[:900]) - 0.5) / 900)
            coef_rank, *_ = np.linalg.lstsq(F[:900], scores, rcond=None)
            print(f"after {record.episodes} episodes (sigma {record.sigma:.2f}), std x {scale}: "
                  f"tau on 300 fresh samples {kendall_tau(F[900:] @ coef, R[900:]):+.2f} "
                  f"(fitted to ranks: {kendall_tau(F[900:] @ coef_rank, R[900:]):+.2f})")


def main(argv: list[str]) -> int:
    try:
        if len(argv) in (6, 7) and argv[1] == "rank":
            options = json.loads(argv[6]) if len(argv) == 7 else {}
            rank(argv[2], argv[3], int(argv[4]), int(argv[5]), options)
        elif len(argv) == 5 and argv[1] == "fit":
            fit(argv[2], int(argv[3]), [int(s) for s in argv[4].split(",")])
        else:
            print("\n".join(__doc__.strip().splitlines()[2:11]), file=sys.stderr)
            return 2
    except (ReachError, ValueError) as exc:
        print(f"model_validity: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
