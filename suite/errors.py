"""Input validation of the suite (tasks, objectives, runner, report, CLI).

Bad input raises :class:`ValueError` (or a subclass) whose message names the argument,
what was expected and what came; the CLI turns these into one line and exit code 2.
The stand-alone libraries ``more`` (``more/_validate.py``) and ``dmp`` (``dmp/core.py``)
may not import the suite, so they keep their own copies of the array check, by design,
with the same messages: ``NAME: expected shape (N, 25), got (3, 24)`` and ``NAME: expected
finite values, got nan at index (0, 3)``; close matches come from :mod:`difflib` in all.
"""

from __future__ import annotations

import argparse
import difflib
from collections.abc import Iterable

import numpy as np


class ReachError(ValueError):
    """A user-facing error: bad names, shapes, values, paths or configuration."""


def unknown_name(kind: str, name: str, choices: Iterable[str]) -> ReachError:
    """Error for an unknown name, suggesting the closest known ones.

    >>> str(unknown_name("task", "viapont", ["viapoint", "hole"]))
    "unknown task 'viapont'; did you mean 'viapoint'? (known: hole, viapoint)"
    """
    choices = sorted(choices)
    close = [c for c in choices if c.lower() == name.lower()] or difflib.get_close_matches(
        name, choices, n=3, cutoff=0.5)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return ReachError(f"unknown {kind} {name!r}{hint} (known: {', '.join(choices)})")


_REAL_KINDS = "fiu"  # numpy dtype kinds accepted as numbers: real floating, signed, unsigned
_KIND_NAMES = {"b": "booleans", "c": "complex numbers", "O": "Python objects", "U": "strings",
               "S": "bytes", "V": "structured records", "M": "datetimes", "m": "timedeltas"}


def _shape_text(shape: tuple[int | None, ...]) -> str:
    """``(N, 25)``, ``(25,)``: as numpy prints shapes (the same text as ``more`` and ``dmp``)."""
    dims = ", ".join("N" if s is None else str(s) for s in shape)
    return f"({dims},)" if len(shape) == 1 else f"({dims})"


def _as_real_array(value, name: str) -> np.ndarray:
    """``value`` as a numpy array of real numbers (not yet converted to float64).

    Booleans, complex numbers (whose imaginary part a float conversion would drop),
    strings and objects are refused: they are not weight vectors, and converting them
    silently would evaluate something else than what was given.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nesting, objects numpy cannot hold
        raise ReachError(
            f"{name}: expected an array of real numbers, got a {type(value).__name__} that is "
            "not one (rows of different lengths or mixed nesting)"
        ) from exc
    if raw.dtype.kind not in _REAL_KINDS:
        what = _KIND_NAMES.get(raw.dtype.kind, f"dtype {raw.dtype}")
        raise ReachError(
            f"{name}: expected real numbers (floating or integer), got {what} "
            f"(dtype {raw.dtype}, shape {raw.shape})"
        )
    return raw


def as_finite_array(value, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """Return ``value`` as a float64 array of ``shape`` (None = any size >= 1), all finite.

    Refused with a :class:`ReachError` naming ``name``: anything that is not an array of
    real numbers (bool, complex, strings, objects, ragged lists), a wrong number of
    dimensions or a wrong size, an empty batch (a ``None`` dimension of size 0: MuJoCo's
    rollout crashes the interpreter on it), and NaN or infinite values (also integers too
    large for float64).
    """
    raw = _as_real_array(value, name)
    want = _shape_text(shape)
    if raw.ndim != len(shape) or any(
        s is not None and a != s for a, s in zip(raw.shape, shape, strict=False)
    ):
        raise ReachError(f"{name}: expected shape {want}, got {raw.shape}")
    if raw.size == 0:
        raise ReachError(f"{name}: expected shape {want} with N >= 1, got an empty {raw.shape}")
    with np.errstate(over="ignore"):
        arr = raw.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ReachError(f"{name}: expected finite values, got {raw[bad]} at index {bad}")
    return arr


def positive(value, name: str) -> float:
    """Return ``value`` as a float, refusing NaN, inf, zero and negatives."""
    if isinstance(value, bool | np.bool_):
        raise ReachError(f"{name}: expected a positive number, got the boolean {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ReachError(f"{name}: expected a positive number, got {value!r}") from exc
    if not np.isfinite(x) or x <= 0:
        raise ReachError(f"{name}: expected a positive finite number, got {value!r}")
    return x


def bounded_int(value, name: str, low: int, high: int) -> int:
    """Return ``value`` as an int in ``[low, high]``.

    Refused: booleans, numbers with a fractional part, text that is not an integer, and
    values outside the range (a count of zero or a size past any sensible machine would
    otherwise crash or exhaust memory far from where it was given).
    """
    if isinstance(value, bool | np.bool_):
        raise ReachError(f"{name}: expected an integer in [{low}, {high}], got {value!r}")
    try:
        number = int(str(value).strip()) if isinstance(value, str) else int(value)
        exact = isinstance(value, str) or number == value
    except (TypeError, ValueError, OverflowError):
        exact = False
    if not exact:
        raise ReachError(f"{name}: expected an integer in [{low}, {high}], got {value!r}")
    if not low <= number <= high:
        raise ReachError(f"{name}: expected an integer in [{low}, {high}], got {number}")
    return number


def int_in(name: str, low: int, high: int):
    """An argparse ``type=`` that accepts integers in ``[low, high]`` (see :func:`bounded_int`)."""

    def parse(text: str) -> int:
        try:
            return bounded_int(text, name, low, high)
        except ReachError:  # argparse names the argument itself
            raise argparse.ArgumentTypeError(
                f"expected an integer in [{low}, {high}], got {text!r}"
            ) from None

    parse.__name__ = f"integer in [{low}, {high}]"
    return parse


class OneLineArgumentParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors raise :class:`ReachError` (one line, exit 2 in the CLI)
    instead of printing the usage and exiting."""

    def error(self, message: str):  # noqa: D102 - argparse API
        raise ReachError(f"{self.prog}: {message}")


MAX_SEED = 2**32 - 1
"""The one range of seeds, ``[0, MAX_SEED]``: the API's (objectives, ``suite.load``,
``make_optimizer``: ``more._validate.MAX_SEED``) and the CLI's ``--seeds``; a 32-bit word,
numpy's legacy ``RandomState`` range (the tasks' noise)."""


def seed_value(seed, name: str = "seed") -> int | None:
    """``seed`` as an int in ``[0, MAX_SEED]``, or None; anything else names ``name``.

    numpy would refuse -1 or 'a' with a message of its own that names no argument, and
    take 1.5 or True without a word.
    """
    if seed is None:
        return None
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer):
        raise ReachError(f"{name}: expected an integer in [0, {MAX_SEED}] or None, got "
                         f"{seed!r} ({type(seed).__name__})")
    if not 0 <= int(seed) <= MAX_SEED:
        raise ReachError(f"{name}: expected an integer in [0, {MAX_SEED}] or None, got {seed}")
    return int(seed)


def boolean(value, name: str) -> bool:
    """``value`` if it is a bool; 'no', 'false', 0 or 1 are refused (they are all truthy or
    falsy by accident, and a config file refuses them too)."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise ReachError(f"{name}: expected True or False, got {value!r} ({type(value).__name__})")
