"""The house's numbers (issue 40), for the tree this script stands in or ``--root DIR``:

- the import levels of a package's modules (level 0 imports no module of the package;
  a module's level is one above the highest it imports; every import counts, those inside
  functions too), for ``more`` and ``suite.runner``;
- the product files over 400 lines (``more``, ``suite``, ``dmp``, ``renders``);
- the option names of the built-in optimisers (with ``--options``: needs the tree
  importable, i.e. run with that tree's interpreter or ``PYTHONPATH``).

    python scripts/house_metrics.py [--root DIR] [--options]
"""

from __future__ import annotations

import argparse
import importlib.util
from pathlib import Path


def layer_rules(root: Path):
    """The tree's own import reader, ``tests/test_layers.py`` (``module_name``,
    ``project_imports``: every import of a project module, those inside functions too),
    loaded from ``root`` so that another tree is read by its own rules."""
    spec = importlib.util.spec_from_file_location("house_layers", root / "tests" / "test_layers.py")
    rules = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rules)
    return rules


def levels(root: Path, package: str) -> dict[str, int]:
    """Module -> import level within ``package`` (module doc)."""
    rules = layer_rules(root)
    folder = root.joinpath(*package.split("."))
    files = {rules.module_name(p): p for p in sorted(folder.rglob("*.py"))}
    deps = {m: {n for _, n in rules.project_imports(p)
                if n in files and n != m and not m.startswith(n + ".")}
            for m, p in files.items()}
    done: dict[str, int] = {}

    def level(m: str, seen: tuple[str, ...] = ()) -> int:
        if m not in done:
            if m in seen:
                raise ValueError(f"import loop: {' -> '.join((*seen, m))}")
            done[m] = 1 + max((level(n, (*seen, m)) for n in deps[m]), default=-1)
        return done[m]

    for m in files:
        level(m)
    return done


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1])
    parser.add_argument("--options", action="store_true")
    args = parser.parse_args()
    root = args.root.resolve()
    for package in ("more", "suite.runner"):
        lv = levels(root, package)
        print(f"{package}: {len(lv)} modules, {max(lv.values()) + 1} import levels")
        for k in range(max(lv.values()) + 1):
            names = sorted(m.removeprefix(package + ".") for m, v in lv.items() if v == k)
            print(f"  {k}: {' '.join(names)}")
    sizes = sorted(((len(p.read_text(encoding="utf-8").splitlines()), p.relative_to(root))
                    for pkg in ("more", "suite", "dmp", "renders")
                    for p in (root / pkg).rglob("*.py")), reverse=True)
    print("product files over 400 lines:", [f"{p} {n}" for n, p in sizes if n > 400] or "none")
    print("largest:", ", ".join(f"{p} {n}" for n, p in sizes[:5]))
    pre = root / "more" / "preprocessing.py"
    if pre.exists():
        print("more/preprocessing.py:", len(pre.read_text(encoding="utf-8").splitlines()), "lines")
    if args.options:
        from more.registry import optimizer_names, resolve

        names = {o for n in optimizer_names() for o in resolve(n).options}
        print(f"option names: {len(names)} over {len(optimizer_names())} optimisers")


if __name__ == "__main__":
    main()
