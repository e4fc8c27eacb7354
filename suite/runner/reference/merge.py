"""Putting a results folder beside a protocol's archive: what differs between the two
machines (:func:`differences`) and the merged store (:func:`open_reference`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from suite.errors import ReachError
from suite.runner.manifest import same_blas
from suite.runner.protocol import get_protocol
from suite.runner.reference.roster import reference_dir
from suite.runner.reference.store import ArchiveStore, ReferenceStore
from suite.runner.store import open_results

ACROSS_MACHINES = ("Numbers repeat bit for bit only on one machine; across machines, "
                   "compare the statistics (ranks and ratios of aRT), not single numbers.")


def differences(folder: dict[str, Any], archive: dict[str, Any]) -> list[str]:
    """Warning sentences where a folder's manifest and an archive's differ in the versions
    of the libraries that decide the numbers, the CPU model or the BLAS kernels."""
    out = []
    ours, theirs = folder.get("versions", {}), archive.get("versions", {})
    changed = [f"{k} {ours.get(k)} (reference {theirs.get(k)})" for k in sorted(theirs)
               if k != "python" and ours.get(k) != theirs.get(k)]
    if changed:
        out.append(f"The library versions differ from the reference archive's: "
                   f"{', '.join(changed)}. {ACROSS_MACHINES}")
    for what in ("cpu", "blas"):
        a, b = folder.get("machine", {}).get(what), archive.get("machine", {}).get(what)
        if (a != b) if what == "cpu" else not same_blas(a, b):
            out.append(f"The {what.upper()} differs from the reference archive's: {a} "
                       f"(reference {b}). {ACROSS_MACHINES}")
    return out


def open_reference(out_dir: str | Path, protocol: str,
                   archive_dir: str | Path | None = None) -> tuple[ReferenceStore, list[str]]:
    """The folder ``out_dir`` merged with the archive of ``protocol`` and the warning lines.

    The folder must hold runs of the protocol (its manifest names it); one ReachError line
    otherwise."""
    get_protocol(protocol)
    store = open_results(out_dir)
    try:
        ran = store.manifest().get("protocol")
        if ran != protocol:
            raise ReachError(
                f"{out_dir}: --reference {protocol}: the folder holds runs of "
                f"{f'protocol {ran!r}' if ran else 'no protocol'}; run `reach run {protocol} "
                f"--optimizers NAME --out {out_dir}` into a new folder")
        archive = ArchiveStore(archive_dir or reference_dir(protocol))
        merged = ReferenceStore(store, archive, protocol)
    except BaseException:
        store.close()
        raise
    return merged, differences(store.manifest(), archive.manifest())
