"""Argument conversion at the Python boundary: every bad argument is an InvalidInputError.

The converters are the bindings' own (``bindings/arguments.hpp``, bound as
``smoothstack._core.as_*``): one family for the whole package, strict on purpose. A number is
an ``int``, a ``float`` or a numpy integer/floating scalar -- never a ``str`` (``"0.3"`` is
refused, not parsed), a ``bool`` or a complex; an integer fits in 64 bits (``3.0`` is 3); an
array has an integer or floating dtype; a name is a non-empty ``str``. Finiteness and ranges
are the C++ core's business unless a converter says so.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._core import as_array as real_array
from ._core import as_flag as boolean
from ._core import as_integer as integer
from ._core import as_name as name
from ._core import as_real as real
from .exceptions import InvalidInputError

__all__ = ["boolean", "finite_real", "integer", "name", "readonly", "real", "real_array", "vector"]


def finite_real(value: Any, what: str) -> float:
    """``value`` as a finite float (see :func:`real`; NaN and Inf refused as well)."""
    out = real(value, what)
    if not math.isfinite(out):
        raise InvalidInputError(f"{what} must be finite, got {out}")
    return out


def vector(value: Any, size: int, what: str) -> np.ndarray:
    """``value`` as a new finite float64 vector of shape ``(size,)`` (see :func:`real_array`)."""
    arr = np.array(real_array(value, what), copy=True)
    if arr.shape != (size,):
        raise InvalidInputError(f"{what} must have shape ({size},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{what} must be finite (got NaN or Inf)")
    return arr


def readonly(values: Any, dtype: Any = np.float64) -> np.ndarray:
    """A read-only copy of ``values`` as an array of ``dtype`` (what the package hands out)."""
    out = np.array(values, dtype=dtype)
    out.flags.writeable = False
    return out
