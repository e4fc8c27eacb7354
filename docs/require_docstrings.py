"""A griffe extension for the site's API reference: a public name that a page of the
reference renders without a docstring is a warning, which ``mkdocs build --strict``
turns into a failed build.

Loaded by mkdocstrings-python (``mkdocs.yml``, ``extensions``). The names checked are
those the pages render: every ``::: identifier`` of ``docs/``; for each, the object
itself, then its members as mkdocstrings lists them: a module's ``__all__`` when it has
one, else its public names but its submodules (each followed to where it is defined,
imports of this repository included); a class's own methods and nested classes. Names with a
leading underscore and attributes (constants, documented in their module's docstring)
are not checked. A method without a docstring that overrides one of a base class is
documented by the base's (as :func:`inspect.getdoc` reads it): by a base of this
repository that has one, or by a base defined elsewhere (dm_control's ``Task``,
gymnasium's ``Env``), whose documentation is its own.
"""

from __future__ import annotations

import re
from pathlib import Path

import griffe

logger = griffe.get_logger("require_docstrings")

DOCS = Path(__file__).resolve().parent
NO_METHODS = {"typing", "typing_extensions", "abc", "builtins", "object"}
IDENTIFIER = re.compile(r"^:::\s+([\w.]+)\s*$", re.M)


def rendered_identifiers(docs: Path = DOCS) -> set[str]:
    """The identifiers of every ``::: identifier`` line under ``docs``."""
    found = set()
    for page in docs.rglob("*.md"):
        found.update(IDENTIFIER.findall(page.read_text(encoding="utf-8")))
    return found


def resolved(obj: griffe.Object | griffe.Alias) -> griffe.Object | None:
    """``obj``, or the object an alias points at; None where it is defined outside this
    repository (numpy, ``__future__``, ...)."""
    if not obj.is_alias:
        return obj
    try:
        return obj.final_target
    except griffe.AliasResolutionError:
        return None


def inherits_docstring(obj: griffe.Object) -> bool:
    """Whether method ``obj`` overrides a documented method of a base class."""
    cls = obj.parent
    if not obj.is_function or cls is None or not cls.is_class:
        return False
    for base in cls.bases:
        try:
            resolved = cls.modules_collection.get_member(str(base.canonical_path))
        except (KeyError, ValueError, AttributeError):
            if str(base.canonical_path).split(".")[0] in NO_METHODS:
                continue  # Protocol, ABC, Generic: they document no method of ours
            return True  # a base defined outside this repository documents its own methods
        for klass in (resolved, *resolved.mro()):
            member = klass.members.get(obj.name)
            if member is not None and member.docstring:
                return True
    return False


class RequireDocstrings(griffe.Extension):
    """Warn about every rendered public module, class and function without a docstring."""

    def __init__(self) -> None:
        self.identifiers = rendered_identifiers()
        self.seen: set[str] = set()

    def on_package(self, *, pkg: griffe.Module, **kwargs: object) -> None:
        """Check the identifiers of ``pkg`` once the package is loaded."""
        for identifier in sorted(self.identifiers):
            if identifier == pkg.path or identifier.startswith(pkg.path + "."):
                try:
                    obj = pkg.modules_collection.get_member(identifier)
                except (KeyError, ValueError):
                    continue  # mkdocstrings itself reports an identifier it cannot find
                self._check(obj, members=True)

    def _check(self, obj: griffe.Object | griffe.Alias, members: bool) -> None:
        obj = resolved(obj)
        if obj is None:
            return
        if obj.path in self.seen or obj.is_attribute:
            return
        self.seen.add(obj.path)
        if not obj.docstring and not inherits_docstring(obj):
            logger.warning(f"{obj.relative_filepath}:{obj.lineno or 1}: "
                           f"{obj.path} has no docstring")
        if not members:
            return
        if obj.is_module and obj.exports is not None:
            for name in obj.exports:
                name = name if isinstance(name, str) else name.name
                if name in obj.members:
                    self._check(obj.members[name], members=True)
        elif obj.is_module or obj.is_class:
            for name, member in obj.members.items():
                if name.startswith("_") or (member.is_alias and obj.is_class):
                    continue  # a class's aliases are inherited members, not rendered
                target = resolved(member)
                if target is None or target.is_module:
                    continue  # defined elsewhere, or a module (submodules are not rendered)
                self._check(target, members=target.is_class)
