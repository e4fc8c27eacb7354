"""Sweep configurations: presets and ``--config FILE.toml``, validated, with CLI overrides.

A configuration (TOML)::

    description = "what this sweep is for"   # optional
    seeds = "0-2"                            # "0-9", "0,1,2", "0-4,7", 3 or [0, 1, 2]
    instances = "1-5"                        # problem instances, as seeds (default 1)
    optimizers = ["more-rls", "cmaes"]       # default: every optimiser of more.OPTIMIZERS
    budget = 1000                            # episodes per run, the default of each group
    objective = { learn_goal = true }        # optional: objective options (part of a run's key)

    [[sweep]]                                # one or more groups of tasks
    tasks = ["viapoint", "hole"]
    budget = 1000                            # optional: overrides the default above
    # seeds = ..., instances = ..., optimizers = ..., objective = {...}   # optional overrides

    [[sweep]]
    tasks = ["rosenbrock-8"]
    budget = 4000
    optimizers = ["cmaes", { name = "more-rls", options = { epsilon = 0.3 } }]

``tasks = [...]`` at the top level is a shortcut for a single ``[[sweep]]``. Errors name
the file, the key, what was expected and what came.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from more import OPTIMIZERS
from more.registry import is_available
from suite.errors import MAX_SEED, ReachError
from suite.runner.records import canonical_options
from suite.runner.spec import RunSpec
from suite.tasks.instances import MAX_INSTANCE

TOP_KEYS = ("description", "seeds", "instances", "optimizers", "budget", "objective", "tasks",
            "sweep")
GROUP_KEYS = ("tasks", "budget", "seeds", "instances", "optimizers", "objective")
OBJECTIVE_KEYS = ("learn_goal", "start")
MAX_SEEDS = 100_000  # seeds in one sweep
MAX_BUDGET = 10**9  # episodes per run (about four days of one core on a reaching task)
OPTIMIZER_KEYS = ("name", "options")


@dataclass(frozen=True)
class OptimizerChoice:
    """An optimiser name with its options."""

    name: str
    options: dict[str, Any] = field(default_factory=dict, hash=False)
    where: str = field(default="", compare=False)  # "FILE: key 'optimizers[1]'", for errors


@dataclass
class Group:
    """Tasks that share optimisers, instances, seeds and a budget."""

    tasks: list[str]
    optimizers: list[OptimizerChoice]
    seeds: list[int]
    budget: int | None
    objective_options: dict[str, Any] = field(default_factory=dict)
    instances: list[int] = field(default_factory=lambda: [1])
    where: str = ""  # where the tasks were given: "FILE: key 'sweep[0].tasks'", "--tasks"


@dataclass
class SweepConfig:
    """A parsed configuration: ``name`` (preset or file stem), its ``groups``."""

    name: str
    source: str
    description: str = ""
    groups: list[Group] = field(default_factory=list)
    default_budget: int | None = None

    def origin(self, spec: RunSpec) -> str:
        """``"FILE: key 'optimizers[1]': "``: where ``spec``'s optimiser was given, as the
        prefix of an error that only building the optimiser finds (``epsilon = nan``)."""
        options = canonical_options(spec.options)
        for group in self.groups:
            if spec.task not in group.tasks:
                continue
            for choice in group.optimizers:
                if choice.name == spec.optimizer and canonical_options(choice.options) == options:
                    return f"{choice.where}: " if choice.where else ""
        return ""

    def task_origin(self, task: str) -> str:
        """``"--tasks: "`` or ``"FILE: key 'sweep[1].tasks': "``: where ``task`` was given, as
        the prefix of an error about it (an unknown name)."""
        for group in self.groups:
            if task in group.tasks and group.where:
                return f"{group.where}: "
        return ""

    def runs(self) -> list[RunSpec]:
        """Every run of the sweep (duplicates removed), grouped by task, instance-major, then
        seed."""
        seen: set = set()
        out: list[RunSpec] = []
        for group in self.groups:
            if group.budget is None:
                raise ReachError(
                    f"{self.source}: key 'budget': expected a positive integer (episodes) for "
                    f"tasks {', '.join(group.tasks)}, got none (set it in the file or --budget)"
                )
            for task in group.tasks:
                for instance in group.instances:
                    for seed in group.seeds:
                        for opt in group.optimizers:
                            spec = RunSpec(task, opt.name, seed, group.budget, dict(opt.options),
                                           dict(group.objective_options), instance)
                            if spec.key not in seen:
                                seen.add(spec.key)
                                out.append(spec)
        return out


def parse_seeds(value: Any, where: str = "seeds") -> list[int]:
    """Seeds from ``"0-9"``, ``"0,1,2"``, ``"0-4,7"``, an int or a list of ints (>= 0)."""
    return _integer_set(value, where, "seeds", 0, MAX_SEED)


def parse_instances(value: Any, where: str = "instances") -> list[int]:
    """Problem instances from ``"1-15"``, ``"1,3"``, an int or a list of ints (>= 1)."""
    return _integer_set(value, where, "instances", 1, MAX_INSTANCE)


def _integer_set(value: Any, where: str, what: str, lowest: int, highest: int) -> list[int]:
    """Sorted distinct integers in ``lowest..highest`` from a range text, an int or a list."""
    example = "'0-9', '0,1,2'" if lowest == 0 else "'1-15', '1,2,3'"
    expected = f"{what} like {example} or a list of integers >= {lowest}"
    bounds = f"{what} in {lowest}-{highest}, at most {MAX_SEEDS} of them"
    if isinstance(value, bool):
        raise ReachError(f"{where}: expected {expected}, got {value!r}")
    if isinstance(value, int):
        values = [value]
    elif isinstance(value, list):
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            raise ReachError(f"{where}: expected {expected}, got {value!r}")
        values = list(value)
    elif isinstance(value, str):
        values = []
        for part in value.replace(" ", "").split(","):
            lo, dash, hi = part.partition("-")
            try:
                a = int(lo)
                b = int(hi) if dash else a
            except ValueError:
                raise ReachError(f"{where}: expected {expected}, got {value!r}") from None
            if b < a:
                raise ReachError(f"{where}: range {part!r} runs backwards (expected a-b, a <= b)")
            if b > highest or b - a + 1 + len(values) > MAX_SEEDS:
                raise ReachError(f"{where}: expected {bounds}, got {value!r}")
            values.extend(range(a, b + 1))
    else:
        raise ReachError(f"{where}: expected {expected}, got {value!r} ({type(value).__name__})")
    if not values or any(v < lowest for v in values):
        raise ReachError(f"{where}: expected {expected}, got {value!r}")
    if any(v > highest for v in values) or len(values) > MAX_SEEDS:
        raise ReachError(f"{where}: expected {bounds}, got {value!r}")
    return sorted(dict.fromkeys(values))


def parse_budget(value: Any, where: str = "budget") -> int:
    """A budget of episodes: an integer in 1..MAX_BUDGET."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_BUDGET:
        raise ReachError(
            f"{where}: expected a positive integer (episodes) up to {MAX_BUDGET}, "
            f"got {value!r} ({type(value).__name__})"
        )
    return int(value)


