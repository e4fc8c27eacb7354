"""Versioned benchmark protocols: the boards, instances, seeds, budgets and ladders of a
standing benchmark, frozen in one object per version (``docs/protocol.md``).

A protocol is to this suite what COCO's suite definition is to COCO: whoever runs it runs
the same problems with the same budgets, so that runs made on different days, by
different people, stand on one board. ``reach run v1`` runs :data:`V1`; ``reach run v1
--optimizers X`` runs only ``X`` on it; ``reach leaderboard DIR --reference v1`` puts the
runs beside the reference archive of every built-in optimiser (:mod:`suite.runner.reference`).

A protocol never changes: changing a board, a budget, the instances, the seeds or a
ladder makes a new version (``v2``), and the old one stays readable. Two checks hold a
protocol to its word: its ladders are written here and must equal what
:func:`suite.objectives.ladder` gives (a change in ``targets.py`` shows as a failing test,
``tests/suite/test_protocol.py``), and every folder's manifest records a fingerprint of
each instance it ran (:func:`suite.runner.manifest.instance_fingerprint`), so that a
changed instance generator cannot add runs to an old folder or to the archive.

Version 1 (:data:`V1`):

* boards: viapoint, viapoint-noisy and hole with the 5x5 arm (d = 25), the arm family's
  viapoint-10x5 and hole-10x5 (d = 50) and viapoint-20x5 and hole-20x5 (d = 100), and
  rosenbrock-8 as a calibration board (a test function that costs microseconds per
  evaluation, on which every optimiser's numbers can be checked against the literature);
* budgets: the suite's measured ones (``docs/results/budgets.md``,
  ``docs/results/arm-family.md``; the ``thesis``, ``full`` and ``scaling`` presets):
  viapoint 10,000 episodes at d = 25, 20,000 at d = 50, 50,000 at d = 100 (about twice
  CMA-ES's slowest run to 1 cm); hole 4,000 at every d (at least 4.6 times CMA-ES's
  slowest run); rosenbrock-8 10,000 (about three times CMA-ES's median to 1e-8);
* instances: reporting instances 11-25 at d = 25 and on rosenbrock-8 (15, as COCO has
  15 instances per function), 11-15 at d = 50 and 100 (their runs cost 2-10 times more);
  instances 1-10 are the tuning instances (:data:`TUNING_INSTANCES`), used for every
  choice of a default and never reported;
* seeds: one run per instance, as COCO runs one trial per instance, all with seed 0: the
  instance changes the problem (targets, hole, the test function's shift), the seed the
  optimiser's and the noise's streams (:func:`suite.runner.spec.derive_seeds`); one seed
  keeps the protocol a plain product of instances and seeds, as every other sweep is;
* ladders: the suite's (``suite/objectives/targets.py``): reaching tasks 30 cm to 1 mm with
  the headline target at 1 cm; test functions 10 to 1e-8 (ten targets) with the headline at 1e-8;
* objective options: none (each task as the suite defines it);
* physics: each reaching board's physics fingerprint (:mod:`suite.runner.physics`: one
  fixed episode's states, hashed), recorded with the pinned library versions on each BLAS
  kernel family it was measured on; ``reach leaderboard DIR --reference v1`` compares a
  folder's with the fingerprints of its own kernels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from suite.errors import ReachError, unknown_name
from suite.objectives.targets import is_reaching_task
from suite.objectives.testfunctions import parse_name
from suite.runner.config import Group, OptimizerChoice, SweepConfig
from suite.tasks.ids import task_id

TUNING_INSTANCES = tuple(range(1, 11))  # every default was chosen on these; never reported


@dataclass(frozen=True)
class ProtocolBoard:
    """One board of a protocol: a task, its budget, its instances and its ladder.

    Attributes:
        task: an objective name (its dimension, :attr:`dim`, follows from it).
        budget: episodes per run.
        instances: the reporting instances.
        ladder: the targets, easiest first (must equal the task's ladder in code).
        headline: the target that ranks the board.
        physics: the fingerprint of the task's fixed episode
            (:func:`suite.runner.physics.physics_fingerprint`) with the protocol's library
            versions, by the BLAS kernels of the machine it was recorded on (the CPU's
            floating point decides the last bits of an episode, as it decides every
            pinned number: ``Haswell`` and ``SkylakeX`` episodes differ); None for a
            test function.
    """

    task: str
    budget: int
    instances: tuple[int, ...]
    ladder: tuple[float, ...]
    headline: float
    physics: dict[str, str] | None = field(default=None, compare=False)

    @property
    def dim(self) -> int:
        """The search space's dimension, from the task's name: links x basis functions of a
        reaching task (:func:`suite.tasks.ids.task_id`), a test function's own."""
        if is_reaching_task(self.task):
            return task_id(self.task).dim
        return int(parse_name(self.task)["dim"])


@dataclass(frozen=True)
class Protocol:
    """A frozen benchmark protocol: its boards and the seeds every instance runs with.

    Attributes:
        name: the version (``v1``).
        description: one line.
        boards: the boards, in the order the docs list them.
        seeds: seeds of every (board, instance); one per instance in ``v1``.
        objective_options: options of every objective (none in ``v1``).
    """

    name: str
    description: str
    boards: tuple[ProtocolBoard, ...]
    seeds: tuple[int, ...] = (0,)
    objective_options: dict[str, Any] = field(default_factory=dict, hash=False)
    # per BLAS kernels, the versions and machine the boards' ``physics`` were recorded with
    physics_recorded_with: dict[str, str] = field(default_factory=dict, hash=False)

    def physics(self, kernels: str) -> dict[str, str]:
        """``{task: physics fingerprint}`` on the BLAS kernels ``kernels`` (a machine's
        :func:`suite.runner.manifest.numeric_platform`) of the boards pinned there; empty where
        the protocol pins none on those kernels."""
        return {b.task: b.physics[kernels] for b in self.boards
                if b.physics and kernels in b.physics}

    def board(self, task: str) -> ProtocolBoard:
        """The board of ``task`` (ReachError naming close matches if none)."""
        for b in self.boards:
            if b.task == task:
                return b
        raise unknown_name(f"task of protocol {self.name}", task, [b.task for b in self.boards])

    def chosen_boards(self, tasks: list[str] | None = None) -> list[ProtocolBoard]:
        """The boards of ``tasks`` (every board where None; a ReachError for a task the
        protocol lacks)."""
        return list(self.boards) if tasks is None else [self.board(t) for t in tasks]

    def runs_per_optimizer(self) -> int:
        """Runs one optimiser makes on the whole protocol."""
        return sum(len(b.instances) for b in self.boards) * len(self.seeds)

    def config(self, optimizers: dict[str, list[OptimizerChoice]] | list[OptimizerChoice],
               tasks: list[str] | None = None) -> SweepConfig:
        """The protocol as a sweep of ``optimizers`` (one list for every board, or a list
        per task: the reference roster leaves costly cells out, :mod:`.archive`), on every
        board or on the boards of ``tasks`` (a build that grows board by board)."""
        groups = []
        for b in self.chosen_boards(tasks):
            chosen = optimizers.get(b.task, []) if isinstance(optimizers, dict) else optimizers
            if chosen:
                groups.append(Group([b.task], list(chosen), list(self.seeds), b.budget,
                                    dict(self.objective_options), list(b.instances)))
        if not groups:
            raise ReachError(f"protocol {self.name}: no optimiser to run on any board")
        return SweepConfig(self.name, f"protocol {self.name}", self.description, groups)

    def as_dict(self) -> dict[str, Any]:
        """The protocol as data (written into the reference archive's manifest)."""
        return {"name": self.name, "description": self.description, "seeds": list(self.seeds),
                "objective_options": dict(self.objective_options),
                "boards": [{"task": b.task, "dim": b.dim, "budget": b.budget,
                            "instances": list(b.instances), "ladder": list(b.ladder),
                            "headline": b.headline} for b in self.boards]}


_REACHING = (0.3, 0.1, 0.03, 0.01, 0.003, 0.001)  # metres; headline 0.01 (targets.py)
_FUNCTION = (10.0, 1.0, 0.1, 0.01, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)  # f - f*, testfunctions.py
_D25 = tuple(range(11, 26))  # 15 reporting instances
_D50 = _D100 = tuple(range(11, 16))  # 5: runs of the larger arms cost 2-10 times more

# where each kernel family's physics pins were recorded (V1.physics_recorded_with), and
# each reaching board's fingerprint on those families, in that order (ProtocolBoard.physics)
_V1_RECORDED = {
    "SkylakeX": "mujoco 4.1.0 and dm-control 1.0.53 (constraints-v1.txt), numpy 2.4.6, on "
                "an AMD EPYC with AVX-512, where the archive's cells (Intel Xeon) rerun "
                "bit for bit",
    "Haswell": "mujoco 4.1.0 and dm-control 1.0.53 (constraints-v1.txt), numpy 2.4.6, on "
               "an AMD EPYC without AVX-512",
}
_V1_KERNELS = tuple(_V1_RECORDED)
_V1_PHYSICS = {
    "viapoint": ("cdef61b63202f7a4", "27a9c0cecdb58786"),
    "viapoint-noisy": ("5584c0a6809b4862", "a9c9651160481ab8"),
    "hole": ("54fe58578d3c3fe5", "b4e6bcd1818e75d6"),
    "viapoint-10x5": ("7e69f3b1332496f0", "4f4fa23f21fe8b20"),
    "hole-10x5": ("3a0c63d4d4d1cafd", "4664e6cbbd6a609d"),
    "viapoint-20x5": ("f7a0540ad1d0d8e2", "89e699ab3cfdb514"),
    "hole-20x5": ("813931de9df768c4", "74e9f2fd17b2ae09"),
}


def _pins(task: str) -> dict[str, str]:
    return dict(zip(_V1_KERNELS, _V1_PHYSICS[task], strict=True))


V1 = Protocol(
    name="v1",
    description="protocol v1: viapoint, viapoint-noisy, hole at d = 25 (instances 11-25), the "
                "arm family at d = 50 and 100 (11-15), rosenbrock-8 (11-25); seed 0",
    boards=(
        ProtocolBoard("viapoint", 10000, _D25, _REACHING, 0.01, _pins("viapoint")),
        ProtocolBoard("viapoint-noisy", 10000, _D25, _REACHING, 0.01, _pins("viapoint-noisy")),
        ProtocolBoard("hole", 4000, _D25, _REACHING, 0.01, _pins("hole")),
        ProtocolBoard("viapoint-10x5", 20000, _D50, _REACHING, 0.01, _pins("viapoint-10x5")),
        ProtocolBoard("hole-10x5", 4000, _D50, _REACHING, 0.01, _pins("hole-10x5")),
        ProtocolBoard("viapoint-20x5", 50000, _D100, _REACHING, 0.01, _pins("viapoint-20x5")),
        ProtocolBoard("hole-20x5", 4000, _D100, _REACHING, 0.01, _pins("hole-20x5")),
        ProtocolBoard("rosenbrock-8", 10000, _D25, _FUNCTION, 1e-8),
    ),
    physics_recorded_with=_V1_RECORDED,
)

PROTOCOLS: dict[str, Protocol] = {"v1": V1}


def get_protocol(name: str) -> Protocol:
    """The protocol ``name``; unknown names raise a ReachError with close matches."""
    if name not in PROTOCOLS:
        raise unknown_name("protocol", str(name), PROTOCOLS)
    return PROTOCOLS[name]


__all__ = ["PROTOCOLS", "TUNING_INSTANCES", "V1", "Protocol", "ProtocolBoard", "get_protocol"]
