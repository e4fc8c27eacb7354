"""The BLAS kernels of this machine: what bit-for-bit pins are keyed by.

Numbers repeat bit for bit on one machine, not across CPUs (OpenBLAS picks kernels by CPU:
``SkylakeX`` on the Intel Xeons the project's first pins were made on and on AMD EPYCs with
AVX-512, ``Haswell`` on AMD EPYCs without); a pinned value is checked bit for bit on the
kernels it was recorded with."""

from __future__ import annotations

from suite.runner import manifest


def blas_kernels() -> str:
    """The kernel family of every loaded BLAS, e.g. ``SkylakeX`` (``+``-joined if several):
    :func:`suite.runner.manifest.blas_kernels` of this machine."""
    return manifest.blas_kernels(manifest.machine()["blas"])
