"""The user docs hold together: every relative link resolves, and the paths readers need
are short.

Links are read with the markdown grammar's inline form ``[text](target)`` and
``![alt](target)`` (code spans and fenced blocks skipped); a target may carry a
``#fragment``, which must be a heading of the target page (GitHub's anchors). Paths of
the repository written as code (``docs/...``, ``scripts/...``) must exist too: the
README and the lab notebook cite files that way.
"""

from __future__ import annotations

import re
from collections import deque
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
CODE = re.compile(r"`[^`\n]+`")
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REPO_PATH = re.compile(r"`((?:docs|scripts|suite|more|dmp|renders|models|tests)/[^`\s*<>]+"
                       r"\.(?:md|toml|py|xml|png|npy|sh))`")


def _prose(text: str) -> str:
    """The text without fenced code blocks (links there are examples, not links)."""
    return FENCE.sub("", text)


def links(page: Path) -> list[str]:
    """The link targets of ``page``, code spans inside link texts included."""
    return LINK.findall(_prose(page.read_text(encoding="utf-8")))


def anchors(page: Path) -> set[str]:
    """GitHub's anchors of the headings of ``page``."""
    out = set()
    for line in _prose(page.read_text(encoding="utf-8")).splitlines():
        if m := re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line):
            slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
            out.add(slug)
    return out


def resolve(page: Path, target: str) -> tuple[Path, str] | None:
    """The file and fragment a relative link of ``page`` points at (None: not relative)."""
    if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
        return None
    path, _, fragment = target.partition("#")
    file = (page.parent / unquote(path)).resolve() if path else page
    return file, fragment


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    bad = []
    for target in links(page):
        where = resolve(page, target)
        if where is None:
            continue
        file, fragment = where
        if not file.exists():
            bad.append(f"{target}: no such file")
        elif fragment and file.suffix == ".md" and fragment not in anchors(file):
            bad.append(f"{target}: no heading #{fragment} in {file.relative_to(ROOT)}")
    assert not bad, f"{page.relative_to(ROOT)}: {bad}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_cited_repository_paths_exist(page):
    text = _prose(page.read_text(encoding="utf-8"))
    missing = sorted({p for p in REPO_PATH.findall(text) if not (ROOT / p).exists()})
    assert not missing, f"{page.relative_to(ROOT)} cites missing files: {missing}"


def test_every_doc_page_is_reachable_from_the_readme():
    depth = clicks_from_readme()
    unreached = [str(p.relative_to(ROOT)) for p in PAGES if p not in depth]
    assert not unreached, unreached


def clicks_from_readme() -> dict[Path, int]:
    """Each page reachable from the README by links, with the fewest clicks to it."""
    start = ROOT / "README.md"
    depth = {start: 0}
    todo = deque([start])
    while todo:
        page = todo.popleft()
        for target in links(page):
            where = resolve(page, target)
            if where and where[0].suffix == ".md" and where[0].exists() \
                    and where[0] not in depth:
                depth[where[0]] = depth[page] + 1
                todo.append(where[0])
    return depth


@pytest.mark.parametrize("page", ["docs/howto/ray.md", "docs/howto/own-optimizer.md",
                                  "docs/howto/sweep.md", "docs/index.md"])
def test_readers_path_is_at_most_two_clicks(page):
    assert clicks_from_readme().get(ROOT / page, 99) <= 2


def test_cli_reference_documents_every_flag():
    from suite.cli import COMMANDS, build_parser

    text = (ROOT / "docs" / "reference" / "cli.md").read_text(encoding="utf-8")
    missing = []
    for command in COMMANDS:
        parser = build_parser(command)
        sub = next(a for a in parser._actions if a.dest == "command").choices[command]
        if f"## `reach {command}" not in text:
            missing.append(f"section reach {command}")
        for action in sub._actions:
            for flag in action.option_strings:
                if flag not in ("-h", "--help") and f"`{flag}" not in text:
                    missing.append(f"reach {command} {flag}")
    assert not missing, missing


# -- the front page and stale claims ------------------------------------------------------
README = ROOT / "README.md"
README_COMMANDS = (  # CI (.ci/run) and the developers' guide run these lines as they are
    "bash scripts/setup.sh && .venv/bin/reach run quick --out results/quick",
    "bash scripts/setup.sh && .venv/bin/python -m pytest",
)
TABLE_START = "<!-- optimizers: generated from more.OPTIMIZERS, kept so by tests/test_docs.py -->"
TABLE_END = "<!-- /optimizers -->"
# What users read as the product's present state (lab and results pages are dated history).
CURRENT_PAGES = [README, ROOT / "docs" / "index.md", ROOT / "docs" / "optimizers.md",
                 *sorted((ROOT / "docs" / "howto").glob("*.md")),
                 *sorted((ROOT / "docs" / "reference").rglob("*.md"))]
