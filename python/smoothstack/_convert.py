"""Argument conversion at the Python boundary: every bad argument is an InvalidInputError."""

from __future__ import annotations

from typing import Any

import numpy as np

from .exceptions import InvalidInputError


def real_array(value: Any, what: str, ndim: int | None = None) -> np.ndarray:
    """``value`` as a float64 array (complex and non-numeric input refused)."""
    if type(value) is np.ndarray and value.dtype == np.float64:  # the common case, fast
        if ndim is not None and value.ndim != ndim:
            shape = "(m, n)" if ndim == 2 else "(m,)"
            raise InvalidInputError(f"{what} must be {ndim}-D {shape}, got shape {value.shape}")
        return value
    try:
        raw = np.asarray(value)
    except Exception as err:  # noqa: BLE001 - numpy raises many kinds here
        raise InvalidInputError(f"{what} must be a numeric array ({err})") from None
    if np.iscomplexobj(raw):
        raise InvalidInputError(f"{what} must be real, got a complex array")
    try:
        array = raw.astype(np.float64, copy=False)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a numeric array, got {value!r}") from None
    if ndim is not None and array.ndim != ndim:
        shape = "(m, n)" if ndim == 2 else "(m,)"
        raise InvalidInputError(f"{what} must be {ndim}-D {shape}, got shape {array.shape}")
    return array


def real(value: Any, what: str) -> float:
    """``value`` as a float (bool and non-numbers refused)."""
    if isinstance(value, bool) or np.iscomplexobj(value):
        raise InvalidInputError(f"{what} must be a real number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be a number, got {value!r}") from None


def integer(value: Any, what: str) -> int:
    """``value`` as an int (floats with a fractional part and non-numbers refused)."""
    if isinstance(value, bool):
        raise InvalidInputError(f"{what} must be an integer, got {value!r}")
    try:
        as_int = int(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} must be an integer, got {value!r}") from None
    if as_int != value:
        raise InvalidInputError(f"{what} must be an integer, got {value!r}")
    return as_int


def optional_real(value: Any, what: str) -> float | None:
    """None, or ``value`` as a float."""
    return None if value is None else real(value, what)
