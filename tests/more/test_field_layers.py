"""The field's baselines (issue 28) stand on no MORE module: numpy, scipy (scikit-learn
for TuRBO), the standard library and the neutral more._validate, more.sampling and
more.contract (the contract's bookkeeping, which the MORE core stands on too) only."""

import ast
from pathlib import Path

import pytest

MORE = Path(__file__).resolve().parents[2] / "more"
ALLOWED_MORE = {"more._validate", "more.sampling", "more.contract"}
ALLOWED_ROOTS = {"__future__", "importlib", "math", "typing", "warnings", "collections", "numpy",
                 "scipy",
                 "sklearn"}


@pytest.mark.parametrize("module", ["baselines/reps", "baselines/power", "baselines/pibb",
                                    "baselines/nes", "baselines/turbo", "contract"])
def test_imports(module):
    tree = ast.parse((MORE / f"{module}.py").read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add(node.module)
    bad = {n for n in names if n not in ALLOWED_MORE and n.split(".")[0] not in ALLOWED_ROOTS}
    assert not bad, f"more/{module}.py imports {sorted(bad)}"