def parse_objective_options(value: Any, source: str, key: str) -> dict[str, Any]:
    """Objective options ``{ learn_goal = true, start = "rest" }``, checked by name and type."""
    if not isinstance(value, dict):
        raise ReachError(f"{source}: key {key!r}: expected a table of objective options "
                         f"({', '.join(OBJECTIVE_KEYS)}), got {value!r}")
    _check_keys(value, OBJECTIVE_KEYS, source, f"{key}.")
    if "learn_goal" in value and not isinstance(value["learn_goal"], bool):
        raise ReachError(f"{source}: key '{key}.learn_goal': expected true or false, "
                         f"got {value['learn_goal']!r}")
    if "start" in value and value["start"] not in ("demonstration", "rest"):
        raise ReachError(f"{source}: key '{key}.start': expected 'demonstration' or 'rest', "
                         f"got {value['start']!r}")
    return dict(value)


def _check_keys(table: dict, known: tuple[str, ...], source: str, prefix: str) -> None:
    for key in table:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ReachError(
                f"{source}: key {prefix + key!r}: unknown key{hint} (expected one of: "
                f"{', '.join(known)})"
            )


def _names(value: Any, source: str, key: str) -> list[str]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise ReachError(
            f"{source}: key {key!r}: expected a non-empty list of names, got {value!r}"
        )
    return list(value)


def _optimizers(value: Any, source: str, key: str) -> list[OptimizerChoice]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise ReachError(
            f"{source}: key {key!r}: expected a non-empty list of optimiser names or "
            f"{{ name = ..., options = {{...}} }} tables, got {value!r}"
        )
    out = []
    for i, item in enumerate(value):
        where = f"{key}[{i}]"
        if isinstance(item, str):
            out.append(OptimizerChoice(item, where=f"{source}: key {where!r}"))
            continue
        if not isinstance(item, dict):
            raise ReachError(
                f"{source}: key {where!r}: expected an optimiser name or a table "
                f"{{ name = ..., options = {{...}} }}, got {item!r}"
            )
        _check_keys(item, OPTIMIZER_KEYS, source, f"{where}.")
        name, options = item.get("name"), item.get("options", {})
        if not isinstance(name, str):
            raise ReachError(
                f"{source}: key '{where}.name': expected an optimiser name, got {name!r}"
            )
        if not isinstance(options, dict):
            raise ReachError(
                f"{source}: key '{where}.options': expected a table of options, got {options!r}"
            )
        out.append(OptimizerChoice(name, dict(options), where=f"{source}: key {where!r}"))
    return out


