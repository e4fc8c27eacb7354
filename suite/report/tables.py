"""The leaderboard as text: markdown (``leaderboard.md``), an HTML fragment (the report
page's) and full-precision CSV, from a computed :class:`~suite.report.leaderboard.
Leaderboard`; ``reach leaderboard`` prints one (:func:`leaderboard_of`).

The tables: per board the ranking (aRT with its interval, the rank-sum marks against the
next entry and, with ``--versus``, against a named one, the stragglers, best error and
return, CPU and wall time), the target ladder, and across boards the pooled ranking. On a
board merged with archives your optimisers' labels are marked (bold in markdown, a
``yours`` row in HTML); the manifest's lines, warnings and notes head every format.
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
from collections.abc import Collection
from datetime import UTC, datetime
from pathlib import Path

from suite.docs_pages import cite
from suite.errors import ReachError, unknown_name
from suite.files import write_whole
from suite.objectives.targets import TargetLadder
from suite.report.leaderboard import (
    Board,
    Leaderboard,
    check_selection,
    compact_range,
    compute_leaderboard,
    same_optimizer,
)
from suite.report.performance import CONFIDENCE, STRAGGLER_FACTOR
from suite.report.pooled import FAILURE_PENALTY
from suite.report.significance import ALPHA, significant
from suite.runner.store import Store, open_results

FORMATS = ("md", "html", "csv")
LEADERBOARD_FILE = "leaderboard.md"


def _num(x: float | None) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if math.isinf(x):
        return "inf"
    return f"{x:,.0f}" if abs(x) >= 100 or float(x).is_integer() else f"{x:.3g}"


def _err(x: float, lad: TargetLadder) -> str:
    if math.isinf(x) or math.isnan(x):
        return "inf" if math.isinf(x) else "-"
    if lad.unit == "m":
        return f"{x * 100:.3g} cm" if x >= 0.01 else f"{x * 1000:.3g} mm"
    return f"{x:.2e}"


def _interval(ci: tuple[float, float]) -> str:
    return "-" if math.isinf(ci[0]) else f"[{_num(ci[0])}, {_num(ci[1])}]"


def _p(p: float | None) -> str:
    if p is None:
        return "-"
    text = f"{p:.2g}" if p >= 1e-3 else "<0.001"
    return f"{text} *" if significant(p) else f"{text} not significant"


def _ms(seconds: float) -> str:
    return "-" if math.isnan(seconds) else f"{seconds * 1e3:.3g}"


def _seconds(seconds: float) -> str:
    return "inf" if math.isinf(seconds) else f"{seconds:.3g}"


def _marked(label: str, yours: Collection[str], mark: tuple[str, str]) -> str:
    return f"{mark[0]}{label}{mark[1]}" if label in yours else label


def ranking_rows(board: Board, versus: str | None = None, yours: Collection[str] = (),
                 mark: tuple[str, str] = ("**", "**")) -> tuple[list[str], list[list[str]]]:
    """Header and cells of a board's ranking table (with a column of ``versus``'s p; the
    labels of ``yours`` between ``mark``)."""
    lad, h = board.ladder, board.ladder.headline_index
    head = lad.label(lad.headline)
    header = ["rank", "optimizer", "runs", f"success ({head})", f"aRT ({head})",
              f"{CONFIDENCE:.0%} CI of aRT", "vs next (p)", f"beyond {STRAGGLER_FACTOR:g}x median",
              "best error median [IQR]", "best return median", "optimizer CPU ms/episode",
              f"wall s to {head} (aRT)"]
    rows = [[str(e.rank), _marked(e.label, yours, mark), str(e.runs), f"{e.hits[h]}/{e.runs}",
             _num(e.art[h]),
             _interval(e.art_interval), _p(e.p_next), str(e.stragglers),
             f"{_err(e.best_error[0], lad)} [{_err(e.best_error[1], lad)}, "
             f"{_err(e.best_error[2], lad)}]", f"{e.best_return[0]:.4g}",
             _ms(e.cpu_per_episode), _seconds(e.seconds_to_headline)]
            for e in board.entries]
    if versus is not None:  # the column after "vs next"
        header.insert(7, f"vs {versus} (p, Holm)")
        for e, row in zip(board.entries, rows, strict=True):
            row.insert(7, "baseline" if same_optimizer(e, versus) else _p(e.p_versus))
    return header, rows


def pooled_rows(board: Leaderboard, mark: tuple[str, str] = ("**", "**")
                ) -> tuple[list[str], list[list[str]]]:
    """Header and cells of the pooled ranking across the boards (your optimisers' labels
    between ``mark``)."""
    names = [b.name for b in board.boards if b.name not in board.pooled_left_out]
    header = ["rank", "optimizer", "score (geometric mean of aRT / best)", "boards solved",
              *(f"{n}" for n in names)]
    rows = []
    for e in board.pooled:
        cells = [str(e.rank) if e.rank else "-", _marked(e.label, board.yours, mark),
                 f"{e.score:.3g}" if math.isfinite(e.score) else "not ranked",
                 f"{e.boards_solved}/{len(names)}"]
        cells += [f"{e.ratios[n]:.3g}" if n in e.ratios else "not run" for n in names]
        rows.append(cells)
    return header, rows


def _significance_note(n_boards: int, versus: str | None = None) -> str:
    text = (f"vs next: two-sided rank-sum test on the runtimes to the headline target against "
            f"the next rank (runs that missed it rank last, by best error), Bonferroni-corrected "
            f"over the {n_boards} boards; * p < {ALPHA:g}, else not significant.")
    if versus is not None:
        text += (f" vs {versus}: the same test against {versus} on this board, Holm-corrected "
                 f"over every optimiser's comparison with it on the {n_boards} boards.")
    return text


def _pooled_note(board: Leaderboard) -> str:
    left = (f" Left out (nobody reached the headline target): {', '.join(board.pooled_left_out)}."
            if board.pooled_left_out else "")
    return (f"Per board, aRT at the headline target divided by the board's best; an optimiser "
            f"that never reached it counts as {FAILURE_PENALTY:g} budgets. Score: the geometric "
            f"mean over the boards (1 = best on every board); unranked: not run on every "
            f"board.{left}")


def ladder_rows(board: Board, bold: tuple[str, str] = ("**", "**")
                ) -> tuple[list[str], list[list[str]]]:
    """Header and cells of a board's target-ladder table: aRT (successes) per target."""
    lad = board.ladder
    header = ["optimizer"] + [
        f"{bold[0]}{lad.label(t)}{bold[1]}" if t == lad.headline else lad.label(t)
        for t in lad.targets
    ]
    rows = [[e.label] + [f"{_num(a)} ({k}/{e.runs})" for a, k in zip(e.art, e.hits,
                                                                      strict=True)]
            for e in board.entries]
    return header, rows


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    align = ["---" if c == "optimizer" else "---:" for c in header]
    return ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|",
            *("| " + " | ".join(r) + " |" for r in rows)]


