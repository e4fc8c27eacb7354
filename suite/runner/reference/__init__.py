"""The reference archive of a protocol: the runs of every built-in optimiser on it, kept in
the repository so that a new optimiser is ranked without rerunning the others.

Layout (``suite/reference/<protocol>/``, package data, :func:`reference_dir`)::

    manifest.json          protocol, commit, versions, machine (CPU, BLAS kernels), the
                           builds that filled it (command, commit, time, runs added), rows
                           and SHA-256 per board, wall seconds per optimiser, the cells
                           still missing with their reasons
    <task>.jsonl.gz        one JSON line per run (:mod:`.codec`)

Compact: run summaries and target hits only, no per-iteration rows (those stay in the
sweep's folder): about 0.2 kB per run gzipped.

Built by a resumable sweep and :func:`build_archive` (:mod:`.build`)::

    reach run v1 --out results/v1-reference          # the reference roster; resumes
    reach archive results/v1-reference --out suite/reference/v1

``reach run v1`` without ``--optimizers`` runs :func:`reference_roster` (:mod:`.roster`):
every built-in optimiser the registry has (its optional dependencies installed), less the
cells its spec marks unaffordable (``OptimizerSpec.unaffordable``: too costly here, each
with its reason; :func:`skip_reason`). ``reach archive`` adds
the finished protocol runs of the folder to the archive: rows already archived stay as
they are, so the archive grows across sessions; a folder made with other library
versions or on another CPU model or BLAS is refused in one line (numbers repeat bit for
bit only on one machine).

:class:`ArchiveStore` (:mod:`.store`) reads an archive as a read-only results store,
checked as a whole on opening, and :class:`ReferenceStore` puts a folder's runs and those
of one or more archives on one store, each archive's optimisers marked with its source
(``[ref v1]``, or ``[NAME]`` for a contributed archive), for every report (``reach
leaderboard DIR --reference v1 [--reference ARCHIVE]``; :mod:`.merge`).

A *contributed* archive (``reach archive DIR --out ARCHIVE --contributed NAME``) holds
anyone's protocol runs from any machine, each build's machine and versions recorded
(:mod:`.build`).
"""

from suite.runner.reference.build import ArchiveReport, build_archive, missing_cells
from suite.runner.reference.merge import archive_of, differences, open_reference
from suite.runner.reference.roster import (
    is_protocol_cell,
    reference_dir,
    reference_roster,
    skip_reason,
)
from suite.runner.reference.store import (
    ARCHIVE_MANIFEST,
    ArchiveStore,
    ReferenceStore,
    contributor,
    reference_mark,
)

__all__ = ["ARCHIVE_MANIFEST", "ArchiveReport", "ArchiveStore", "ReferenceStore",
           "archive_of", "build_archive", "contributor", "differences", "is_protocol_cell",
           "missing_cells", "open_reference",
           "reference_dir", "reference_mark", "reference_roster", "skip_reason"]
