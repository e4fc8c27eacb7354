"""The import rules of the house: each layer imports only the layers below it.

``dmp``, ``more`` and ``renders`` are stand-alone libraries: they import nothing of the
project (``renders`` draws what it is given, as ``mujoco.Renderer`` stands below
dm_control). Then suite.errors, suite.kinematics -> suite.tasks -> suite.objectives ->
the ``suite`` facade (with suite.envs) -> suite.runner -> suite.report -> suite.bench ->
suite.cli (design.md, "Layout"). Every import counts, also those inside functions, and
the packages' import graph has no loop: :func:`test_package_order_has_no_loop` prints
the order it finds (``pytest tests/test_layers.py -s -k order``).
"""

from __future__ import annotations

import ast
import graphlib
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# (layer, module prefix); a module may import modules of lower layers and its own package
LAYERS = [
    (0, "dmp"),
    (0, "more"),
    (0, "renders"),
    (1, "suite.errors"),
    (1, "suite.kinematics"),
    (2, "suite.tasks"),
    (3, "suite.objectives"),
    (3.5, "suite"),  # the package facade (suite.load, suite.objective) and suite.envs
    (4, "suite.runner"),
    (5, "suite.report"),
    (6, "suite.bench"),
    (7, "suite.cli"),
]
STANDALONE = ("dmp", "more", "renders")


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


def package_graph() -> dict[str, set[str]]:
    """Package (layer prefix) -> the other packages its modules import, from every import."""
    graph: dict[str, set[str]] = {prefix: set() for _, prefix in LAYERS}
    for path in SOURCES:
        _, mine = layer_of(module_name(path))
        for _, target in project_imports(path):
            _, theirs = layer_of(target)
            if theirs != mine:
                graph[mine].add(theirs)
    return graph


def generations(graph: dict[str, set[str]]) -> list[list[str]]:
    """The packages in import order: each group imports only groups before it."""
    order = graphlib.TopologicalSorter(graph)
    order.prepare()  # raises graphlib.CycleError on a loop
    groups = []
    while order.is_active():
        ready = sorted(order.get_ready())
        groups.append(ready)
        order.done(*ready)
    return groups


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


def test_package_order_has_no_loop(capsys):
    graph = package_graph()
    try:
        groups = generations(graph)
    except graphlib.CycleError as exc:
        pytest.fail(f"the packages import each other in a loop: {' -> '.join(exc.args[1])}")
    with capsys.disabled():
        print("\npackage import order: " + " -> ".join(", ".join(g) for g in groups))
    # the top-level packages: the suite uses the three libraries, never the other way round
    top: dict[str, set[str]] = {}
    for name, deps in graph.items():
        top.setdefault(name.split(".")[0], set()).update(d.split(".")[0] for d in deps)
    top = {name: deps - {name} for name, deps in top.items()}
    assert generations(top) == [["dmp", "more", "renders"], ["suite"]]
    assert top["suite"] == {"dmp", "more", "renders"}


@pytest.mark.parametrize("package", ["dmp", "more"])
def test_standalone_packages_import_neither_mujoco_nor_the_suite(package):
    code = (f"import sys, {package}; "
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('suite', 'renders', 'mujoco', 'dm_control')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr


ONE_LINK = """
<mujoco>
  <worldbody>
    <camera name="top" pos="0 0 6"/>
    <body name="a"><joint type="hinge" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 1 0 0" size="0.1"/></body>
  </worldbody>
</mujoco>
"""


def test_renders_draws_without_the_suite(tmp_path):
    """Every module of ``renders`` loads and draws a one-link arm with no module of the suite."""
    modules = sorted(module_name(p) for p in (ROOT / "renders").rglob("*.py"))
    code = textwrap.dedent(f"""
        import importlib, sys
        import numpy as np
        for m in {modules!r}:
            importlib.import_module(m)
        import mujoco
        from renders import Movement, Target, render_movement
        model = mujoco.MjModel.from_xml_string({ONE_LINK!r})
        q = np.linspace(0, 1, 11)[:, None]
        tip = np.column_stack([np.cos(q[:, 0]), np.sin(q[:, 0])])
        movement = Movement(q, tip, dt=0.02, targets=[Target((0.5, 0.8), "goal", final=True)])
        paths, overlay = render_movement(model, movement, {str(tmp_path)!r}, "one",
                                         overlay_size=(64, 64), video_size=(32, 32))
        assert overlay.arm_mask.any() and all(p.stat().st_size for p in paths)
        bad = [m for m in sys.modules if m.split(".")[0] == "suite"]
        print(bad)
        sys.exit(1 if bad else 0)
    """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120, cwd=ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.gif", "one.mp4", "one_overlay.png"]
