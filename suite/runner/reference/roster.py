"""Which built-in optimisers a protocol's reference build runs where, and which runs are
protocol cells (what an archive keeps)."""

from __future__ import annotations

from pathlib import Path

from more import OPTIMIZERS
from more.registry import is_available
from suite.runner.config import OptimizerChoice
from suite.runner.protocol import Protocol
from suite.runner.records import RunKey, canonical_options

REFERENCE_ROOT = Path(__file__).resolve().parents[2] / "reference"  # suite/reference/


def reference_dir(protocol: str) -> Path:
    """The archive of ``protocol`` in the package: ``suite/reference/<protocol>/``."""
    return REFERENCE_ROOT / protocol


def skip_reason(optimizer: str, dim: int) -> str | None:
    """Why the reference build leaves ``optimizer`` out at dimension ``dim`` (None: it runs):
    its optional dependency is missing, or its spec says a run there costs more than the
    build affords (``unaffordable`` of :class:`more.registry.options.OptimizerSpec`)."""
    if optimizer not in OPTIMIZERS:
        return None
    if not is_available(optimizer):
        return f"its optional dependency ({OPTIMIZERS[optimizer].requires}) is not installed"
    return OPTIMIZERS[optimizer].unaffordable.get(dim)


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
