"""Small array and planar-geometry helpers shared by the library's packages (private).

One home for the helpers every floor needs: read-only arrays, checked positive
numbers and vectors, planar rotations and cross products (numpy or CasADi), and
attributes read through a composed record.
Nothing here knows about grasps.

Import convention::

    from codesign._util import frozen, positive, rotation
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from codesign.errors import ModelError

__all__ = [
    "counted",
    "cross",
    "frozen",
    "perp",
    "positive",
    "reads_through",
    "rotation",
    "rotation_sx",
    "vector",
]


def frozen(value: Any, dtype: Any = float) -> np.ndarray:
    """A read-only copy of ``value`` as an array of ``dtype``."""
    arr = np.array(value, dtype=dtype)
    arr.setflags(write=False)
    return arr


def positive(owner: str, name: str, value: Any, unit: str, error: type = ModelError) -> float:
    """``value`` as a finite float > 0, or ``error`` naming ``owner``, ``name`` and ``unit``.

    Parameters
    ----------
    owner, name : str
        Who checks and what, for the message.
    value : number
    unit : str
        Unit for the message, without brackets (``"m"``, ``"-"``).
    error : type
        Exception raised (a :class:`~codesign.errors.CodesignError` subclass).
    """
    if isinstance(value, bool):
        raise error(f"{owner}: {name} must be a number [{unit}], got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise error(f"{owner}: {name} must be a number [{unit}], got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise error(f"{owner}: {name} must be finite and > 0 [{unit}], got {value!r}")
    return v


def vector(owner: str, name: str, value: Any, n: int, unit: str) -> np.ndarray:
    """``value`` as a read-only vector of ``n`` finite floats, or :class:`ModelError`."""
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ModelError(f"{owner}: {name} must be {n} finite numbers [{unit}], got {value!r}")
    return frozen(arr)


def rotation(theta: float) -> np.ndarray:
    """The 2×2 rotation matrix by ``theta`` [rad] (numpy)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def rotation_sx(angle: Any) -> Any:
    """The 2×2 rotation matrix of a CasADi scalar ``angle`` [rad]."""
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))


def cross(a: Any, b: Any) -> Any:
    """z-component of the planar cross product ``a × b`` (numpy, batched over ``...``, or CasADi).

    For numpy arrays the last axis holds the two components.
    """
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return a[0] * b[1] - a[1] * b[0]


def perp(v: Any) -> Any:
    """``Ĵ v``: the planar vector rotated by +90° (CasADi)."""
    return ca.vertcat(-v[1], v[0])


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """``"1 pair"``, ``"2 pairs"``: a count with its noun in the right number."""
    return f"{n} {noun if n == 1 else (plural or noun + 's')}"


def reads_through(attribute: str, record: type) -> Callable[[type], type]:
    """Class decorator: each field of the dataclass ``record`` read through ``self.<attribute>``.

    ``@reads_through("stability", StabilityRecord)`` gives a class a read-only
    property per field of :class:`codesign.stability.StabilityRecord`
    (``obj.margin`` is ``obj.stability.margin``), generated from the record's
    fields so that the names are declared once. A class that defines one of
    those names itself is refused (``TypeError``: a programming error).
    """

    def decorate(cls: type) -> type:
        for f in dataclasses.fields(record):
            if f.name in cls.__dict__:
                raise TypeError(f"{cls.__name__} already defines {f.name!r}")
            units = f.metadata.get("units", "")
            text = f"``{attribute}.{f.name}``" + (f" [{units}]" if units else "")
            prop = property(lambda self, _n=f.name: getattr(getattr(self, attribute), _n),
                            doc=f"{text} (read through).")  # fmt: skip
            setattr(cls, f.name, prop)
        return cls

    return decorate
