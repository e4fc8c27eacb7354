"""How each optimiser's cost grows with the dimension (``reach bench scaling``).

For every optimiser and dimension (default ``d = 25, 50, 100, 200``: the arm family's
sizes, 5 to 20 links times 5 or 10 basis functions) one run on Rosenbrock-``d`` measures

* **ask+tell time**: the median (wall clock, and CPU time of the process, which is
  what a loaded machine distorts least) over ``--iterations`` iterations of the optimiser's own
  wall time (``ask`` + ``tell``, objective excluded), taken after a warm-up that lasts
  until the surrogate has been fitted ``--warmup`` times (MORE: the pool must first hold
  enough samples, e.g. ``1.5 D`` for ``more-ls``) or ``--warmup`` iterations for the
  others.  Each run is a spawned process with single-threaded BLAS
  (``OPENBLAS_NUM_THREADS=OMP_NUM_THREADS=MKL_NUM_THREADS=1``, read when numpy loads).
* **peak memory**: the peak of ``tracemalloc`` from the optimiser's construction to the
  end of the warm-up (its state plus the transient arrays of a surrogate fit; numpy's
  buffers are traced), in MiB.  Timing runs after tracing stops.

A run that exceeds ``--max-seconds`` of timed iterations stops early (at least one
timed iteration); one that is still running at ``--timeout`` seconds is killed and
reported as such. Cost grows with ``d`` for every optimiser, so once a cell of an
optimiser was killed, failed, or took more than ``--skip-above-ms`` of CPU per ask+tell,
its larger dimensions are **skipped for cost** and the table says so with the reason
(the full-quadratic MORE surrogates hold ``D x D`` matrices, ``D = 1 + d + d(d+1)/2``:
20,301 at d = 200, 3.3 GB per matrix). ``--efficiency`` adds the evaluations until the
mean and the best sample reach ``f < 1e-8`` on Rosenbrock-8, -15, -25
(``--efficiency-dims``), the run of :func:`suite.bench.optimizers.run_one`; it is slow,
hence off by default.

The output is a markdown document with the command, date and machine (``--out``
writes it to a file as well).
"""

from __future__ import annotations

import argparse
import datetime
import math
import multiprocessing
import os
import platform
import shlex
import statistics
import sys
import time
import tracemalloc
from typing import Any

DEFAULT_DIMS = (25, 50, 100, 200)
EFFICIENCY_DIMS = (8, 15, 25)
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
MAX_DIM = 1000


class ArgumentError(ValueError):
    """A bad command-line argument (one line on stderr, exit code 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D102 - argparse API
        raise ArgumentError(f"{self.prog}: {message}")


def measure(opt_name: str, dim: int, iterations: int, warmup: int, max_seconds: float) -> dict:
    """One optimiser at one dimension: median ask+tell ms, peak traced MiB (see module)."""
    from more import make_optimizer
    from suite.objectives.testfunctions import make_test_function

    obj = make_test_function(f"rosenbrock-{dim}")
    tracemalloc.start()
    opt = make_optimizer(opt_name, dim=dim, mean=obj.initial_mean, sigma=obj.initial_sigma, seed=0)
    fits, warm_iters = 0, 0
    # MORE: count updates (last_update_info["updated"]); other optimisers: iterations
    while fits < warmup and warm_iters < 100_000:
        X = opt.ask()
        opt.tell(X, obj(X))
        warm_iters += 1
        info = getattr(opt, "last_update_info", None)
        fits += 1 if info is None or info.get("updated") else 0
        if opt.stop():
            break
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    times: list[float] = []
    cpu: list[float] = []
    spent = 0.0
    while len(times) < iterations and not opt.stop():
        t0, c0 = time.perf_counter(), time.process_time()
        X = opt.ask()
        t1, c1 = time.perf_counter(), time.process_time()
        y = obj(X)
        t2, c2 = time.perf_counter(), time.process_time()
        opt.tell(X, y)
        t3, c3 = time.perf_counter(), time.process_time()
        times.append((t1 - t0) + (t3 - t2))
        cpu.append((c1 - c0) + (c3 - c2))
        spent += times[-1]
        if spent > max_seconds:
            break
    return {
        "ms": 1e3 * statistics.median(times) if times else math.nan,
        "cpu_ms": 1e3 * statistics.median(cpu) if cpu else math.nan,
        "n": len(times),
        "peak_mib": peak / 2**20,
        "warm_iters": warm_iters,
        "samples": len(X),
    }


def _child(conn, fn, args) -> None:
    try:
        conn.send(("ok", fn(*args)))
    except Exception as exc:  # reported in the table, not raised
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def isolated(fn, args: tuple, timeout: float) -> tuple[str, Any]:
    """``fn(*args)`` in a spawned process with single-threaded BLAS; killed at ``timeout``."""
    for var in BLAS_THREADS:
        os.environ[var] = "1"  # the spawned child reads them when it imports numpy
    ctx = multiprocessing.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, fn, args))
    proc.start()
    child.close()
    result: tuple[str, Any] = ("timeout", f"killed after {timeout:g} s")
    if parent.poll(timeout):
        try:
            result = parent.recv()
        except EOFError:
            result = ("error", "the process died (out of memory?)")
    proc.kill() if proc.is_alive() else None
    proc.join()
    return result


def skip_reason(result: tuple[str, Any], dim: int, limit_ms: float) -> str | None:
    """Why an optimiser's dimensions above ``dim`` are not worth measuring, or None."""
    status, value = result
    if status != "ok":
        return f"at d={dim} it was {status} ({value})"
    if value["cpu_ms"] > limit_ms:
        return f"at d={dim} one ask+tell took {value['cpu_ms'] / 1e3:.3g} s of CPU"
    return None