def manifest_lines(manifest: dict) -> list[str]:
    """The manifest as short lines: configuration, command, versions, date."""
    if not manifest:
        return ["(no manifest: results written by an older reach)"]
    versions = manifest.get("versions", {})
    created = datetime.fromtimestamp(manifest.get("created", 0), UTC).strftime("%Y-%m-%d %H:%M")
    lines = [f"configuration: {manifest.get('config')} ({len(manifest.get('runs', []))} runs)"
             + (f" - {manifest['description']}" if manifest.get("description") else "")]
    if manifest.get("protocol"):
        lines.append(f"protocol: {manifest['protocol']} ({cite('protocol')})")
    if manifest.get("command"):
        lines.append(f"command: `{manifest['command']}`")
    sweeps = manifest.get("sweeps", [])
    if len(sweeps) > 1:
        lines.append(f"filled by {len(sweeps)} sweeps; the latest: `{sweeps[-1].get('command')}`")
    lines.append("versions: " + ", ".join(f"{k} {v}" for k, v in sorted(versions.items())))
    host = manifest.get("machine")
    if host:
        lines.append(f"machine: {host.get('cpu')} ({host.get('architecture')}, "
                     f"{host.get('cores')} cores), BLAS {host.get('blas')}; numbers repeat bit "
                     "for bit on one machine, not across CPUs")
    lines.append(f"created: {created} UTC")
    for ref in manifest.get("references", []):
        host = ref.get("machine", {})
        kind = (f"the archive contributed as {ref['contributed']!r}" if ref.get("contributed")
                else f"the protocol {ref['protocol']} archive")
        lines.append(f"reference: rows marked {ref['mark']} are {ref['runs']} runs of {kind} "
                     f"({ref['path']}; commit {ref.get('commit')}, {host.get('cpu')}, BLAS "
                     f"{host.get('blas')}; {ref['missing']} cells missing, listed in its "
                     "manifest.json); they have no learning curves (an archive keeps no "
                     "iterations)")
    return lines


