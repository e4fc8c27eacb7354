"""``reach bench KIND [options]``: the project's benchmarks.

* ``throughput``: episodes per second of the objective vs raw ``mujoco.rollout`` and the
  dm_control step loop (:mod:`suite.bench.throughput`);
* ``optimizers``: sample efficiency and step time of every optimiser
  (:mod:`suite.bench.optimizers`);
* ``rendering``: frames per second of the renderer vs raw ``mujoco.Renderer``
  (:mod:`suite.bench.rendering`).

Options after KIND go to that benchmark (``reach bench throughput --help``).
"""

from __future__ import annotations

import argparse
import importlib

BENCHMARKS = {
    "throughput": "suite.bench.throughput",
    "optimizers": "suite.bench.optimizers",
    "rendering": "suite.bench.rendering",
    "scaling": "suite.bench.scaling",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("kind", choices=sorted(BENCHMARKS), help="which benchmark")
    parser.add_argument("options", nargs=argparse.REMAINDER, help="options of the benchmark")


def run(args: argparse.Namespace) -> int:
    module = importlib.import_module(BENCHMARKS[args.kind])
    return int(module.main(args.options) or 0)