SOURCES = sorted(p for pkg in ("more", "suite", "dmp", "renders", "scripts", "tests")
                 for p in (ROOT / pkg).rglob("*.py"))
# Claims that were true once; each pattern with what replaced it.
STALE = {
    r"four surrogates": "MORE has more variants than four surrogates (more.OPTIMIZERS)",
    r"validity_gain`?,? (?:is )?off by default": "validity_gain was removed (issue 21)",
    r"docs/plugins\.md": "the plug-in how-to is docs/howto/own-optimizer.md",
    r"(?<![\w/])shared/": "shared/ lies outside the repository: cite a page of docs/",
}
OPTIMIZER_NAME = re.compile(r"`((?:more|cas|lq)-[a-z0-9-]+|cmaes|bobyqa|ngopt)`")


def optimizer_table() -> str:
    """The README's table of the built-in optimisers, as the registry has them."""
    from more import OPTIMIZERS

    rows = [f"| `{name}` | {spec.description} |" for name, spec in OPTIMIZERS.items()]
    return "\n".join([TABLE_START, "| name | what it is |", "|---|---|", *rows, TABLE_END])


def test_readme_keeps_the_two_commands():
    text = README.read_text(encoding="utf-8")
    assert all(command in text.splitlines() for command in README_COMMANDS)


def test_readme_optimizer_table_is_the_registry():
    text = README.read_text(encoding="utf-8")
    start, end = text.find(TABLE_START), text.find(TABLE_END)
    assert 0 <= start < end, f"README: no table between {TABLE_START!r} and {TABLE_END!r}"
    table = text[start:end + len(TABLE_END)]
    assert table == optimizer_table(), "README's optimiser table; paste:\n" + optimizer_table()


@pytest.mark.parametrize("page", CURRENT_PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_current_pages_name_only_registered_optimizers(page):
    from more import OPTIMIZERS

    names = set(OPTIMIZER_NAME.findall(_prose(page.read_text(encoding="utf-8"))))
    gone = sorted(n for n in names if n not in OPTIMIZERS)
    assert not gone, f"{page.relative_to(ROOT)} names unregistered optimisers: {gone}"


def test_no_stale_claim():
    found = []
    for path in [*CURRENT_PAGES, *SOURCES]:
        if path == Path(__file__).resolve():
            continue  # this file spells the patterns out
        text = path.read_text(encoding="utf-8")
        found += [f"{path.relative_to(ROOT)}: {m.group(0)!r}: {why}"
                  for pattern, why in STALE.items() for m in re.finditer(pattern, text)]
    assert not found, found


def test_paths_cited_in_code_exist():
    missing = sorted({f"{source.relative_to(ROOT)}: {p}" for source in SOURCES
                      for p in REPO_PATH.findall(source.read_text(encoding="utf-8"))
                      if not (ROOT / p).exists()})
    assert not missing, missing


def test_no_page_names_a_machines_paths():
    """Commands and files in the docs are the repository's or a results folder's, never a
    path of the machine a session ran on (``/tmp``, ``/work``, a home folder)."""
    machine = re.compile(r"(?<![\w.])/(?:tmp|work|root|home)/")
    found = [f"{p.relative_to(ROOT)}:{n}" for p in PAGES
             for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             if machine.search(line)]
    assert found == []


def _documented_options() -> set[str]:
    """The option names of the optimisers page's 'Options' table (its first column)."""
    text = (ROOT / "docs" / "optimizers.md").read_text(encoding="utf-8")
    section = text.split("\n## Options\n", 1)[1].split("\n## ", 1)[0]
    firsts = [line.split("|")[1] for line in section.splitlines() if line.startswith("| `")]
    return {name for cell in firsts for name in re.findall(r"`([a-z_]+)`", cell)}


def test_every_option_of_every_built_in_is_documented_on_the_optimizers_page():
    from more.registry import optimizer_names, resolve

    options = {o for name in optimizer_names() for o in resolve(name).options}
    documented = _documented_options()
    assert not options - documented, f"not on docs/optimizers.md: {options - documented}"
    assert not documented - options, f"gone, still on docs/optimizers.md: {documented - options}"
    assert len(options) <= 40  # issue 40: the option names of the built-ins
