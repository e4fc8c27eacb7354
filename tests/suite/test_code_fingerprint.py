"""Runs know their optimiser's code (issue 39): an edited plug-in is refused in one line,
``--rerun NAME`` replaces its runs and keeps every other row bit for bit."""

from __future__ import annotations

import hashlib
import sqlite3
import textwrap

import pytest
from test_reliability_30 import reach

from suite.runner.code import changed_code, code_fingerprint

PLUGIN = textwrap.dedent("""
    import numpy as np

    class Step:
        def __init__(self, dim, mean, sigma, seed):
            self.rng = np.random.default_rng(seed)
            self.mean, self.sigma = np.array(mean, float), sigma
            self.cov = np.eye(dim) * sigma ** 2
        def ask(self):
            return self.mean + self.sigma * self.rng.standard_normal((4, len(self.mean)))
        def tell(self, X, returns):
            self.mean = X[int(np.argmax(returns))]
            self.sigma *= SHRINK
        def stop(self):
            return None

    SHRINK = {shrink}

    def make(dim, mean, sigma, seed):
        return Step(dim, mean, sigma, seed)
""")


def _rows(out, optimizer):
    """A hash of every stored number of ``optimizer``'s runs (runs, iterations, hits),
    ids and times left out."""
    db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True)
    try:
        runs = db.execute("SELECT id, task, seed, instance, episodes, best_return, "
                          "best_error FROM runs WHERE optimizer=? ORDER BY task, seed",
                          (optimizer,)).fetchall()
        its = [db.execute("SELECT episodes, best_return, mean_return FROM iterations "
                          "WHERE run_id=? ORDER BY episodes", (r[0],)).fetchall() for r in runs]
    finally:
        db.close()
    return hashlib.sha256(repr(([r[1:] for r in runs], its)).encode()).hexdigest()


def test_an_edited_plugin_is_refused_and_rerun_replaces_only_its_runs(tmp_path):
    (tmp_path / "step39.py").write_text(PLUGIN.format(shrink=0.9))
    out = tmp_path / "out"
    sweep = ["run", "--tasks", "sphere-2", "--optimizers", "random", "step39:make",
             "--seeds", "0-1", "--instances", "1", "--budget", "200", "--workers", "1",
             "--no-render", "--out", str(out)]
    first = reach(*sweep, path=tmp_path)
    assert first.returncode == 0, first.stderr
    random_before, plugin_before = _rows(out, "random"), _rows(out, "step39:make")

    (tmp_path / "step39.py").write_text(PLUGIN.format(shrink=0.5))  # the user edits it
    refused = reach(*sweep, path=tmp_path)
    assert refused.returncode == 2, refused.stderr
    line = refused.stderr.strip().splitlines()[-1]
    assert "the code of optimiser 'step39:make' changed since its 2 runs" in line, line
    assert "--rerun step39:make" in line and "step39.py" in line, line
    assert _rows(out, "step39:make") == plugin_before  # nothing was touched

    again = reach(*sweep, "--rerun", "step39:make", path=tmp_path)
    assert again.returncode == 0, again.stderr
    assert _rows(out, "random") == random_before  # the other optimiser's rows, bit for bit
    assert _rows(out, "step39:make") != plugin_before  # the new code's numbers
    resumed = reach(*sweep, path=tmp_path)  # the new fingerprint is the folder's now
    assert resumed.returncode == 0 and "4 already finished" in resumed.stderr, resumed.stderr


def test_rerun_of_a_name_the_sweep_lacks_is_one_line(tmp_path):
    done = reach("run", "--tasks", "sphere-2", "--optimizers", "random", "--seeds", "0",
                 "--budget", "50", "--no-render", "--rerun", "cmaes", "--out",
                 str(tmp_path / "o"))
    assert done.returncode == 2
    assert "--rerun: 'cmaes' is not an optimiser of this sweep" in done.stderr


def test_the_fingerprint_follows_the_source(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "fp39.py").write_text("X = 1\n")
    a = code_fingerprint("fp39:X")
    assert a["sha256"] == code_fingerprint("fp39:X")["sha256"]  # deterministic
    (tmp_path / "fp39.py").write_text("X = 2\n")
    b = code_fingerprint("fp39:X")
    assert a["sha256"] != b["sha256"] and a["what"] == "the module file fp39.py"
    assert changed_code({"fp39:X": a}, {"fp39:X": b}) == ["fp39:X"]
    assert changed_code({}, {"fp39:X": b}) == []  # a folder of an older reach: none recorded
    builtin = code_fingerprint("cmaes")
    assert builtin == code_fingerprint("more-rls") and "more package" in builtin["what"]


@pytest.mark.parametrize("name", ["cmaes"])
def test_a_builtin_fingerprint_is_recorded_in_the_manifest(tmp_path, name):
    import json

    out = tmp_path / "o"
    done = reach("run", "--tasks", "sphere-2", "--optimizers", name, "--seeds", "0",
                 "--budget", "50", "--no-render", "--out", str(out))
    assert done.returncode == 0, done.stderr
    db = sqlite3.connect(out / "results.sqlite")
    manifest = dict(db.execute("SELECT key, value FROM manifest"))
    db.close()
    code = json.loads(manifest["code"])
    assert code[name] == code_fingerprint(name)
