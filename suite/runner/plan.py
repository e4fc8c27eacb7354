"""What a sweep runs and is, as one object: :class:`SweepPlan` (its runs, its manifest,
where each run and task came from, the optimisers to run again), made by the planning
functions of ``reach run`` (:mod:`suite.cli.run`: one for a protocol, one for a preset or
a configuration file) or from a list of runs, and executed by
:func:`suite.runner.sweep.run_sweep`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from suite.runner.manifest import Manifest
from suite.runner.spec import RunSpec


@dataclass(frozen=True)
class SweepPlan:
    """A sweep, planned.

    Attributes:
        specs: the runs (see :meth:`suite.runner.config.SweepConfig.runs`).
        manifest: what the sweep is; it must be compatible with the folder's stored
            manifest, and joins its history.
        origin: where each run came from, for error lines (:func:`~suite.runner.sweep.
            check_runs`; the flag or file key).
        task_origin: where each task was given, for error lines.
        rerun: optimisers of the sweep whose runs in the folder are deleted and run again
            (their code changed: :mod:`suite.runner.code`); the others' rows stay as they are.
    """

    specs: list[RunSpec]
    manifest: Manifest
    origin: Callable[[RunSpec], str] | None = None
    task_origin: Callable[[str], str] | None = None
    rerun: tuple[str, ...] = ()

    @classmethod
    def of(cls, specs: list[RunSpec] | SweepPlan) -> SweepPlan:
        """A list of runs as a plan with an unnamed manifest (a plan as it is)."""
        if isinstance(specs, SweepPlan):
            return specs
        return cls(list(specs), Manifest.of("unnamed", "", list(specs)))
