"""Property-based checks (hypothesis, issue 11): generated input never crashes or tracebacks.

* The objective's input check, driven with generated arrays (shapes, dtypes including
  complex, bool and object, NaN and inf, empty batches), runs in one subprocess: each
  value gives returns or a ``ReachError``, and the interpreter survives them all.
* ``reach`` argument parsing (``run``, ``leaderboard``, ``bench``) with generated argv
  exits 0 or 2 with no traceback; ``run`` gets arguments refused before any simulation or
  an output folder that cannot be created (so valid values are refused there, after
  parsing and planning, before any simulation).
"""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

import suite.cli  # noqa: E402

DTYPES = st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.complex128, np.bool_,
                          np.float16, object])
SHAPES = st.one_of(
    st.tuples(st.integers(0, 3), st.sampled_from([25, 24, 26, 0])),
    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
)


@st.composite
def arrays(draw):
    dtype, shape = draw(DTYPES), draw(SHAPES)
    if dtype is object:
        return np.array(draw(st.lists(st.one_of(st.floats(), st.text(max_size=2), st.none()),
                                      min_size=1, max_size=3)), dtype=object)
    return draw(hnp.arrays(dtype, shape))


CHILD = r"""
import pickle, sys
import suite
from suite.errors import ReachError
obj = suite.objective("viapoint", nthread=1)
values = pickle.load(sys.stdin.buffer)
outcomes = []
for value in values:
    try:
        returns = obj(value)
        outcomes.append(("ok", returns.shape))
    except ReachError as exc:
        outcomes.append(("refused", str(exc).splitlines()[0][:60]))
print(repr(outcomes))
"""


def test_objective_input_check_on_generated_arrays():
    values = []

    @settings(max_examples=150, database=None, deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(arrays())
    def collect(value):
        values.append(value)

    collect()
    done = subprocess.run([sys.executable, "-c", CHILD], input=pickle.dumps(values),
                          capture_output=True, timeout=120)
    assert done.returncode == 0, done.stderr.decode()[-2000:]  # no crash, no other exception
    outcomes = eval(done.stdout.decode())  # noqa: S307 - our own child's repr of tuples
    assert len(outcomes) == len(values)
    for value, (kind, detail) in zip(values, outcomes, strict=True):
        good = (value.dtype.kind in "fiu" and value.ndim == 2 and value.shape[1] == 25
                and value.shape[0] > 0 and np.all(np.isfinite(value.astype(float))))
        assert (kind == "ok") == bool(good), (value.dtype, value.shape, kind, detail)


NUMBERS = st.one_of(st.integers(-10**30, 10**30).map(str), st.sampled_from(
    ["0", "-1", "1e3", "nan", "inf", "", " ", "1.5", "0x10", "9" * 40, "1-", "3-1", "0-2,2",
     "a", "1,,2", "-0"]))


def _run_argv(draw) -> list[str]:
    argv = ["run", "--tasks", "sphere-2", "--optimizers", "cmaes", "--no-render"]
    choice = draw(st.sampled_from(["seeds", "budget", "workers"]))
    value = draw(NUMBERS)
    argv += [f"--{choice}", value]
    if choice != "budget":
        argv += ["--budget", "30"]
    if choice != "seeds":
        argv += ["--seeds", "0"]
    return argv


@st.composite
def argvs(draw):
    kind = draw(st.sampled_from(["run", "leaderboard", "bench"]))
    if kind == "run":
        return _run_argv(draw)
    if kind == "leaderboard":
        return ["leaderboard", "results-that-do-not-exist",
                "--format", draw(st.sampled_from(["md", "html", "csv", "xml", "", "MD"]))]
    which = draw(st.sampled_from(["throughput", "rendering", "nope"]))
    flag = draw(st.sampled_from(["--batch", "--repeats", "--threads", "--dm-episodes",
                                 "--frames", "--size"]))
    return ["bench", which, flag, draw(NUMBERS)]


def test_cli_argument_parsing_exits_0_or_2_without_traceback(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    seen = []

    @settings(max_examples=60, database=None, deadline=None,
              suppress_health_check=list(HealthCheck))
    @given(argvs())
    def check(argv):
        if argv[0] == "run":  # parsed and planned, then refused: the folder cannot exist
            argv = [*argv, "--out", str(blocker / "out")]
        if argv[0] == "bench" and argv[1] in ("throughput", "rendering"):
            try:  # a valid count would start the real benchmark: keep to refused values
                runnable = int(argv[3]) >= 1
            except ValueError:
                runnable = False
            if runnable:
                argv = [*argv[:3], "0"]
        seen.append(argv)
        code = suite.cli.main(argv)
        err = capsys.readouterr().err
        assert code in (0, 2), (argv, code, err)
        assert "Traceback" not in err, (argv, err)

    check()
    assert len(seen) >= 10
