"""``constraints-v1.txt`` pins the library versions the v1 archive was built with."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_constraints_are_the_archive_manifests_versions():
    pins = dict(line.split("==") for line in
                (ROOT / "constraints-v1.txt").read_text().splitlines()
                if line.strip() and not line.startswith("#"))
    manifest = json.loads((ROOT / "suite" / "reference" / "v1" / "manifest.json").read_text())
    built = {k: v for k, v in manifest["versions"].items() if k not in ("python", "suite")}
    assert pins == built


def test_setup_installs_with_the_constraints():
    assert "-c constraints-v1.txt" in (ROOT / "scripts" / "setup.sh").read_text()