def format_markdown(board: Leaderboard) -> str:
    """The leaderboard as the markdown of ``leaderboard.md`` (boards, ladders, pooled)."""
    lines = ["# Leaderboard", ""]
    lines += [f"- {line}" for line in manifest_lines(board.manifest)] + [""]
    lines += [f"> **Warning.** {text}\n" for text in board.manifest.get("warnings", [])]
    lines += [f"> **Note.** {text}\n" for text in board.manifest.get("notes", [])]
    if not board.boards:
        lines.append("No finished runs yet.")
    for b in board.boards:
        lad = b.ladder
        lines += [f"## {b.title}", "",
                  f"Target: {lad.describe()}. Ranked by aRT at {lad.label(lad.headline)} "
                  "(episodes spent over all runs / successes; interval: bootstrap of "
                  "simulated restarts); ties broken at the hardest target anyone reached.", ""]
        lines += _md_table(*ranking_rows(b, board.versus, board.yours)) + [""]
        lines += [_significance_note(len(board.boards), board.versus), ""]
        lines += [f"Target ladder ({lad.measure}): aRT (runs that reached it)", ""]
        lines += _md_table(*ladder_rows(b)) + [""]
    if len(board.boards) > 1 and board.pooled:
        lines += ["## Pooled ranking across the boards", "", _pooled_note(board), ""]
        lines += _md_table(*pooled_rows(board)) + [""]
    if board.note:
        lines += [f"_{board.note}_", ""]
    return "\n".join(lines)


YOURS_MARK = ("\x00", "")  # a label of yours in the HTML tables: its row is marked


def _html_table(header: list[str], rows: list[list[str]]) -> str:
    """A table; a row whose cell starts with YOURS_MARK[0] gets ``class='yours'``."""
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in header) + "</tr>"]
    for r in rows:
        yours = any(c.startswith(YOURS_MARK[0]) for c in r)
        cells = "".join(f"<td>{html.escape(c.removeprefix(YOURS_MARK[0]))}</td>" for c in r)
        out.append(f"<tr class='yours'>{cells}</tr>" if yours else f"<tr>{cells}</tr>")
    return "\n".join(out + ["</table>"])


def format_html_fragment(board: Leaderboard) -> str:
    """The boards as HTML (no page around them), for the report page."""
    out = ["<ul>" + "".join(f"<li>{html.escape(x)}</li>"
                            for x in manifest_lines(board.manifest)) + "</ul>"]
    out += [f"<p class='warning'><strong>Warning.</strong> {html.escape(text)}</p>"
            for text in board.manifest.get("warnings", [])]
    out += [f"<p class='note'><strong>Note.</strong> {html.escape(text)}</p>"
            for text in board.manifest.get("notes", [])]
    for b in board.boards:
        lad = b.ladder
        out.append(f"<h2>{html.escape(b.title)}</h2><p>Target: {html.escape(lad.describe())}"
                   f"; ranked by aRT at {html.escape(lad.label(lad.headline))}.</p>")
        out.append(_html_table(*ranking_rows(b, board.versus, board.yours, YOURS_MARK)))
        out.append(f"<p class='small'>"
                   f"{html.escape(_significance_note(len(board.boards), board.versus))}</p>")
        out.append(f"<details><summary>Target ladder ({html.escape(lad.measure)}): aRT (runs "
                   "that reached it)</summary>")
        out.append(_html_table(*ladder_rows(b, bold=("", " (headline)"))) + "</details>")
    if len(board.boards) > 1 and board.pooled:
        out.append(f"<h2>Pooled ranking across the boards</h2><p>"
                   f"{html.escape(_pooled_note(board))}</p>")
        out.append(_html_table(*pooled_rows(board, YOURS_MARK)))
    if board.note:
        out.append(f"<p><em>{html.escape(board.note)}</em></p>")
    return "\n".join(out)


