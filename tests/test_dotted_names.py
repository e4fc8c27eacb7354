"""Every dotted name of the project's packages that the docs, the README, a docstring or a
comment cites (``more.updates.dual.Dual``, ``suite.runner.physics``) resolves: a module to
import, then attributes; so a rename cannot leave a stale name behind. Names of code that
left the product are cited with their commit (``... at d60b6e2``) and not checked."""

from __future__ import annotations

import ast
import importlib
import io
import re
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("more", "suite", "dmp", "renders")
NAME = re.compile(r"(?<![\w./-])((?:more|suite|dmp|renders)(?:\.[A-Za-z_]\w*)+)")
FILE_SUFFIXES = (".py", ".md", ".toml", ".json", ".txt", ".npz", ".sh", ".xml", ".yml")
HISTORY = re.compile(r"\b(?:at|commit|history)\b[^.]*\b[0-9a-f]{7,40}\b")


def resolves(name: str) -> bool:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def _docstrings_and_comments(path: Path) -> list[tuple[int, str]]:
    source = path.read_text(encoding="utf-8")
    out = [(tok.start[0], tok.string) for tok in tokenize.generate_tokens(
        io.StringIO(source).readline) if tok.type == tokenize.COMMENT]
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and isinstance(
                body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            out += [(body[0].lineno + k, line)
                    for k, line in enumerate(body[0].value.value.splitlines())]
    return out


def cited_names() -> list[tuple[str, str]]:
    """(where, name) of every dotted project name cited in prose."""
    texts: list[tuple[str, int, str]] = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for n, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            texts.append((str(page.relative_to(ROOT)), n, line))
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            texts += [(str(path.relative_to(ROOT)), n, line)
                      for n, line in _docstrings_and_comments(path)]
    out = []
    for where, n, line in texts:
        if HISTORY.search(line):
            continue
        for m in NAME.finditer(line):
            name = m.group(1).rstrip(".")
            if not name.endswith(FILE_SUFFIXES):
                out.append((f"{where}:{n}", name))
    return out


def test_every_cited_dotted_name_resolves():
    names = cited_names()
    assert len(names) > 300  # the check reads what it should
    stale = [f"{where}: {name}" for where, name in names if not resolves(name)]
    assert stale == []
