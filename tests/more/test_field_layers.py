"""The field's baselines (issue 28) stand on no MORE module: numpy, scipy (scikit-learn
for TuRBO), the standard library and the neutral more._validate / more.sampling only."""

import ast
from pathlib import Path

import pytest

BASELINES = Path(__file__).resolve().parents[2] / "more" / "baselines"
ALLOWED_MORE = {"more._validate", "more.sampling", "more.baselines._stopping",
                "more.baselines._told"}
ALLOWED_ROOTS = {"__future__", "importlib", "math", "typing", "warnings", "collections", "numpy",
                 "scipy",
                 "sklearn"}


@pytest.mark.parametrize("module", ["reps", "power", "pibb", "nes", "turbo", "_stopping", "_told"])
def test_imports(module):
    tree = ast.parse((BASELINES / f"{module}.py").read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add(node.module)
    bad = {n for n in names if n not in ALLOWED_MORE and n.split(".")[0] not in ALLOWED_ROOTS}
    assert not bad, f"more/baselines/{module}.py imports {sorted(bad)}"
