"""Putting a results folder beside a protocol's archive: what differs between the two
machines (:func:`differences`) and the merged store (:func:`open_reference`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from suite.errors import ReachError
from suite.runner.manifest import MACHINE_FIELDS, comparable, numeric_platform
from suite.runner.physics import physics_notes
from suite.runner.protocol import PROTOCOLS, get_protocol
from suite.runner.reference.roster import reference_dir
from suite.runner.reference.store import ArchiveStore, ReferenceStore, contributor
from suite.runner.store import open_results

ACROSS_MACHINES = ("Numbers repeat bit for bit only on one machine; across machines, "
                   "compare the statistics (ranks and ratios of aRT), not single numbers.")


def differences(folder: dict[str, Any], archive: dict[str, Any],
                whose: str = "the reference archive",
                machine: tuple[str, ...] = MACHINE_FIELDS) -> list[str]:
    """Warning sentences where a folder's manifest and an archive's differ in the versions
    of the libraries that decide the numbers and in the ``machine`` fields of
    :data:`~suite.runner.manifest.MACHINE_FIELDS` (the CPU model, the BLAS kernels;
    ``whose`` names the archive in them)."""
    out = []
    differ = comparable(folder, archive)
    ours, theirs = folder.get("versions", {}), archive.get("versions", {})
    changed = [f"{k} {ours.get(k)} (archive {theirs.get(k)})" for k in sorted(differ)
               if k not in MACHINE_FIELDS]
    if changed:
        out.append(f"The library versions differ from {whose}: {', '.join(changed)}. "
                   f"{ACROSS_MACHINES}")
    for what in machine:
        if what in differ:
            a = folder.get("machine", {}).get(what.lower())
            b = archive.get("machine", {}).get(what.lower())
            out.append(f"The {what} differs from {whose}: {a} (archive {b}). {ACROSS_MACHINES}")
    return out


def changed_instances(folder: dict[str, Any], archive: dict[str, Any]) -> list[str]:
    """The ``task/instance`` keys whose fingerprints (:func:`~suite.runner.manifest.
    instance_fingerprint`) both manifests record and disagree on: another problem."""
    ours, theirs = folder.get("instances", {}), archive.get("instances", {})
    return sorted(k for k in ours.keys() & theirs.keys() if ours[k] != theirs[k])


def archive_of(reference: str | Path) -> ArchiveStore:
    """The archive that ``--reference`` names: a protocol's own (``v1``: the repository's,
    :func:`reference_dir`) or an archive folder (a contributed one, or any built by
    ``reach archive``)."""
    if str(reference) in PROTOCOLS:
        return ArchiveStore(reference_dir(str(reference)))
    path = Path(reference)
    if not path.is_dir():
        raise ReachError(f"--reference {reference}: neither a protocol "
                         f"({', '.join(PROTOCOLS)}) nor an archive folder"
                         + (" (no such folder)" if not path.exists() else ""))
    try:
        return ArchiveStore(path)
    except ReachError as exc:  # the flag first: which of several --reference it was
        raise ReachError(f"--reference {reference}: {exc}") from None


def _whose(archive: ArchiveStore, reference: str | Path) -> str:
    name = contributor(archive.manifest())
    return (f"the archive contributed as {name!r} ({reference})" if name else
            f"the reference archive of {archive.protocol}")


def open_reference(out_dir: str | Path, references: list[str | Path]
                   ) -> tuple[ReferenceStore, list[str]]:
    """The folder ``out_dir`` merged with the archives of ``references`` (each a protocol
    name or an archive folder, :func:`archive_of`) and the warning lines.

    The folder and every archive must be of one protocol (the folder's manifest names it),
    and an instance both record must be the same problem; one ReachError line otherwise.
    The folder's physics fingerprints, and a contributed archive's, are compared with the
    protocol's on the BLAS kernels each ran on (:func:`~suite.runner.physics.physics_notes`):
    a difference is a warning, agreement a note, kernels the protocol pins none on a note.
    The merged store's manifest holds both (``warnings``, ``notes``), for the page and
    ``leaderboard.md``."""
    store = open_results(out_dir)
    try:
        ran = store.manifest().get("protocol")
        archives = [archive_of(r) for r in references]
        warnings: list[str] = []
        notes: list[str] = []
        for reference, archive in zip(references, archives, strict=True):
            if ran != archive.protocol:
                raise ReachError(
                    f"{out_dir}: --reference {reference}: the folder holds runs of "
                    f"{f'protocol {ran!r}' if ran else 'no protocol'}, the archive of "
                    f"protocol {archive.protocol!r}; run `reach run {archive.protocol} "
                    f"--optimizers NAME --out NEW_FOLDER` into a new folder")
            changed = changed_instances(store.manifest(), archive.manifest())
            if changed:
                raise ReachError(f"--reference {reference}: the archive's instance "
                                 f"{changed[0]} is another problem than {out_dir}'s (its "
                                 "fingerprint differs: made by another instance generator)")
            warnings += differences(store.manifest(), archive.manifest(),
                                    _whose(archive, reference))
        protocol = get_protocol(ran)
        against = f"protocol {protocol.name}"
        sources = [(store.manifest(), f"the folder {out_dir}")] + [
            (a.manifest(), f"the contributed archive {contributor(a.manifest())!r}")
            for a in archives if contributor(a.manifest())]
        for manifest, whose in sources:
            kernels = numeric_platform(manifest.get("machine", {}))
            more_notes, more_warnings = physics_notes(
                manifest.get("physics"), protocol.physics(kernels), whose, against, kernels,
                tuple(protocol.physics_recorded_with))
            notes += more_notes
            warnings += more_warnings
        merged = ReferenceStore(store, archives, warnings, notes)
    except BaseException:
        store.close()
        raise
    return merged, warnings
