"""Export of a results folder in COCO's data format, for ``cocopp`` (COCO's post-processing).

The layout is the one COCO's ``bbob`` logger writes in its "old" data format, which
``cocopp`` 2.x reads (``cocopp.pproc.DataSetList``; checked with cocopp 2.9.1)::

    OUT/coco_functions.json                              function id -> task
    OUT/<algorithm>/bbobexp_f<id>.info                   per function, an entry per dimension
    OUT/<algorithm>/data_f<id>/bbobexp_f<id>_DIM<d>.dat  per run, a line per improvement
    OUT/<algorithm>/data_f<id>/bbobexp_f<id>_DIM<d>.tdat per run, a line per iteration

Names, as in the ``ioh`` export (:mod:`suite.report.export`): an *algorithm* is an
optimiser with its options (one folder each, named like the ioh export's), a *function*
a task with its objective options (and its budget where a folder holds several), a
run's instance the task's instance, and the seeds of one instance repeated runs of it:
COCO's *trials*, one block (led by a ``%`` line) of the ``.dat`` and ``.tdat`` per run,
listed as ``instance:episodes|final`` on the ``.info`` entry's data line.

Function ids and the header: cocopp loads only the suites it knows (an unknown
``suite`` name is refused: "Mapping from suite name to testbed class ... does not
exist"), so every ``.info`` entry says ``suite = 'bbob-boxed'`` (:data:`SUITE`):
cocopp's testbed of the 24 bbob function ids, with bbob's targets (``10**(k/5)`` down to
``1e-8``), but without a reference algorithm. Under ``'bbob'`` cocopp would draw bbob's
"best 2009" of those ids into the figures as if it had run these tasks, and stop on a
dimension that has no such data (``KeyError: (4, 1)`` for a 4-D task). The functions are
numbered 1..K in the sorted order of their names over the whole export (the ids of the
ioh export). The mapping is written to ``OUT/coco_functions.json``
(``{"suite": "bbob-boxed", "functions": {"1": {"name", "task", "objective_options",
"budget", "measure", "targets", "headline"}, ...}}``; ``budget`` only where the name
carries it) and into each entry's comment line (``% reach-bench: cmaes on f1 =
sphere-3; ...``).
cocopp labels its figures and tables with bbob's names of those ids ("f1 Sphere", ...):
read them through the mapping. ``cocopp.pproc`` loads ids above 24 too, but ``python -m
cocopp`` stops on them (``KeyError`` in bbob's function names): it takes at most 24
functions.

Fitness: the target error of :mod:`suite.objectives.targets` (largest waypoint error in
metres, or ``f - f*``), with ``Fopt = 0``, so that cocopp's "f - fopt" is the error;
``Precision`` (COCO's final target) is the last target of the task's ladder, and a
trial's final value on the data line is its best error minus it (COCO's
``f - ftarget``). A line of the ``.dat`` is written at every episode known to have
improved the best error: the best episode of each iteration that improved it (the store
keeps it with its error),
and the first episode that reached each target of the ladder (``RunSummary.hits``), with
the target as its value (the store keeps the episode, not its error, which is at or
below the target). So the first line at or below a target is the run's first hit, as
the suite counts it, even where that episode was not the best of its iteration. Each
block starts at evaluation 1 (cocopp requires it) and ends with a line at the run's last
episode (cocopp's ``maxevals``). An error that is unknown or ``inf`` (episode 1 not the
best of its iteration and below no target, a collision) is written as :data:`UNKNOWN`,
above every target (cocopp loops forever on ``inf``). The ``.tdat`` has a line at the
last episode of every stored iteration with the best error so far. The measured-fitness
columns repeat the error; no ``x`` columns are written.

cocopp's ERT (``DataSet.detERT``) of a target is then the suite's aRT
(:func:`suite.report.performance.art`) of the same runs, both counting a successful
run's episodes until its first hit and an unsuccessful run's all it spent, divided by
the successes (``tests/suite/test_export_coco.py`` compares them cell by cell). Where
they differ, it is by a convention of cocopp's:

* cocopp reads the ``.dat`` at targets ``10**(k/5)`` only (bbob's 5 per decade), and its
  ``detERT(t)`` is that of the largest of those at or below ``t``. The test functions'
  ladder (``1e1 ... 1e-8``) lies on them; a reaching ladder's 30 cm, 3 cm and 3 mm do
  not, and cocopp gives there its ERT at 25.1 cm, 2.51 cm and 2.51 mm (>= the suite's);
* with ``genericsettings.balance_instances`` (its default), cocopp weighs every instance
  equally, repeating the trials of instances with fewer seeds: with the same number of
  seeds on every instance (as a sweep runs them) the two agree; otherwise set
  ``cocopp.genericsettings.balance_instances = False`` to weigh every run equally;
* cocopp counts a value within a relative 1e-9 above a target as reaching it;
* cocopp's ``maxevals`` of a run that reached ``Precision`` is its first hit of it, not
  all it spent (``RunRow.spent_until`` of the last target): the same for every target
  of the ladder, as such a run reached them all.

Load one folder per algorithm (``python -m cocopp OUT/cmaes OUT/more-rls``, or
``cocopp.pproc.DataSetList("OUT/cmaes")``): cocopp names an algorithm after the folder it
is given, so ``OUT`` itself would load every algorithm under that one name (each
algorithm's data set apart: the comment line names the algorithm, so that cocopp does
not merge them as one).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from suite.objectives import ladder
from suite.report.export import _algorithm, _function, improvements
from suite.runner.records import IterationRecord, RunRow
from suite.runner.store import Store

SUITE = "bbob-boxed"  # the suite cocopp reads the functions as (module doc)
FUNCTIONS_FILE = "coco_functions.json"
UNKNOWN = 1e22  # an error not known or inf: above every target (and cocopp's 3e21)
DAT_HEADER = ("% function evaluation | noise-free fitness - Fopt (0.000000000000e+00) | "
              "best noise-free fitness - Fopt | measured fitness | best measured fitness")


def _value(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else repr(UNKNOWN)


def dat_lines(records: list[IterationRecord], hits: dict[float, int | None],
              episodes: int) -> list[tuple[int, float]]:
    """``(episode, best error)`` of each improvement (module doc; the lines of the ioh
    export, :func:`~suite.report.export.improvements`), led by episode 1 and closed by
    ``episodes``, the run's last; an unknown error is ``inf``."""
    out = improvements(records, hits)
    if out[-1][0] < episodes:
        out.append((episodes, out[-1][1]))
    return out


