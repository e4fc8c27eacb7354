"""The report page: every link of ``DIR/index.html`` resolves inside the folder."""

from __future__ import annotations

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
