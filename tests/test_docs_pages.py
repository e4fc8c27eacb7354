"""The pages that messages cite (suite/docs_pages.py) exist, sit in the site's navigation
under the title the message gives, and ``reach docs`` prints them."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from suite.cli import main
from suite.docs_pages import PAGES, cite

ROOT = Path(__file__).resolve().parents[1]


def test_every_cited_page_is_in_the_site_under_its_title():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    for key, (title, path) in PAGES.items():
        page = ROOT / "docs" / path
        assert page.is_file(), path
        heading = page.read_text(encoding="utf-8").splitlines()[0].lstrip("# ").replace("`", "")
        listed = re.search(rf"^\s*- (?:(.+): )?{re.escape(path)}$", nav, re.M)
        assert listed, f"{path} is not in the site's navigation"
        assert title == listed.group(1) or heading.startswith(title), (key, title, heading)
        assert cite(key) == f"the docs page '{title}': reach docs {key}"


def test_reach_docs_lists_and_prints_pages(capsys):
    assert main(["docs"]) == 0
    listing = capsys.readouterr().out.splitlines()
    assert len(listing) == len(PAGES) and listing[0].split()[0] == "protocol"
    assert main(["docs", "protocol"]) == 0
    assert capsys.readouterr().out == (ROOT / "docs" / "protocol.md").read_text(encoding="utf-8")
    assert main(["docs", "protocl"]) == 2
    assert "did you mean 'protocol'" in capsys.readouterr().err


def _message_strings(tree: ast.AST) -> list[ast.Constant]:
    """String constants of a module that are not docstrings."""
    docstrings = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and isinstance(
                body[0].value, ast.Constant):
            docstrings.add(id(body[0].value))
    return [n for n in ast.walk(tree) if isinstance(n, ast.Constant)
            and isinstance(n.value, str) and id(n) not in docstrings]


def test_no_message_cites_a_checkouts_path():
    """Messages name pages by ``cite`` (an installed user has no docs/ folder); docstrings,
    read in a checkout, may name files."""
    offenders = []
    for path in sorted((ROOT / "suite").rglob("*.py")):  # the CLI's and the runner's lines
        if path.name == "docs_pages.py":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        offenders += [f"{path.relative_to(ROOT)}:{n.lineno}: {n.value[:60]!r}"
                      for n in _message_strings(tree) if re.search(r"docs/[\w/-]+\.md", n.value)]
    assert offenders == []
