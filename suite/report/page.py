"""The report page of a results folder: ``DIR/index.html``, one page to open in a browser.

It holds the manifest and leaderboards (:mod:`suite.report.leaderboard`), the plots in
``DIR/plots/`` and the renders in ``DIR/renders/`` (per task the sheet, the overlay of each
optimiser's best run, its videos where they were rendered), linked by relative paths and
with no script, style sheet or font from the network: the folder can be copied, zipped or
served as it is.
"""

from __future__ import annotations

import html
from pathlib import Path

from suite.files import write_whole
from suite.report.leaderboard import compute_leaderboard, format_html_fragment
from suite.runner.store import ResultsStore

PAGE_FILE = "index.html"

STYLE = """
body { font-family: sans-serif; max-width: 1200px; margin: 1em auto; padding: 0 1em; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 2px 6px; text-align: right; }
td:nth-child(2), th:nth-child(2) { text-align: left; }
img.plot { max-width: 100%; }
figure { display: inline-block; margin: 0.3em; vertical-align: top; }
figure img, figure video { width: 300px; }
figcaption { font-size: 0.8em; text-align: center; }
"""


def _rel(path: Path, root: Path) -> str:
    return html.escape(path.relative_to(root).as_posix(), quote=True)


def _figure(path: Path, root: Path, caption: str) -> str:
    src = _rel(path, root)
    if path.suffix == ".mp4":
        media = f"<video src='{src}' controls muted loop></video>"
    else:
        media = f"<a href='{src}'><img src='{src}' alt='{html.escape(caption)}'></a>"
    return f"<figure>{media}<figcaption>{html.escape(caption)}</figcaption></figure>"


def render_sections(out_dir: Path) -> list[str]:
    """Per task with renders: its sheet, then each optimiser's overlay and videos."""
    renders = out_dir / "renders"
    if not renders.is_dir():
        return []
    sections = []
    for sheet in sorted(renders.glob("*_sheet.png")):
        task = sheet.name[: -len("_sheet.png")]
        items = [f"<h3>{html.escape(task)}</h3>",
                 f"<p><a href='{_rel(sheet, out_dir)}'><img class='plot' "
                 f"src='{_rel(sheet, out_dir)}' alt='{html.escape(task)} sheet'></a></p>"]
        for overlay in sorted(renders.glob(f"{task}_*_overlay.png")):
            stem = overlay.name[: -len("_overlay.png")]
            optimizer = stem[len(task) + 1:]
            items.append(_figure(overlay, out_dir, f"{optimizer}: best run"))
            for video in (renders / f"{stem}.mp4", renders / f"{stem}.gif"):
                if video.is_file():
                    items.append(_figure(video, out_dir, f"{optimizer}: {video.suffix[1:]}"))
        sections.append("\n".join(items))
    return sections


def report_html(store: ResultsStore, out_dir: str | Path) -> str:
    """The page's HTML for the results folder ``out_dir`` (whose store is ``store``)."""
    out_dir = Path(out_dir)
    board = compute_leaderboard(store)
    title = f"reach-bench: {board.manifest.get('config', out_dir.name)}"
    parts = ["<!doctype html>", "<html lang='en'><head><meta charset='utf-8'>",
             f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>",
             "<p>Files: <a href='leaderboard.md'>leaderboard.md</a>, "
             "<a href='results.sqlite'>results.sqlite</a></p>",
             "<h2>Leaderboards</h2>", format_html_fragment(board)]
    plots = sorted((out_dir / "plots").glob("*.png")) if (out_dir / "plots").is_dir() else []
    if plots:
        parts.append("<h2>Plots</h2>")
        parts += [f"<p><img class='plot' src='{_rel(p, out_dir)}' alt='{html.escape(p.stem)}'>"
                  "</p>" for p in plots]
    sections = render_sections(out_dir)
    if sections:
        parts.append("<h2>Learned movements (best run of each optimiser)</h2>")
        parts += sections
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_report_page(store: ResultsStore, out_dir: str | Path, argument: str = "") -> Path:
    """Write ``out_dir/index.html`` (whole or not at all) and return its path; an I/O error
    is one line naming ``argument`` (the flag that gave ``out_dir``)."""
    out_dir = Path(out_dir)
    return write_whole(out_dir / PAGE_FILE, report_html(store, out_dir), argument)
