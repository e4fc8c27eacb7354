"""This machine's numeric platform: what bit-for-bit pins are keyed by.

Numbers repeat bit for bit on one machine, not across CPUs (OpenBLAS picks kernels by CPU:
``SkylakeX`` on the Intel Xeons the project's first pins were made on and on AMD EPYCs with
AVX-512, ``Haswell`` on AMD EPYCs without, and ``Haswell`` beside numpy's AVX-512 loops on
the Zen 5 EPYCs that OpenBLAS 0.3.30 does not know: ``Haswell+numpy-AVX-512``); a pinned
value is checked bit for bit on the platform it was recorded on."""

from __future__ import annotations

from suite.runner import manifest


def numeric_platform() -> str:
    """What this machine's bit-for-bit pins are keyed by, e.g. ``SkylakeX``: the kernel
    family of every loaded BLAS (``+``-joined if several), and numpy's AVX-512 where the
    kernels lack it (:func:`suite.runner.manifest.numeric_platform`)."""
    return manifest.numeric_platform(manifest.machine())