def _all_optimizers() -> list[OptimizerChoice]:
    """Every built-in optimiser whose optional dependencies are installed."""
    return [OptimizerChoice(n) for n in OPTIMIZERS if is_available(n)]


def parse_config(data: dict[str, Any], name: str, source: str) -> SweepConfig:
    """Validate a configuration table (from TOML) into a :class:`SweepConfig`."""
    _check_keys(data, TOP_KEYS, source, "")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ReachError(f"{source}: key 'description': expected a string, got {description!r}")
    seeds = parse_seeds(data["seeds"], f"{source}: key 'seeds'") if "seeds" in data else [0]
    instances = (parse_instances(data["instances"], f"{source}: key 'instances'")
                 if "instances" in data else [1])
    optimizers = (_optimizers(data["optimizers"], source, "optimizers")
                  if "optimizers" in data else _all_optimizers())
    budget = parse_budget(data["budget"], f"{source}: key 'budget'") if "budget" in data else None
    objective = (parse_objective_options(data["objective"], source, "objective")
                 if "objective" in data else {})
    tables = data.get("sweep", [])
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise ReachError(f"{source}: key 'sweep': expected [[sweep]] tables, got {tables!r}")
    if "tasks" in data:
        tables = [{"tasks": data["tasks"]}, *tables]
    if not tables:
        raise ReachError(
            f"{source}: key 'sweep': expected at least one [[sweep]] with tasks, got none"
        )
    config = SweepConfig(name=name, source=source, description=description, default_budget=budget)
    for i, table in enumerate(tables):
        prefix = "" if "tasks" in data and i == 0 else f"sweep[{i - ('tasks' in data)}]."
        _check_keys(table, GROUP_KEYS, source, prefix)
        if "tasks" not in table:
            raise ReachError(f"{source}: key '{prefix}tasks': expected a list of tasks, got none")
        config.groups.append(Group(
            tasks=_names(table["tasks"], source, f"{prefix}tasks"),
            optimizers=(_optimizers(table["optimizers"], source, f"{prefix}optimizers")
                        if "optimizers" in table else optimizers),
            seeds=(parse_seeds(table["seeds"], f"{source}: key '{prefix}seeds'")
                   if "seeds" in table else seeds),
            budget=(parse_budget(table["budget"], f"{source}: key '{prefix}budget'")
                    if "budget" in table else budget),
            objective_options=(parse_objective_options(table["objective"], source,
                                                       f"{prefix}objective")
                               if "objective" in table else dict(objective)),
            instances=(parse_instances(table["instances"], f"{source}: key '{prefix}instances'")
                       if "instances" in table else instances),
            where=f"{source}: key '{prefix}tasks'",
        ))
    return config


def load_config(path: str | Path) -> SweepConfig:
    """Read and validate a TOML configuration file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ReachError(f"--config {path}: cannot read it ({exc.strerror or exc})") from exc
    except UnicodeDecodeError as exc:  # TOML is UTF-8 (TOML 1.0, "Spec")
        line = exc.object[:exc.start].count(b"\n") + 1
        raise ReachError(f"{path}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} on line "
                         f"{line}); TOML files are UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ReachError(f"{path}: not valid TOML ({exc})") from exc
    return parse_config(data, path.stem, str(path))


def apply_overrides(
    config: SweepConfig,
    tasks: list[str] | None = None,
    optimizers: list[str] | None = None,
    seeds: list[int] | None = None,
    budget: int | None = None,
    instances: list[int] | None = None,
) -> SweepConfig:
    """The configuration with the command line's ``--tasks/--optimizers/--seeds/--instances/
    --budget``.

    ``--tasks`` replaces the tasks: each keeps the group (budget, optimisers, seeds) that
    lists it; a task no group lists gets the file's default ``budget``, ``optimizers`` and
    ``seeds``. The other options replace their value in every group.
    """
    groups = config.groups
    if tasks is not None:
        new: list[Group] = []
        for task in dict.fromkeys(tasks):
            home = next((g for g in groups if task in g.tasks), None)
            if home is None:
                home = Group([], groups[0].optimizers if groups else _all_optimizers(),
                             groups[0].seeds if groups else [0], config.default_budget,
                             instances=list(groups[0].instances) if groups else [1])
            new.append(Group([task], home.optimizers, home.seeds, home.budget,
                             dict(home.objective_options), list(home.instances), "--tasks"))
        groups = new
    out = []
    for g in groups:
        out.append(Group(
            tasks=list(g.tasks),
            optimizers=([OptimizerChoice(o, where="--optimizers") for o in optimizers]
                        if optimizers else g.optimizers),
            seeds=seeds if seeds is not None else g.seeds,
            budget=budget if budget is not None else g.budget,
            objective_options=dict(g.objective_options),
            instances=instances if instances is not None else g.instances,
            where=g.where,
        ))
    return SweepConfig(config.name, config.source, config.description, out,
                       budget if budget is not None else config.default_budget)
