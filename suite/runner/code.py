"""What code an optimiser's runs were made by: a fingerprint per optimiser name.

A run's key names its optimiser; the fingerprint says which code that name meant. It is
the SHA-256 of the source files that define the optimiser:

- a built-in (a name of :data:`more.OPTIMIZERS`): every ``.py`` file of the ``more``
  package, the library every built-in is made of (and the suite's version beside it);
- a plug-in (``module:factory`` or an installed entry point): every ``.py`` file of the
  top-level package its module belongs to, or the module's one file when it is not in a
  package.

The sweep records the fingerprints of its optimisers in the folder's manifest and refuses
to resume or extend a folder whose runs of a name were made by other code, unless that
name is rerun (``reach run ... --rerun NAME``): its runs are replaced, the others kept.
A fingerprint is computed in a worker (:func:`code_fingerprints` is an engine call), since
nothing of a plug-in runs in the driver.
"""

from __future__ import annotations

import hashlib
import importlib
from pathlib import Path
from typing import Any

import more
import suite
from more import OPTIMIZERS
from more.registry.plugins import ENTRY_POINT_GROUP, entry_points


def _sources(module_name: str) -> tuple[str, list[Path]]:
    """(what the files are, in words; the files) for the code of ``module_name``."""
    top = importlib.import_module(module_name.split(".")[0])
    paths = list(getattr(top, "__path__", []) or [])
    if paths:
        files = sorted(f for p in paths for f in Path(p).rglob("*.py"))
        return f"the package {top.__name__!r} ({len(files)} files)", files
    origin = getattr(top, "__file__", None)
    if origin is None:
        return f"the module {top.__name__!r} (no source file)", []
    return f"the module file {Path(origin).name}", [Path(origin)]


def _digest(files: list[Path]) -> str:
    h = hashlib.sha256()
    for f in files:
        root = f.parents[1] if f.name == "__init__.py" else f.parent
        h.update(str(f.relative_to(root) if f.is_relative_to(root) else f.name).encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def code_fingerprint(name: str) -> dict[str, str]:
    """``{"what": ..., "sha256": ...}`` of the code of optimiser ``name``."""
    if name in OPTIMIZERS:
        files = sorted(Path(more.__file__).parent.rglob("*.py"))
        return {"what": f"the built-in optimisers (reach-bench {suite.__version__}, "
                        f"the more package)", "sha256": _digest(files)}
    points = entry_points()
    if ":" not in name and name in points:
        module = points[name].value.partition(":")[0]
        what, files = _sources(module)
        what = f"{what}, entry point {name!r} of {ENTRY_POINT_GROUP}"
    else:
        what, files = _sources(name.partition(":")[0])
    return {"what": what, "sha256": _digest(files)}


def code_fingerprints(names: list[str]) -> dict[str, dict[str, str]]:
    """:func:`code_fingerprint` of each of ``names`` (an engine call, in a worker)."""
    return {name: code_fingerprint(name) for name in names}


def changed_code(stored: dict[str, Any], new: dict[str, dict[str, str]]) -> list[str]:
    """The names whose fingerprint in ``new`` differs from the one ``stored`` records (a
    folder made before fingerprints were kept records none: nothing to compare)."""
    return [n for n, fp in new.items()
            if n in stored and stored[n].get("sha256") != fp["sha256"]]
