"""Input validation for the optimiser library (plain ``ValueError`` with clear messages).

``more`` is a stand-alone numpy/scipy library, so it does not import the suite's helpers;
the messages follow the same convention: name the argument, say what was expected and
what came.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np


def finite_array(value: Any, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    """Return ``value`` as a float64 array of ``shape`` (None = any size), all finite."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name}: expected an array of numbers, got {type(value).__name__}"
        ) from exc
    want = (
        "("
        + ", ".join("N" if s is None else str(s) for s in shape)
        + ("," if len(shape) == 1 else "")
        + ")"
    )
    mismatch = arr.ndim != len(shape) or any(
        s is not None and a != s for a, s in zip(arr.shape, shape, strict=False)
    )
    if mismatch:
        raise ValueError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ValueError(f"{name}: expected finite values, got {arr[bad]} at index {bad}")
    return arr


def start_distribution(dim: Any, mean: Any, sigma: Any) -> tuple[int, np.ndarray, float]:
    """The contract's first three arguments, checked: ``(dim, mean, sigma)`` with ``dim``
    an integer >= 1, ``mean`` a finite ``(dim,)`` float64 array (zeros when None, a copy
    otherwise) and ``sigma`` a positive finite float. Every optimiser starts with it."""
    d = integer(dim, "dim")
    m = np.zeros(d) if mean is None else finite_array(mean, "mean", (d,)).copy()
    return d, m, positive(sigma, "sigma")


def _finite_float(value: Any, name: str, *, strict: bool) -> float:
    """``value`` as a finite float above 0 (``strict``) or at least 0."""
    expected = "a positive finite number" if strict else "a finite number >= 0"
    if not is_number(value):  # float("1") would take a string (issue 23)
        raise ValueError(f"{name}: expected {expected}, got {value!r}")
    x = float(value)
    if not np.isfinite(x) or x < 0 or (strict and x == 0):
        raise ValueError(f"{name}: expected {expected}, got {value!r}")
    return x


def is_number(value: Any) -> bool:
    """A real number: an int or float (numpy's too), not a bool and not a string."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


MAX_SEED = 2**32 - 1
"""The largest seed: one 32-bit word, as the suite's seeds (``suite.errors.MAX_SEED``, the
range of numpy's legacy ``RandomState`` behind the tasks' noise) and the CLI's ``--seeds``,
so that the API and the command line accept the same seeds."""


def seed_generator(seed: Any, name: str = "seed") -> np.random.Generator:
    """The optimiser's one generator from ``seed``: None (fresh entropy), an integer in
    ``[0, MAX_SEED]``, or a ``numpy.random.Generator`` (returned as it is: a restarted
    search draws on)."""
    if isinstance(seed, np.random.Generator):
        return seed
    integral = isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_))
    if seed is not None and (not integral or not 0 <= seed <= MAX_SEED):
        raise ValueError(f"{name}: expected None or an integer in [0, {MAX_SEED}], got "
                         f"{seed!r}")
    return np.random.default_rng(None if seed is None else int(seed))


def check_asked(asked: bool, owner: str) -> None:
    """Refuse ``tell()`` before any ``ask()``: an optimiser is told what it asked for."""
    if not asked:
        raise ValueError(
            f"tell: {owner} was told returns before any ask(); call ask() first and tell "
            f"the returns of the candidates it gave"
        )


def positive(value: Any, name: str) -> float:
    """Return ``value`` as a positive finite float."""
    return _finite_float(value, name, strict=True)


def non_negative(value: Any, name: str) -> float:
    """Return ``value`` as a finite float >= 0."""
    return _finite_float(value, name, strict=False)


def in_unit_interval(value: Any, name: str, *, closed: bool = True) -> float:
    """Return ``value`` as a float in [0, 1] (or [0, 1) with ``closed=False``)."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected a number in [0, 1], got {value!r}") from exc
    ok = 0.0 <= x <= 1.0 if closed else 0.0 <= x < 1.0
    if not ok:
        interval = "[0, 1]" if closed else "[0, 1)"
        raise ValueError(f"{name}: expected a number in {interval}, got {value!r}")
    return x


def at_least_one(value: Any, name: str) -> float:
    """Return ``value`` as a finite float >= 1 (a growth or boost factor)."""
    x = positive(value, name)
    if x < 1.0:
        raise ValueError(f"{name}: expected a number >= 1, got {value!r}")
    return x


def restart_limit(value: Any) -> int | None:
    """``max_restarts``: None (until the budget ends) or an int >= 0."""
    return None if value is None else integer(value, "max_restarts", 0)


def integer(value: Any, name: str, minimum: int = 1) -> int:
    """Return ``value`` as an int >= ``minimum`` (bools and fractional numbers refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def unknown_name(kind: str, name: str, choices: Iterable[str]) -> ValueError:
    """Error for an unknown name, suggesting the closest known ones (difflib)."""
    choices = sorted(choices)
    close = difflib.get_close_matches(str(name), choices, n=3, cutoff=0.5)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    return ValueError(f"unknown {kind} {name!r}{hint} (known: {', '.join(choices)})")


def check_options(owner: str, options: Mapping[str, Any], known: Iterable[str]) -> None:
    """Refuse option names not in ``known``, suggesting close ones."""
    known = list(known)
    for key in options:
        if key not in known:
            raise unknown_name(f"option for {owner}", key, known)
