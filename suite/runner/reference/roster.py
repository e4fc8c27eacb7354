"""Which built-in optimisers a protocol's reference build runs where, and which runs are
protocol cells (what an archive keeps)."""

from __future__ import annotations

from pathlib import Path

from more import OPTIMIZERS
from more.registry import is_available
from suite.docs_pages import cite
from suite.runner.config import OptimizerChoice
from suite.runner.protocol import Protocol
from suite.runner.records import RunKey, canonical_options

REFERENCE_ROOT = Path(__file__).resolve().parents[2] / "reference"  # suite/reference/

_FULL_QUADRATIC = ("a full quadratic surrogate of D = 1 + d + d(d+1)/2 = 5,151 features: 1-50 s "
                   f"of CPU per ask+tell at d = 100 ({cite('bench-scaling')}), hours to days "
                   "per 50,000-episode run on 2 cores")
# optimiser -> (dimensions left out of the reference build, why); names not in the registry
# are ignored (the roster is read from it)
SKIPPED: dict[str, tuple[tuple[int, ...], str]] = {
    **{name: ((100,), _FULL_QUADRATIC) for name in (
        "more-rls", "more-ls", "more-blr-published", "more-kf")},
    "lq-cmaes": ((100,), "its linear-quadratic surrogate grows to a full quadratic model "
                 "with the data: 10-17 ms of CPU per episode at d = 25 already "
                 f"({cite('heldout-structured')}), not measured at d = 100"),
    "turbo": ((8, 25, 50, 100), "Bayesian optimisation on a GP refitted every batch: 65-90 ms "
              f"of CPU per episode at d = 25 and 200 episodes ({cite('field-baselines')}), "
              "hours per run at the protocol's budgets; its board runs 200 episodes there"),
    "ngopt": ((100,), "nevergrad's portfolio was not timed at d = 100 "
              f"({cite('bench-scaling')} stops at d = 50 for it)"),
}


def reference_dir(protocol: str) -> Path:
    """The archive of ``protocol`` in the package: ``suite/reference/<protocol>/``."""
    return REFERENCE_ROOT / protocol


def skip_reason(optimizer: str, dim: int) -> str | None:
    """Why the reference build leaves ``optimizer`` out at dimension ``dim`` (None: it runs)."""
    if optimizer not in OPTIMIZERS:
        return None
    if not is_available(optimizer):
        return f"its optional dependency ({OPTIMIZERS[optimizer].requires}) is not installed"
    dims, why = SKIPPED.get(optimizer, ((), ""))
    return why if dim in dims else None


def reference_roster(protocol: Protocol) -> dict[str, list[OptimizerChoice]]:
    """Per task of ``protocol``: every built-in optimiser (registry order) that the reference
    build runs there, with default options."""
    return {b.task: [OptimizerChoice(name, where="the reference roster") for name in OPTIMIZERS
                     if skip_reason(name, b.dim) is None] for b in protocol.boards}


def cell_problem(key: RunKey, protocol: Protocol, built_in: bool = True
                 ) -> tuple[str, str] | None:
    """``(field, why)`` where ``key`` is no cell of ``protocol`` (board, budget, instance,
    seed, objective options and, with ``built_in``, a registered optimiser with its default
    options: the repository's archive; a contributed one holds any optimiser with any
    options); None if it is."""
    board = next((b for b in protocol.boards if b.task == key.task), None)
    if board is None:
        return "task", f"{key.task!r} is no board of protocol {protocol.name}"
    if key.budget != board.budget:
        return "budget", f"{key.budget}, where board {key.task} runs {board.budget}"
    if key.instance not in board.instances:
        return "instance", f"{key.instance} is no reporting instance of board {key.task}"
    if key.seed not in protocol.seeds:
        return "seed", f"{key.seed} is no seed of protocol {protocol.name}"
    if key.objective_options != canonical_options(protocol.objective_options):
        return "objective_options", f"{key.objective_options}, not the protocol's"
    if not built_in:
        return None
    if key.optimizer not in OPTIMIZERS:
        return "optimizer", f"{key.optimizer!r} is not a registered optimiser"
    if key.options != canonical_options({}):
        return "options", f"{key.options}, not the defaults ({{}})"
    return None


def is_protocol_cell(key: RunKey, protocol: Protocol, built_in: bool = True) -> bool:
    """Whether ``key`` is a run of ``protocol`` (board, budget, instance, seed, objective
    options), with ``built_in`` by a registered optimiser with its default options: what an
    archive keeps (:func:`cell_problem`)."""
    return cell_problem(key, protocol, built_in) is None