def efficiency(opt_name: str, dim: int, seed: int, budget: int | None) -> dict:
    """Evaluations to ``f < 1e-8`` (mean, best sample) on Rosenbrock-``dim``."""
    from suite.bench.optimizers import _budget, run_one

    return run_one((opt_name, f"rosenbrock-{dim}", seed, _budget(dim, budget)))


def machine() -> str:
    """CPU model, cores, Python, numpy and its BLAS."""
    import numpy as np

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    blas = "unknown BLAS"
    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg["Build Dependencies"]["blas"]["name"]
    except Exception:  # numpy < 1.26 or an unusual build: leave it unnamed
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__} ({blas}, 1 thread)"
    )


def _int_list(text: str, name: str, lo: int, hi: int) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ArgumentError(f"{name}: expected comma-separated integers, got {text!r}") from None
    if not values:
        raise ArgumentError(f"{name}: expected at least one integer, got {text!r}")
    for v in values:
        if not lo <= v <= hi:
            raise ArgumentError(f"{name}: expected integers in [{lo}, {hi}], got {v}")
    return values


def _bounded(value: float, name: str, lo: float, hi: float) -> None:
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ArgumentError(f"{name}: expected a number in [{lo:g}, {hi:g}], got {value:g}")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    from more import OPTIMIZERS, make_optimizer

    p = _Parser(prog="reach bench scaling", description=__doc__.split("\n")[0])
    p.add_argument("--dims", default=",".join(map(str, DEFAULT_DIMS)), help="dimensions")
    p.add_argument("--optimizers", default=None, help="comma-separated (default: all)")
    p.add_argument("--iterations", type=int, default=20, help="timed iterations (default 20)")
    p.add_argument("--warmup", type=int, default=3, help="surrogate fits before timing (3)")
    p.add_argument(
        "--max-seconds", type=float, default=30.0, help="timed seconds per run (default 30)"
    )
    p.add_argument(
        "--timeout", type=float, default=300.0, help="kill a run after this (default 300 s)"
    )
    p.add_argument("--skip-above-ms", type=float, default=5000.0,
                   help="skip an optimiser's larger d once its CPU per ask+tell exceeds this "
                   "(default 5000 ms)")
    p.add_argument("--efficiency", action="store_true", help="also evaluations to 1e-8 (slow)")
    p.add_argument("--efficiency-dims", default=",".join(map(str, EFFICIENCY_DIMS)))
    p.add_argument("--seeds", type=int, default=3, help="seeds of --efficiency (default 3)")
    p.add_argument("--budget", type=int, default=None, help="evaluations per --efficiency run")
    p.add_argument("--out", default=None, help="also write the markdown to this file")
    args = p.parse_args(argv)
    args.dims = _int_list(args.dims, "--dims", 2, MAX_DIM)
    args.efficiency_dims = _int_list(args.efficiency_dims, "--efficiency-dims", 2, MAX_DIM)
    names = list(OPTIMIZERS) if args.optimizers is None else args.optimizers.split(",")
    args.optimizers = [n.strip() for n in names if n.strip()]
    if not args.optimizers:
        raise ArgumentError("--optimizers: expected at least one name, got none")
    for name in args.optimizers:
        make_optimizer(name, dim=2)  # unknown names: ValueError with the close matches
    _bounded(args.iterations, "--iterations", 1, 100_000)
    _bounded(args.warmup, "--warmup", 1, 10_000)
    _bounded(args.max_seconds, "--max-seconds", 0.001, 86_400)
    _bounded(args.timeout, "--timeout", 1, 86_400)
    _bounded(args.skip_above_ms, "--skip-above-ms", 0.001, 1e9)
    _bounded(args.seeds, "--seeds", 1, 1000)
    if args.budget is not None:
        _bounded(args.budget, "--budget", 1, 10**9)
    return args


def _cell(result: tuple[str, Any], key: str, fmt: str) -> str:
    status, value = result
    if status != "ok":
        return status
    return fmt.format(value[key])


