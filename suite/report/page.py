"""The report page of a results folder: ``DIR/index.html``, one page to open in a browser.

Its header names every optimiser (on a board merged with archives: yours first, in bold, then
each archive's) and the instances each board ran; then the manifest, the notices on
machines, versions and physics, and the leaderboards (:mod:`suite.report.leaderboard`;
your rows bold), the plots in
``DIR/plots/`` and the renders in ``DIR/renders/`` (per task the sheet, the overlay of each
optimiser's best run, its videos where they were rendered), linked by relative paths and
with no script, style sheet or font from the network: the folder can be copied, zipped or
served as it is.
"""

from __future__ import annotations

import html
import os
from pathlib import Path

from suite.files import write_whole
from suite.report.leaderboard import Leaderboard, compact_range, compute_leaderboard
from suite.report.tables import format_html_fragment
from suite.runner.store import Store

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
tr.yours td { font-weight: bold; background: #fff3c4; }
p.warning { background: #fde2e2; border-left: 4px solid #c0392b; padding: 0.4em 0.8em; }
p.note { background: #e3f0e3; border-left: 4px solid #2e7d32; padding: 0.4em 0.8em; }
p.small { font-size: 0.8em; color: #444; }
details { margin: 0 0 1em; font-size: 0.9em; }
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


def _names(labels: list[str]) -> str:
    return ", ".join(html.escape(lab) for lab in labels) or "none"


def header_items(board: Leaderboard, store_path: Path) -> list[str]:
    """The page's header as list items: every optimiser (yours first, then each archive's
    with its mark) and the instances, seeds and budget each board ran."""
    labels = sorted({e.label for b in board.boards for e in b.entries})
    items = []
    refs = board.manifest.get("references", [])
    if refs:
        items.append(f"<li><strong>Your optimisers</strong> (this folder, "
                     f"{html.escape(store_path.parent.name)}; bold rows, thick lines): "
                     f"<strong>{_names(sorted(board.yours))}</strong></li>")
        for ref in refs:
            source = ref["mark"][1:-1]
            theirs = sorted({e.name for b in board.boards for e in b.entries
                             if e.source == source})
            kind = (f"the archive contributed as {ref['contributed']!r}" if ref.get("contributed")
                    else f"the reference archive of {ref['protocol']}")
            items.append(f"<li>From {html.escape(kind)} (marked {html.escape(ref['mark'])}, "
                         f"{len(theirs)}): {_names(theirs)}</li>")
    else:
        items.append(f"<li>Optimisers ({len(labels)}): {_names(labels)}</li>")
    items.append("<li>Boards: " + "; ".join(
        html.escape(f"{b.task} (budget {b.budget:,}; instances {compact_range(b.instances)} x "
                    f"seeds {compact_range(b.seeds)})") for b in board.boards) + "</li>")
    return items


def _plot_order(path: Path) -> tuple[int, str]:
    return ({"ecdf": 0, "scaling": 1}.get(path.stem, 2), path.stem)


def report_html(store: Store, out_dir: str | Path, board: Leaderboard | None = None
                ) -> str:
    """The page's HTML for the results folder ``out_dir`` (whose store is ``store``), or for
    a merged board written to ``out_dir`` (``reach leaderboard --page``): its ``board``
    (computed from ``store`` if not given), the plots in ``out_dir/plots``, the renders in
    ``out_dir/renders``; links relative to ``out_dir``."""
    out_dir = Path(out_dir)
    board = board or compute_leaderboard(store)
    manifest = board.manifest
    where = store.path.parent.name
    title = (f"reach-bench: protocol {manifest['protocol']}, {where}" if manifest.get("protocol")
             else f"reach-bench: {manifest.get('config', where)}")
    results = Path(os.path.relpath(store.path, out_dir)).as_posix()
    parts = ["<!doctype html>", "<html lang='en'><head><meta charset='utf-8'>",
             f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>", "<ul>", *header_items(board, store.path), "</ul>",
             "<p>Files: <a href='leaderboard.md'>leaderboard.md</a>, "
             f"<a href='{html.escape(results, quote=True)}'>results.sqlite</a></p>",
             "<h2>Leaderboards</h2>", format_html_fragment(board)]
    plots = sorted((out_dir / "plots").glob("*.png"), key=_plot_order) if (
        out_dir / "plots").is_dir() else []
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


def write_report_page(store: Store, out_dir: str | Path, argument: str = "",
                      board: Leaderboard | None = None) -> Path:
    """Write ``out_dir/index.html`` (whole or not at all) and return its path; an I/O error
    is one line naming ``argument`` (the flag that gave ``out_dir``)."""
    out_dir = Path(out_dir)
    return write_whole(out_dir / PAGE_FILE, report_html(store, out_dir, board), argument)
