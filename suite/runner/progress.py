"""Progress of a sweep: tqdm bars in a terminal, plain periodic lines otherwise.

In a terminal: one bar for the sweep (runs) and one per run in flight (episodes). When
stderr is not a terminal (logs, CI): a line per finished run and, every
``interval`` seconds, a line with the runs in flight.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from tqdm import tqdm

from suite.runner.records import RunSummary


def _summary_text(summary: RunSummary) -> str:
    if summary.status != "finished":
        return f"FAILED: {summary.error}"
    best = "-" if summary.best_return is None else f"{summary.best_return:.6g}"
    error = ("" if summary.best_error is None or summary.best_error == float("inf")
             else f", best error {summary.best_error:.3g}")
    solved = f", target at episode {summary.solved_at}" if summary.solved_at else ""
    secs = f" in {summary.time_total:.2f} s" if summary.time_total is not None else ""
    return f"{summary.episodes} episodes, best {best}{error}{solved} ({summary.stop_reason}){secs}"


class Progress:
    """Reports the runs of a sweep to ``stream`` (default stderr)."""

    def __init__(
        self,
        total: int,
        skipped: int = 0,
        stream: TextIO | None = None,
        enabled: bool = True,
        interval: float = 10.0,
        terminal: bool | None = None,
    ) -> None:
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.total, self.done = total, skipped
        self.terminal = self.stream.isatty() if terminal is None else terminal
        self.interval = interval
        self._last_line = time.monotonic()
        self._runs: dict[int, list] = {}  # token -> [label, budget, episodes, bar or None]
        self._free: list[int] = []
        self._sweep_bar = None
        if self.enabled and self.terminal:
            self._tqdm = tqdm
            self._sweep_bar = tqdm(total=total, initial=skipped, desc="sweep", unit="run",
                                   position=0, file=self.stream, dynamic_ncols=True)
        elif self.enabled and skipped:
            self._print(f"[{self.done}/{self.total}] {skipped} runs already finished, skipped")

    def _print(self, line: str) -> None:
        try:
            print(line, file=self.stream, flush=True)
        except OSError:  # stderr closed (`reach run 2>&1 | head`): the sweep goes on, quietly
            self.enabled = False

    def _write(self, line: str) -> None:
        try:
            self._sweep_bar.write(line, file=self.stream)
        except OSError:
            self.enabled = False

    def started(self, token: int, label: str, budget: int) -> None:
        bar = None
        if self._sweep_bar is not None:
            position = self._free.pop(0) if self._free else len(self._runs) + 1
            bar = self._tqdm(total=budget, desc=label, unit="ep", position=position,
                             leave=False, file=self.stream, dynamic_ncols=True)
        self._runs[token] = [label, budget, 0, bar]

    def advance(self, token: int, episodes: int) -> None:
        run = self._runs.get(token)
        if run is None:
            return
        if run[3] is not None:
            run[3].update(episodes - run[2])
        run[2] = episodes
        self.tick()

    def finished(self, token: int, summary: RunSummary, warnings: int = 0,
                 log: object = None) -> None:
        """The line of a run that ended; ``warnings`` raised in it were written to ``log``."""
        run = self._runs.pop(token, None)
        self.done += 1
        if run is None or not self.enabled:
            return
        label, bar = run[0], run[3]
        text = f"[{self.done}/{self.total}] {label}: {_summary_text(summary)}"
        if warnings:
            text += f"; {warnings} warning{'s' * (warnings != 1)} in {log}"
        if bar is not None:
            self._free.append(bar.pos if bar.pos >= 0 else -bar.pos)
            bar.close()
            self._sweep_bar.update(1)
            if summary.status != "finished" or warnings:
                self._write(text)
        else:
            self._print(text)

    def tick(self) -> None:
        """Print the periodic line of runs in flight when it is due (plain mode only)."""
        if not self.enabled or self.terminal:
            return
        now = time.monotonic()
        if now - self._last_line < self.interval:
            return
        self._last_line = now
        flying = ", ".join(f"{r[0]} {r[2]}/{r[1]}" for r in self._runs.values())
        self._print(f"[{self.done}/{self.total}] running: {flying}")

    def note(self, line: str) -> None:
        """A line of its own (through tqdm in a terminal, so bars stay intact)."""
        if not self.enabled:
            return
        if self._sweep_bar is not None:
            self._write(line)
        else:
            self._print(line)

    def close(self) -> None:
        for run in self._runs.values():
            if run[3] is not None:
                run[3].close()
        self._runs.clear()
        if self._sweep_bar is not None:
            self._sweep_bar.close()
            self._sweep_bar = None
