"""The documentation's pages as messages cite them: by the site's page title and a
``reach docs PAGE`` key, which works for an installed user as well as in a checkout
(``docs/<file>`` exists only in a checkout; :mod:`suite.cli.docs`)."""

from __future__ import annotations

from pathlib import Path

# key -> (the page's title in the site's navigation, or the start of its heading where the
# navigation lists the file alone; its file under docs/)
PAGES: dict[str, tuple[str, str]] = {
    "protocol": ("The v1 protocol", "protocol.md"),
    "instances": ("Instances", "instances.md"),
    "optimizers": ("The optimisers", "optimizers.md"),
    "own-optimizer": ("Add your own optimiser", "howto/own-optimizer.md"),
    "v1-board": ("Place your optimiser on the v1 board", "howto/v1-board.md"),
    "contribute-archive": ("Publish your runs as an archive", "howto/contribute-archive.md"),
    "resume": ("Resume a sweep", "howto/resume.md"),
    "export": ("Export the results", "howto/export.md"),
    "ray": ("Run on a Ray cluster", "howto/ray.md"),
    "cli": ("CLI", "reference/cli.md"),
    "bench-scaling": ("reach bench scaling: cost of every optimiser against the dimension",
                      "results/bench-scaling.md"),
    "heldout-structured": ("Held-out boards at d = 25, 50 and 100",
                           "results/heldout-structured.md"),
    "field-baselines": ("The field's contestants", "results/field-baselines.md"),
}
DOCS_DIR = Path(__file__).resolve().parents[1] / "docs"  # present in a checkout only


def cite(key: str) -> str:
    """How a message names a page: ``the docs page 'The v1 protocol': reach docs protocol``."""
    title, _ = PAGES[key]
    return f"the docs page '{title}': reach docs {key}"


def page_file(key: str) -> Path | None:
    """The page's markdown file where the docs folder is around (a checkout), else None."""
    path = DOCS_DIR / PAGES[key][1]
    return path if path.is_file() else None