def scaling_tables(results: dict, optimizers: list[str], dims: list[int]) -> str:
    """Two markdown tables (time, memory) and the notes on failures."""
    head = "| optimiser | " + " | ".join(f"d={d}" for d in dims) + " |"
    rule = "|---|" + "---:|" * len(dims)
    lines = [
        "### ask+tell, ms: wall / CPU of the process (medians over n timed iterations)",
        "",
        head,
        rule,
    ]
    for o in optimizers:
        cells = []
        for d in dims:
            st, r = results[(o, d)]
            ok = st == "ok"
            cells.append(f"{r['ms']:.2f} / {r['cpu_ms']:.2f} (n={r['n']})" if ok else st)
        lines.append(f"| {o} | " + " | ".join(cells) + " |")
    lines += ["", "### peak traced memory, MiB (construction through warm-up)", "", head, rule]
    for o in optimizers:
        cells = [_cell(results[(o, d)], "peak_mib", "{:.1f}") for d in dims]
        lines.append(f"| {o} | " + " | ".join(cells) + " |")
    notes = [f"* {o}, d={d}: {r[1]}" for (o, d), r in results.items() if r[0] != "ok"]
    if notes:
        lines += ["", "Runs without a number:", "", *notes]
    return "\n".join(lines)


def efficiency_table(results: list[dict], optimizers: list[str], dims: list[int]) -> str:
    """Median evaluations to ``f < 1e-8`` (mean / best sample) and the success counts."""
    head = "| optimiser | " + " | ".join(f"d={d} mean / best" for d in dims) + " |"
    lines = [head, "|---|" + "---:|" * len(dims)]
    for o in optimizers:
        cells = []
        for d in dims:
            rs = [r for r in results if r["optimizer"] == o and r["function"] == f"rosenbrock-{d}"]
            mean = [r["hits"].get(1e-8, math.inf) for r in rs]
            best = [r["best_hit"] or math.inf for r in rs]

            def med(v: list[float]) -> str:
                m = statistics.median(v) if v else math.inf
                return "-" if not math.isfinite(m) else f"{m:.0f}"

            ok_m = sum(math.isfinite(v) for v in mean)
            ok_b = sum(math.isfinite(v) for v in best)
            cells.append(f"{med(mean)} / {med(best)} ({ok_m}/{ok_b} of {len(rs)})")
        lines.append(f"| {o} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print (and with ``--out`` write) the markdown; the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    t_start = time.perf_counter()
    results: dict[tuple[str, int], tuple[str, Any]] = {}
    too_costly: dict[str, str] = {}  # optimiser -> why its larger dimensions are skipped
    for d in sorted(args.dims):
        for o in args.optimizers:
            if o in too_costly:
                results[(o, d)] = ("skipped", f"skipped for cost: {too_costly[o]}")
            else:
                results[(o, d)] = isolated(
                    measure, (o, d, args.iterations, args.warmup, args.max_seconds),
                    args.timeout)
                reason = skip_reason(results[(o, d)], d, args.skip_above_ms)
                if reason:
                    too_costly[o] = reason
            print(f"  {o} d={d}: {results[(o, d)]}", file=sys.stderr, flush=True)
    args.dims = sorted(args.dims)
    doc = [
        "## reach bench scaling",
        "",
        f"* command: `{shlex.join(['reach', 'bench', 'scaling', *argv])}`",
        f"* date: {datetime.datetime.now().astimezone().isoformat(timespec='seconds')}",
        f"* machine: {machine()}",
        f"* Rosenbrock-d, seed 0; {args.iterations} timed iterations at most, "
        f"{args.max_seconds:g} s timed per run, warm-up {args.warmup} fits",
        "",
        scaling_tables(results, args.optimizers, args.dims),
    ]
    if 25 in args.dims:
        more = [o for o in args.optimizers if o.startswith("more-")]
        slow = [
            o for o in more if results[(o, 25)][0] != "ok" or results[(o, 25)][1]["cpu_ms"] >= 20
        ]
        verdict = "every MORE variant" if not slow else f"all MORE variants but {', '.join(slow)}"
        doc += ["", f"Under 20 ms ask+tell (CPU) at d = 25: {verdict}."]
    if args.efficiency:
        eff = []
        for d in args.efficiency_dims:
            for o in args.optimizers:
                for s in range(args.seeds):
                    st, r = isolated(efficiency, (o, d, s, args.budget), args.timeout)
                    if st == "ok":
                        eff.append(r)
                    print(f"  efficiency {o} d={d} seed {s}: {st}", file=sys.stderr, flush=True)
        doc += [
            "",
            f"### evaluations to f < 1e-8, median over {args.seeds} seeds (solved mean/best)",
            "",
            efficiency_table(eff, args.optimizers, args.efficiency_dims),
        ]
    doc += ["", f"total wall time {time.perf_counter() - t_start:.0f} s"]
    text = "\n".join(doc) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
