"""Argument conversion at the Python boundary: every bad argument is an InvalidInputError.

The one family of converters of the package; strict on purpose:

* a number is an ``int``, a ``float`` or a numpy integer/floating scalar (or a 0-d array of
  those) -- never a ``str``/``bytes`` (``"0.3"`` is refused, not parsed), never a ``bool``,
  never complex;
* an integer must fit in 64 bits (the C++ ``Index``); a float is accepted where an integer
  is expected only if it is finite and integral (``3.0``);
* an array has an integer or floating dtype (no strings, bools, objects or complex);
* a name is a non-empty ``str``.

Nothing here checks finiteness or ranges of floats: the C++ core does, with the same
typed error, so that C++ users get the same checks.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from .exceptions import InvalidInputError

_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1
_ARRAY_KINDS = "iuf"  # signed, unsigned, floating; not b (bool), c, O, U, S, V, M, m


def _scalar(value: Any) -> Any:
    """A 0-d numeric array as its scalar; anything else unchanged."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in _ARRAY_KINDS:
        return value[()]
    return value


def _is_bool(value: Any) -> bool:
    return isinstance(value, (bool, np.bool_))


def real(value: Any, what: str) -> float:
    """``value`` as a float: int, float or numpy real scalar (bool, str, complex refused)."""
    if isinstance(value, float):  # the common cases (dt at every step; np.float64), fast
        return float(value)
    if type(value) is int:
        return _int_as_float(value, what)
    value = _scalar(value)
    if _is_bool(value) or not isinstance(value, (numbers.Real, np.integer, np.floating)):
        raise InvalidInputError(f"{what} must be a real number, got {_short(value)}")
    return _int_as_float(value, what)


def _int_as_float(value: Any, what: str) -> float:
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        raise InvalidInputError(f"{what} is too large: {_short(value)}") from None


def optional_real(value: Any, what: str) -> float | None:
    """None, or ``value`` as a float (see :func:`real`)."""
    return None if value is None else real(value, what)


def integer(value: Any, what: str, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an int of 64 bits: an integer, or a finite integral float (``3.0``).

    Refused: bool, str, NaN, Inf, floats with a fractional part, |value| >= 2**63, and
    values outside [``minimum``, ``maximum``] when given.
    """
    if type(value) is int:  # the common case, fast
        as_int = value
    else:
        as_int = _as_int(value, what)
    if not _INT64_MIN <= as_int <= _INT64_MAX:
        raise InvalidInputError(
            f"{what} = {_short(as_int)} is out of the range of a 64-bit integer"
        )
    if minimum is not None and as_int < minimum:
        raise InvalidInputError(f"{what} must be >= {minimum}, got {as_int}")
    if maximum is not None and as_int > maximum:
        raise InvalidInputError(f"{what} must be <= {maximum}, got {as_int}")
    return as_int


def _as_int(value: Any, what: str) -> int:
    value = _scalar(value)
    if _is_bool(value) or not isinstance(value, (numbers.Real, np.integer, np.floating)):
        raise InvalidInputError(f"{what} must be an integer, got {_short(value)}")
    if isinstance(value, (numbers.Integral, np.integer)):
        return int(value)
    as_float = float(value)
    if not math.isfinite(as_float) or not as_float.is_integer():
        raise InvalidInputError(f"{what} must be an integer, got {_short(value)}")
    return int(as_float)


def boolean(value: Any, what: str) -> bool:
    """``value`` as a bool: True/False or a numpy bool only (1, "yes"... refused)."""
    if not _is_bool(value):
        raise InvalidInputError(f"{what} must be True or False, got {_short(value)}")
    return bool(value)


def name(value: Any, what: str) -> str:
    """``value`` as a non-empty str (None, numbers and bytes refused, not stringified)."""
    if not isinstance(value, str) or not value:
        raise InvalidInputError(f"{what} must be a non-empty string, got {_short(value)}")
    return str(value)


def real_array(value: Any, what: str, ndim: int | None = None) -> np.ndarray:
    """``value`` as a float64 array of an integer or floating dtype.

    Refused: str/bytes, arrays of strings (numeric or not), bools, objects or complex
    numbers, and a number of dimensions other than ``ndim`` (when given).
    """
    if type(value) is np.ndarray and value.dtype == np.float64:  # the common case, fast
        array = value
    else:
        if isinstance(value, (str, bytes)) or value is None:
            raise InvalidInputError(f"{what} must be a numeric array, got {_short(value)}")
        try:
            raw = np.asarray(value)
        except Exception as err:  # noqa: BLE001 - numpy raises many kinds here
            raise InvalidInputError(f"{what} must be a numeric array ({err})") from None
        kind = raw.dtype.kind
        if kind == "c":
            raise InvalidInputError(f"{what} must be real, got a complex array")
        if kind not in _ARRAY_KINDS:
            raise InvalidInputError(
                f"{what} must be an array of numbers, got dtype {raw.dtype} ({_short(value)})"
            )
        array = raw.astype(np.float64, copy=False)
    if ndim is not None and array.ndim != ndim:
        shape = "(m, n)" if ndim == 2 else "(m,)" if ndim == 1 else f"{ndim}-D"
        raise InvalidInputError(f"{what} must be {ndim}-D {shape}, got shape {array.shape}")
    return array


def finite_real(value: Any, what: str) -> float:
    """``value`` as a finite float (see :func:`real`; NaN and Inf refused as well)."""
    out = real(value, what)
    if not math.isfinite(out):
        raise InvalidInputError(f"{what} must be finite, got {out}")
    return out


def vector(value: Any, size: int, what: str) -> np.ndarray:
    """``value`` as a new finite float64 vector of shape ``(size,)`` (see :func:`real_array`)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise InvalidInputError(f"{what} must be an array of shape ({size},), got {value!r}")
    arr = np.array(real_array(value, what), copy=True)
    if arr.shape != (size,):
        raise InvalidInputError(f"{what} must have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be finite (got NaN or Inf)")
    return arr


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def readonly(values: Any, dtype: Any = np.float64) -> np.ndarray:
    """A read-only copy of ``values`` as an array of ``dtype`` (what the package hands out)."""
    out = np.array(values, dtype=dtype)
    out.flags.writeable = False
    return out
