"""``reach bench scaling``: argument checks (one line, exit 2) and a tiny run."""

import pytest

from suite.bench import scaling
from suite.cli import main as cli_main


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--dims", "1,8"], "--dims: expected integers in [2, 1000], got 1"),
        (["--dims", "8,x"], "--dims: expected comma-separated integers"),
        (["--iterations", "0"], "--iterations: expected a number in [1, 100000], got 0"),
        (["--max-seconds", "nan"], "--max-seconds: expected a number"),
        (["--timeout", "-1"], "--timeout: expected a number in [1, 86400], got -1"),
        (["--optimizers", "more-rsl"], "did you mean 'more-rls'"),
        (["--seeds", "0"], "--seeds: expected a number in [1, 1000], got 0"),
    ],
)
def test_bad_arguments_are_one_line_errors(argv, message, capsys):
    assert cli_main(["bench", "scaling", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_tiny_run_writes_the_tables(tmp_path, capsys):
    out = tmp_path / "scaling.md"
    argv = ["--dims", "2,3", "--optimizers", "more-rls,random", "--iterations", "2"]
    assert scaling.main([*argv, "--warmup", "1", "--out", str(out)]) == 0
    text = out.read_text()
    assert text in capsys.readouterr().out  # printed and written alike
    assert "reach bench scaling --dims 2,3" in text and "* machine: " in text
    rows = [ln for ln in text.splitlines() if ln.startswith("| more-rls |")]
    assert len(rows) == 2 and "(n=2)" in rows[0]  # time table (n timed) and memory table


def test_measure_counts_timed_iterations_after_warmup():
    r = scaling.measure("more-ls", 2, iterations=3, warmup=2, max_seconds=60.0)
    assert r["n"] == 3 and r["ms"] > 0 and r["cpu_ms"] >= 0 and r["peak_mib"] > 0
    # more-ls needs ceil(1.5 D) = 9 samples (D = 6) before its first fit
    assert r["warm_iters"] * r["samples"] >= 9


def test_larger_dimensions_are_skipped_for_cost_with_the_reason(tmp_path, capsys):
    # a limit no real ask+tell stays under: every optimiser is measured at its smallest d only
    argv = ["--dims", "3,2", "--optimizers", "cmaes", "--iterations", "2", "--warmup", "1",
            "--skip-above-ms", "0.001"]
    assert scaling.main(argv) == 0
    text = capsys.readouterr().out
    (row,) = [ln for ln in text.splitlines() if ln.startswith("| cmaes |")][:1]
    assert "(n=2)" in row.split("|")[2] and "skipped" in row.split("|")[3]
    assert "cmaes, d=3: skipped for cost: at d=2 one ask+tell took" in text
    assert scaling.skip_reason(("timeout", "killed after 5 s"), 50, 1.0) == (
        "at d=50 it was timeout (killed after 5 s)")
