"""``reach docs [PAGE]``: the documentation's pages (:mod:`suite.docs_pages`), by the keys
that messages cite.

Without PAGE it lists every page with its title; with PAGE it prints the page's markdown
where the docs folder is around (a checkout, or an editable install of one), and where it
is not (a wheel) the page's title and file in the source repository, and how to build
the site there.
"""

from __future__ import annotations

import argparse

from suite.docs_pages import PAGES, page_file
from suite.errors import unknown_name


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``reach docs``."""
    parser.add_argument("page", nargs="?", metavar="PAGE",
                        help=f"a page: {', '.join(PAGES)} (default: list them)")


def run(args: argparse.Namespace) -> int:
    """List the pages, or print one."""
    if args.page is None:
        width = max(map(len, PAGES))
        for key, (title, path) in PAGES.items():
            print(f"{key:<{width}}  {title} (docs/{path})")
        return 0
    if args.page not in PAGES:
        raise unknown_name("docs page", args.page, PAGES)
    title, path = PAGES[args.page]
    found = page_file(args.page)
    if found is None:
        print(f"{title}: docs/{path} in the source repository of reach-bench (this "
              "installation has no docs folder); in a checkout, `mkdocs build` makes the "
              "site (pip install -e \".[docs]\")")
        return 0
    print(found.read_text(encoding="utf-8"), end="")
    return 0
