"""``docs/bad-inputs.md`` is ``scripts/try_bad_inputs.py``'s own output (``--write-doc``),
for every case the script has now: a case added (or renamed) without regenerating the
page fails here, and a page that reports a case not ``ok`` fails too. CI runs the script
itself (``.ci/run``), so a regression in any case fails the build there."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "bad-inputs.md"


def _script():
    spec = importlib.util.spec_from_file_location("try_bad_inputs",
                                                  ROOT / "scripts" / "try_bad_inputs.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow  # the fixtures include two small finished sweeps
def test_the_page_is_the_scripts_output_for_every_case_and_all_are_ok(tmp_path, monkeypatch):
    bad = _script()
    monkeypatch.chdir(ROOT)
    fixtures = bad.make_fixtures(tmp_path)
    http, silent = bad.Listener("http"), bad.Listener("silent")
    try:
        cases = [bad.Case(label, "cli", args, want=want)
                 for label, args, want in bad.cases(fixtures, tmp_path)]
        cases += bad.issue23_cases(fixtures, tmp_path, http, silent)
        cases += bad.issue30_cases(fixtures, tmp_path)
        cases += bad.issue38_cases(fixtures, tmp_path)
        cases += bad.issue39_cases(fixtures, tmp_path)
    finally:
        for listener in (http, silent):
            listener.sock.close()
    text = DOC.read_text(encoding="utf-8")
    assert text.startswith(bad.DOC_HEAD)  # generated, not edited by hand
    rows = [line.split(" | ") for line in text.splitlines() if re.match(r"^\| \d+ \| ", line)]
    assert [int(r[0][2:]) for r in rows] == list(range(1, len(cases) + 1))
    assert [r[2] for r in rows] == [c.label.replace("|", "\\|") for c in cases]
    assert all(r[4] == "ok" for r in rows), [r[:5] for r in rows if r[4] != "ok"]
    assert f"{len(cases)} cases: {len(cases)} ok, 0 traceback" in text