def format_html(board: Leaderboard) -> str:
    """The leaderboard as a stand-alone HTML page (``reach leaderboard --format html``)."""
    return ("<!doctype html>\n<html><head><meta charset='utf-8'><title>Leaderboard</title>"
            "</head><body>\n<h1>Leaderboard</h1>\n" + format_html_fragment(board)
            + "\n</body></html>\n")


CSV_COLUMNS = ("task", "objective_options", "budget", "rank", "optimizer", "options", "runs",
               "target", "headline", "successes", "aRT", "aRT_ci_low", "aRT_ci_high",
               "stragglers", "best_error_median", "best_error_q1", "best_error_q3",
               "best_return_median", "p_vs_next", "cpu_seconds_per_episode",
               "wall_seconds_to_headline", "instances", "seeds", "pooled_rank", "pooled_score",
               "source")


def format_csv(board: Leaderboard) -> str:
    """Full-precision numbers (``repr`` of floats), one row per entry and target."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    pooled = {e.label: e for e in board.pooled}
    for b in board.boards:
        for e in b.entries:
            p = pooled.get(e.label)
            for k, t in enumerate(b.ladder.targets):
                headline = t == b.ladder.headline
                ci = e.art_interval if headline else ("", "")
                late = e.stragglers if headline else ""
                w.writerow([b.task, json.dumps(b.objective_options, sort_keys=True), b.budget,
                            e.rank, e.optimizer, json.dumps(e.options, sort_keys=True), e.runs,
                            repr(t), int(headline), e.hits[k], repr(e.art[k]),
                            *(repr(c) if c != "" else "" for c in ci), late,
                            *map(repr, e.best_error), repr(e.best_return[0]),
                            repr(e.p_next) if headline and e.p_next is not None else "",
                            repr(e.cpu_per_episode), repr(e.seconds_to_headline),
                            compact_range(b.instances), compact_range(b.seeds),
                            p.rank if p and p.rank else "", repr(p.score) if p else "",
                            e.source])
    return buf.getvalue()


def format_leaderboard(board: Leaderboard, fmt: str = "md") -> str:
    """The leaderboard as ``md``, ``html`` or ``csv`` text."""
    if fmt not in FORMATS:
        raise unknown_name("format", str(fmt), FORMATS)
    return {"md": format_markdown, "html": format_html, "csv": format_csv}[fmt](board)


def write_leaderboard(store: Store, out_dir: str | Path, argument: str = "") -> Path:
    """Write ``out_dir/leaderboard.md`` (whole or not at all) and return its path; an I/O
    error is one line naming ``argument`` (the flag that gave ``out_dir``)."""
    return write_whole(Path(out_dir) / LEADERBOARD_FILE,
                       format_markdown(compute_leaderboard(store)), argument)


def leaderboard_of(out_dir: str | Path, fmt: str = "md", instance: int | None = None,
                   where: str = "instance", tasks: Collection[str] | None = None,
                   versus: str | None = None) -> str:
    """The leaderboard text of results folder ``out_dir`` (of one ``instance`` if given; an
    instance the folder holds no run of is refused, naming ``where`` and those it holds;
    ``tasks`` and ``versus`` as :func:`compute_leaderboard` takes them)."""
    if fmt not in FORMATS:
        raise unknown_name("format", str(fmt), FORMATS)
    with open_results(out_dir) as store:
        if instance is not None:
            held = sorted({row.key.instance for row in store.runs()})
            if int(instance) not in held:
                holds = f"instances {compact_range(held)}" if held else "no runs yet"
                raise ReachError(f"{where} {instance}: {out_dir} has no runs of instance "
                                 f"{instance} (it holds {holds})")
        check_selection(store, str(out_dir), tasks, versus)
        return format_leaderboard(compute_leaderboard(store, instance, tasks, versus), fmt)