def tdat_lines(records: list[IterationRecord], first: tuple[int, float],
               episodes: int) -> list[tuple[int, float]]:
    """``(episodes so far, best error so far)`` at every stored iteration, led by
    ``first`` (the ``.dat``'s line at episode 1) and closed by the run's last episode."""
    out = [first]
    for r in records:
        if r.episodes > out[-1][0]:
            out.append((r.episodes, min(r.error_so_far, out[-1][1])))
    if out[-1][0] < episodes:
        out.append((episodes, out[-1][1]))
    return out


def _block(header: str, lines: list[tuple[int, float]]) -> str:
    rows = [f"{e} {_value(y)} {_value(y)} {_value(y)} {_value(y)}" for e, y in lines]
    return "\n".join([header, *rows])


def export_coco(store: Store, out_dir: str | Path) -> list[Path]:
    """Write COCO's folders of every finished run (module doc); returns the ``.info``
    files and the function mapping."""
    out_dir = Path(out_dir)
    finished = store.runs(status="finished")
    budgets: dict[tuple, set[int]] = {}
    for r in finished:
        budgets.setdefault((r.key.task, r.key.objective_options), set()).add(r.key.budget)
    names = sorted({_function(r, budgets) for r in finished})
    function_ids = {name: i + 1 for i, name in enumerate(names)}  # the ioh export's ids
    rows = [r for r in finished if r.summary.episodes]  # cocopp needs an evaluation 1
    groups: dict[tuple[str, str], list[RunRow]] = {}
    for r in rows:
        groups.setdefault((_algorithm(r), _function(r, budgets)), []).append(r)
    functions: dict[str, dict] = {}
    written = []
    for (algorithm, function), runs in sorted(groups.items()):
        fid = function_ids[function]
        key, lad = runs[0].key, ladder(runs[0].key.task)
        functions[str(fid)] = {
            "name": function, "task": key.task,
            "objective_options": key.objective_options_dict,
            "budget": key.budget if len(budgets[(key.task, key.objective_options)]) > 1
            else None,
            "measure": lad.measure, "targets": list(lad.targets), "headline": lad.headline,
        }
        folder = out_dir / algorithm
        (folder / f"data_f{fid}").mkdir(parents=True, exist_ok=True)
        by_dim: dict[int, list[RunRow]] = {}
        for r in runs:
            by_dim.setdefault(int(r.summary.dim), []).append(r)
        entries = []
        for dim, dim_runs in sorted(by_dim.items()):
            rel = f"data_f{fid}/bbobexp_f{fid}_DIM{dim}"
            dat, tdat, trials = [], [], []
            for r in sorted(dim_runs, key=lambda r: (r.key.instance, r.key.seed)):
                records, spent = store.iterations(r.id), int(r.summary.episodes)
                steps = dat_lines(records, r.summary.hits, spent)
                header = f"{DAT_HEADER} (instance {r.key.instance}, seed {r.key.seed})"
                dat.append(_block(header, steps))
                tdat.append(_block(header, tdat_lines(records, steps[0], spent)))
                final = steps[-1][1] - lad.targets[-1] if math.isfinite(steps[-1][1]) \
                    else UNKNOWN
                trials.append(f"{r.key.instance}:{spent}|{final:.6e}")
            for ext, blocks in ((".dat", dat), (".tdat", tdat)):
                (folder / (rel + ext)).write_text("\n".join(blocks) + "\n", encoding="utf-8")
            entries.append("\n".join([
                f"suite = '{SUITE}', funcId = {fid}, DIM = {dim}, "
                f"Precision = {lad.targets[-1]:.3e}, algId = '{algorithm}'",
                f"% reach-bench: {algorithm} on f{fid} = {function}; fitness = {lad.measure} "
                f"(Fopt = 0); ladder {', '.join(f'{t:g}' for t in lad.targets)}",
                ", ".join([rel + ".dat", *trials]),
            ]))
        path = folder / f"bbobexp_f{fid}.info"
        path.write_text("\n".join(entries) + "\n", encoding="utf-8")
        written.append(path)
    if written:
        mapping = {"suite": SUITE, "functions": dict(sorted(functions.items(),
                                                            key=lambda kv: int(kv[0])))}
        path = out_dir / FUNCTIONS_FILE
        path.write_text(json.dumps(mapping, indent=1) + "\n", encoding="utf-8")
        written.append(path)
    return written


__all__ = ["FUNCTIONS_FILE", "SUITE", "UNKNOWN", "dat_lines", "export_coco", "tdat_lines"]
