"""The import rules of the house: each layer imports only the layers below it.

models -> suite.tasks -> suite.objectives (with dmp) ; more ; then suite.runner ->
suite.bench / suite.report -> renders -> suite.cli (README, "What is in it"). ``dmp`` and
``more`` import nothing of the project. Every import counts, also those inside functions.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# (layer, module prefix); a module may import modules of lower layers and its own package
LAYERS = [
    (0, "suite.errors"),
    (1, "suite.kinematics"),
    (1, "suite.tasks"),
    (2, "dmp"),
    (2, "more"),
    (3, "suite.objectives"),
    (3.5, "suite"),  # the package facade: suite.load, suite.objective
    (4, "suite.runner"),
    (5, "suite.bench"),
    (5, "suite.report"),
    (6, "renders"),
    (7, "suite.cli"),
]
STANDALONE = ("dmp", "more")


def layer_of(module: str) -> tuple[int, str] | None:
    """The layer and prefix of a project module (the longest matching prefix), or None."""
    best = None
    for layer, prefix in LAYERS:
        if module == prefix or module.startswith(prefix + "."):
            if best is None or len(prefix) > len(best[1]):
                best = (layer, prefix)
    return best


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_imports(path: Path) -> list[tuple[int, str]]:
    """``(line, module)`` of every import of a project module in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module_name(path).rsplit(".", 1)[0] if path.name != "__init__.py" \
        else module_name(path)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                name = f"{base}.{node.module}" if node.module else base
            else:
                name = node.module or ""
            # "from suite import tasks" imports suite.tasks; "from suite import objective"
            # imports the facade's function
            subs = [f"{name}.{a.name}" for a in node.names
                    if layer_of(f"{name}.{a.name}") not in (None, layer_of(name))]
            out += [(node.lineno, m) for m in subs] or [(node.lineno, name)]
    return [(line, m) for line, m in out if layer_of(m) is not None]


SOURCES = sorted(p for pkg in ("suite", "more", "dmp", "renders")
                 for p in (ROOT / pkg).rglob("*.py"))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_go_downward_only(path):
    me = module_name(path)
    my_layer, my_prefix = layer_of(me)
    bad = []
    for line, target in project_imports(path):
        layer, prefix = layer_of(target)
        if prefix == my_prefix or target == me:
            continue
        if my_prefix in STANDALONE or layer >= my_layer:
            bad.append(f"line {line}: {target} (layer {layer} {prefix})")
    assert not bad, f"{me} (layer {my_layer} {my_prefix}) imports upward or sideways: {bad}"


@pytest.mark.parametrize("package", STANDALONE)
def test_standalone_packages_import_neither_mujoco_nor_the_suite(package):
    code = (f"import sys, {package}; "
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('suite', 'renders', 'mujoco', 'dm_control')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
