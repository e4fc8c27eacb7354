"""What a run is: ``(task, instance, objective options, optimizer, options, seed, budget)``,
and its seeds.

One seed drives a run: :func:`derive_seeds` turns it into the objective's noise seed and
the optimiser's seed through :class:`numpy.random.SeedSequence`, so both streams are
independent and fixed by the run's seed alone.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from suite.runner.records import RunKey, canonical_options


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes:
        task: an objective name (``viapoint``, ``rosenbrock-8`` ...).
        optimizer: a name of :data:`more.OPTIMIZERS`.
        options: optimiser options (overrides of its defaults).
        seed: the one seed of the run.
        budget: episodes (objective evaluations) the run may spend.
        objective_options: options of the objective (``learn_goal``, ``start``).
        instance: the task's problem instance (1: as published).
    """

    task: str
    optimizer: str
    seed: int
    budget: int
    options: dict[str, Any] = field(default_factory=dict, hash=False)
    objective_options: dict[str, Any] = field(default_factory=dict, hash=False)
    instance: int = 1

    @property
    def key(self) -> RunKey:
        """The run's identity in the results store."""
        return RunKey(self.task, self.optimizer, canonical_options(self.options),
                      canonical_options(self.objective_options), int(self.seed),
                      int(self.budget), int(self.instance))

    @classmethod
    def from_key(cls, key: RunKey) -> RunSpec:
        """The run of a stored ``key`` (its options read back from JSON)."""
        return cls(key.task, key.optimizer, key.seed, key.budget, json.loads(key.options),
                   json.loads(key.objective_options), key.instance)

    def label(self) -> str:
        """A short readable name of the run (its key's label)."""
        return self.key.label()


def derive_seeds(seed: int) -> tuple[int, int]:
    """``(objective_seed, optimizer_seed)`` derived from a run's ``seed``."""
    children = np.random.SeedSequence(int(seed)).spawn(2)
    objective_seed, optimizer_seed = (int(c.generate_state(1, np.uint32)[0]) for c in children)
    return objective_seed, optimizer_seed
