"""The report page: every link of ``DIR/index.html`` resolves inside the folder."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from suite.cli import main


class Links(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.tags: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.links += [v for k, v in attrs if k in ("src", "href") and v]


@pytest.mark.slow
def test_report_page_links_resolve_and_show_everything(tmp_path, capsys):
    out = tmp_path / "res"
    code = main(["run", "--tasks", "viapoint", "sphere-2", "--optimizers", "cmaes", "random",
                 "--seeds", "0", "--budget", "60", "--workers", "2", "--out", str(out)])
    assert code == 0
    page = out / "index.html"
    parser = Links()
    parser.feed(page.read_text())
    assert parser.links, "the page links its files"
    for link in parser.links:
        assert "://" not in link and not link.startswith("/"), f"not relative: {link}"
        assert (out / link).is_file(), f"broken link: {link}"
    linked = {Path(link).name for link in parser.links}
    assert {"ecdf.png", "viapoint.png", "sphere-2.png", "viapoint_sheet.png",
            "viapoint_cmaes_overlay.png", "viapoint_random_overlay.png"} <= linked
    assert sum(name.endswith(".mp4") for name in linked) == 1  # the best run's video
    assert "video" in parser.tags and "table" in parser.tags
    assert "script" not in parser.tags


def test_a_merged_page_marks_your_rows_names_everyone_and_links_from_anywhere(tmp_path,
                                                                           capsys):
    """``reach leaderboard DIR --reference v1 --page OUT`` with OUT outside DIR: your rows
    are marked, the header names every optimiser and the instances of each board, every
    link resolves from OUT, and a board whose runs keep no iterations has no plot."""
    from html import unescape

    from suite.runner.reference import ArchiveStore, reference_dir

    out = tmp_path / "mine"
    assert main(["run", "v1", "--tasks", "rosenbrock-8", "--optimizers", "random",
                 "--workers", "2", "--no-render", "--out", str(out)]) == 0
    page = tmp_path / "elsewhere" / "page"
    assert main(["leaderboard", str(out), "--reference", "v1", "--tasks", "rosenbrock-8",
                 "--versus", "cmaes", "--page", str(page)]) == 0
    capsys.readouterr()
    text = (page / "index.html").read_text(encoding="utf-8")
    parser = Links()
    parser.feed(text)
    for link in parser.links:
        assert (page / link).is_file(), f"broken link: {link}"
    assert "../../mine/results.sqlite" in parser.links
    yours = [line for line in text.splitlines() if line.startswith("<tr class='yours'>")]
    assert len(yours) == 1 and "<td>random</td>" in yours[0]  # one board: no pooled table
    archive = ArchiveStore(reference_dir("v1"))
    theirs = sorted({r.key.optimizer for r in archive.runs(task="rosenbrock-8")})
    header = unescape(re.sub(r"<[^>]+>", "", text.split("<h2>", 1)[0]))
    assert "Your optimisers (this folder, mine; bold rows, thick lines): random" in header
    assert f"(marked [ref v1], {len(theirs)}): {', '.join(theirs)}" in header
    assert "rosenbrock-8 (budget 10,000; instances 11-25 x seeds 0)" in header
    assert "vs cmaes (p, Holm)" in text
    assert "**random**" in (page / "leaderboard.md").read_text(encoding="utf-8")
    assert sorted(p.name for p in (page / "plots").glob("*.png")) == ["ecdf.png",
                                                                       "rosenbrock-8.png"]
    # the archive alone keeps no iterations: no learning curve, only the ECDF
    from suite.report.plots import write_plots

    assert [p.name for p in write_plots(archive, tmp_path / "plots", ["rosenbrock-8"])] == [
        "ecdf.png"]


def test_your_optimisers_come_first_thick_and_keep_their_style():
    from suite.report.plots import THICK, THIN, line_styles

    labels = [f"opt{i:02d} [ref v1]" for i in range(24)] + ["zeta", "alpha"]
    styles = line_styles(labels, yours={"zeta", "alpha"})
    assert list(styles)[:2] == ["alpha", "zeta"]  # yours first, in the legends too
    assert styles["alpha"]["color"] == "black" and styles["alpha"]["lw"] == THICK
    assert all(styles[lab]["lw"] == THIN for lab in labels[:24])
    others = [(styles[lab]["color"], styles[lab]["ls"]) for lab in labels[:24]]
    assert len(set(others)) == 24  # 20 colours, then the line style changes
    assert line_styles(labels, yours={"zeta", "alpha"}) == styles
