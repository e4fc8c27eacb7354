"""Optimisers for episodic policy search: MORE and its variants, CMA-ES, lq-CMA-ES, BOBYQA,
NGOpt, random search, and plug-ins.

A plain numpy/scipy/nlopt library (no MuJoCo, no suite).  MORE = feature map x estimator x
update: the feature maps (:mod:`more.maps`: full, block with diagonal and linear as its
cases, low-rank), the estimators that learn a surrogate on any map (:mod:`more.estimators`:
LS, RLS, KF, BLR and the automatic choice among maps; behind one interface,
:mod:`more.surrogate`; preprocessing :mod:`more.preprocessing`; the recursive ones share
:mod:`more.kalman`), the update rules (:mod:`more.updates`: the joint update with its
entropy schedules and dual, the split update) and the core that runs them
(:mod:`more.core`).  The baselines live apart (:mod:`more.baselines`); one restart wrapper
(:mod:`more.restarts`) and the registry (:mod:`more.registry`).  Every optimiser maximises::

    opt = make_optimizer(name, dim=..., mean=..., sigma=..., seed=..., **options)
    X = opt.ask()            # (n, dim) candidates
    opt.tell(X, returns)     # (n,) returns, higher is better
    opt.mean, opt.cov        # copies of the search distribution
    opt.stop()               # reason string or None
"""

from more.baselines.bobyqa import BOBYQA
from more.baselines.cma import CMAES
from more.baselines.ngopt import NGOpt
from more.baselines.random_search import RandomSearch
from more.core import MORE
from more.estimators.blr import BLR
from more.estimators.kf import KF
from more.estimators.ls import LS
from more.estimators.rls import RLS
from more.features import Quadratic, n_features, quadratic_features
from more.kalman import KalmanState
from more.pool import SamplePool
from more.preprocessing import Preprocessing
from more.registry import (
    OPTIMIZERS,
    Optimizer,
    OptimizerSpec,
    check_optimizer,
    make_optimizer,
    optimizer_names,
)
from more.restarts import Restarts
from more.rewards import RewardNormalizer
from more.surrogate import Surrogate
from more.updates.joint import JointUpdate
from more.updates.schedules import PathSchedule, RelativeSchedule
from more.updates.split import SplitUpdate
from more.whitening import Whitening

__all__ = [
    "BLR",
    "BOBYQA",
    "CMAES",
    "KF",
    "LS",
    "MORE",
    "NGOpt",
    "OPTIMIZERS",
    "RLS",
    "KalmanState",
    "PathSchedule",
    "Preprocessing",
    "RelativeSchedule",
    "Restarts",
    "Optimizer",
    "OptimizerSpec",
    "Quadratic",
    "RandomSearch",
    "RewardNormalizer",
    "SamplePool",
    "JointUpdate",
    "SplitUpdate",
    "Surrogate",
    "Whitening",
    "check_optimizer",
    "make_optimizer",
    "n_features",
    "optimizer_names",
    "quadratic_features",
]
