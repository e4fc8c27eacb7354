"""The suite runner: sweeps of (task x optimiser x seed) into a results store.

>>> from suite.runner import load_config, run_sweep
>>> from suite.runner.presets import preset
>>> specs = preset("quick").runs()
>>> report = run_sweep(specs, "results/quick", engine="local", workers=2)

Modules, one job each: :mod:`~suite.runner.spec` (what a run is, its seeds),
:mod:`~suite.runner.config` (presets and TOML files, overrides),
:mod:`~suite.runner.loop` (the one ask/evaluate/tell loop),
:mod:`~suite.runner.records` and :mod:`~suite.runner.store` (what is stored, SQLite),
:mod:`~suite.runner.manifest` (what produced a folder, and what may join it),
:mod:`~suite.runner.protocol` (the versioned benchmark protocols: v1),
:mod:`~suite.runner.reference` (the reference archive of a protocol, merged onto boards),
:mod:`~suite.runner.execute` (one run, in a worker), :mod:`~suite.runner.engines`
(local processes, Ray), :mod:`~suite.runner.progress` (bars and lines),
:mod:`~suite.runner.plan` (a sweep planned: runs, manifest, origins, reruns),
:mod:`~suite.runner.sweep` (the driver and only writer of the results file).
"""

from suite.runner.config import (
    SweepConfig,
    apply_overrides,
    load_config,
    parse_budget,
    parse_config,
    parse_instances,
    parse_seeds,
)
from suite.runner.execute import RunResult, execute_run
from suite.runner.loop import RunLoop, iterate
from suite.runner.manifest import Manifest, versions
from suite.runner.plan import SweepPlan
from suite.runner.spec import RunSpec, derive_seeds
from suite.runner.sweep import SweepReport, check_runs, run_sweep

__all__ = [
    "Manifest", "RunLoop", "RunResult", "RunSpec", "SweepConfig", "SweepPlan", "SweepReport",
    "apply_overrides", "check_runs", "derive_seeds", "execute_run", "iterate", "load_config",
    "parse_budget", "parse_config", "parse_instances", "parse_seeds", "run_sweep", "versions",
]
