"""A griffe extension for the site's API reference: the docstrings' Sphinx roles as code.

The docstrings cross-reference with Sphinx's roles (``:class:`more.core.MORE```,
``:func:`~suite.runner.loop.iterate```), which markdown would print as they are; this
extension rewrites each as inline code of the name (``~`` keeps its last part, as Sphinx
shows it). Loaded by mkdocstrings-python (``mkdocs.yml``, ``extensions``).
"""

from __future__ import annotations

import re

import griffe

ROLE = re.compile(r":(?:py:)?(?:class|func|mod|data|meth|attr|exc|obj|const):`(~?)([^`]+)`")


def plain(text: str) -> str:
    """``text`` with every Sphinx role written as inline code of its target."""
    return ROLE.sub(lambda m: f"`{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}`",
                    text)


class SphinxRolesAsCode(griffe.Extension):
    """Rewrite the roles of every docstring of a loaded package."""

    def on_package(self, *, pkg: griffe.Module, **kwargs: object) -> None:
        """Walk ``pkg`` and rewrite its docstrings."""
        self._walk(pkg)

    def _walk(self, obj: griffe.Object) -> None:
        if obj.docstring:
            obj.docstring.value = plain(obj.docstring.value)
        for member in obj.members.values():
            if not member.is_alias:
                self._walk(member)
