"""Lab probe (issue 37): ``more-rls-tr`` with a trace of its KL bound, one JSON line per
update to the file ``$TRACE_FILE``: episodes, the bound, the step's ratio of realised to
predicted gain, the update's KL, the mean's return and the pool's return slope and noise
(what the growth test compares the gain with).

Runs only at commit d60b6e2, where ``more-rls-tr`` (``more.updates.ratio.RatioBound``) is
registered::

    git worktree add /tmp/ratio d60b6e2 && cd /tmp/ratio
    PYTHONPATH=.:docs/lab/probes TRACE_FILE=trace.jsonl reach run --tasks viapoint-10x5 \
        --optimizers ratio_trace:make --instances 6 --seeds 0 --budget 20000 --no-render \
        --out results/trace
    python docs/lab/probes/ratio_trace.py trace.jsonl
"""

from __future__ import annotations

import json
import math
import os
import statistics
import sys
from itertools import pairwise
from typing import Any

from more.registry import make_optimizer

KEPT = ("kl_bound", "step_ratio", "kl", "mean_return", "reason")
SIGNIFICANT = 2.0 * math.sqrt(2.0)  # RatioBound's growth test, more/updates/ratio.py at d60b6e2
PHASES = ((0, 500), (500, 1000), (1000, 2000), (2000, 5000), (5000, 10000), (10000, 10**9))


class Traced:
    """The optimiser ``inner`` that appends its last update's info to ``path`` per tell."""

    def __init__(self, inner: Any, path: str) -> None:
        self.inner, self.path, self.episodes = inner, path, 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def ask(self) -> Any:
        return self.inner.ask()

    def tell(self, X: Any, returns: Any) -> None:
        self.inner.tell(X, returns)
        self.episodes += len(returns)
        info = self.inner.last_update_info or {}
        row: dict[str, Any] = {"episodes": self.episodes}
        row.update({key: info.get(key) for key in KEPT})
        if info.get("return_scale") is not None:
            row["return_slope"], row["return_noise"] = map(float, info["return_scale"])
        with open(self.path, "a") as f:
            f.write(json.dumps({k: v if isinstance(v, (str, type(None))) else float(v)
                                for k, v in row.items()}) + "\n")


def make(dim: int, mean: Any = None, sigma: float = 1.0, seed: int | None = None,
         **options: Any) -> Traced:
    """``more-rls-tr`` with its defaults for ``dim``, traced to ``$TRACE_FILE``."""
    opt = make_optimizer("more-rls-tr", dim=dim, mean=mean, sigma=sigma, seed=seed,
                         options=options)
    return Traced(opt, os.environ["TRACE_FILE"])


def summary(path: str) -> None:
    """The bound's moves, and per phase the medians of the ratio, the mean's realised gain,
    the predicted gain and the growth test's threshold (2 sqrt 2 times the pool's noise)."""
    rows = [json.loads(line) for line in open(path)]
    for prev, row in pairwise(rows):
        if row["kl_bound"] != prev["kl_bound"]:
            print(f"episodes {row['episodes']}: bound {prev['kl_bound']:.4g} -> "
                  f"{row['kl_bound']:.4g} (ratio {row['step_ratio']:.3f})")
    steps = []
    for prev, row in pairwise(rows):
        ratio = row["step_ratio"]
        if ratio is None:
            continue
        gain = row["mean_return"] - prev["mean_return"]
        steps.append((row["episodes"], row["kl_bound"], ratio, gain,
                      gain / ratio if ratio else math.nan, SIGNIFICANT * prev["return_noise"],
                      -row["mean_return"]))
    good = [s for s in steps if s[2] >= 0.75]
    print(f"{len(steps)} ratios: {len(good)} >= 0.75, of which {sum(s[3] > s[5] for s in good)} "
          f"with a gain above the threshold; {sum(s[2] < 0.25 for s in steps)} < 0.25")
    print("| episodes | updates | bound | ratio | realised gain | predicted gain | threshold "
          "| cost of the mean | ratios >= 0.75 | < 0.25 |")
    for lo, hi in PHASES:
        part = [s for s in steps if lo <= s[0] < hi]
        if part:
            med = [statistics.median(s[i] for s in part) for i in range(1, 7)]
            print(f"| {lo}-{hi} | {len(part)} | " + " | ".join(f"{m:.3g}" for m in med)
                  + f" | {sum(s[2] >= 0.75 for s in part)} | {sum(s[2] < 0.25 for s in part)} |")


if __name__ == "__main__":
    summary(sys.argv[1])
