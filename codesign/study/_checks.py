"""Study errors, value checks and TOML literals shared by the study tables (private).

Import convention::

    import codesign as cds
    from codesign.study import InvalidStudyKey
"""

from __future__ import annotations

import difflib
import json
import math
import numbers
import os
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from codesign.errors import StudyError

__all__ = ["InvalidStudyKey"]

# ---------------------------------------------------------------------------
# errors and value checks
# ---------------------------------------------------------------------------


class InvalidStudyKey(StudyError):
    """A bad value (or a missing or unknown key) in a study.

    Parameters
    ----------
    key : str
        Dotted key, e.g. ``"contact.nu"`` or ``"object[1].r"``.
    value : object or None
        The offending value as given; None when the key is missing.
    reason : str
        What is wrong.
    source : str or None
        The study file (or ``"<string>"``), once known.
    """

    def __init__(self, key: str, value: Any, reason: str, source: str | None = None):
        self.key, self.value, self.reason, self.source = key, value, reason, source
        head = f"{source}: " if source else ""
        shown = "" if value is None else f" = {_show(value)}"
        super().__init__(f"{head}{key}{shown}: {reason}")

    def __reduce__(self):
        return (type(self), (self.key, self.value, self.reason, self.source))

    def located(self, source: str, prefix: str | None = None, new: str | None = None):
        """The same error attributed to ``source``, key prefix ``prefix`` renamed ``new``."""
        key = self.key
        if prefix is not None and new is not None and key.startswith(prefix):
            key = new + key[len(prefix) :]
        return InvalidStudyKey(key, self.value, self.reason, source)


def _show(value: Any, limit: int = 80) -> str:
    """A value written as TOML, shortened to ``limit`` characters."""
    if isinstance(value, Mapping):
        text = "{" + ", ".join(f"{k} = {_show(v)}" for k, v in value.items()) + "}"
    else:
        try:
            text = _toml_value(value)
        except TypeError:
            text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list | tuple):
        return "an array"
    if isinstance(value, numbers.Integral):
        return "an integer"
    if isinstance(value, numbers.Real):
        return "a number"
    return type(value).__name__


def _suggest(word: str, choices: Any) -> str:
    """``"; did you mean 'x'?"`` for the closest of ``choices`` (case-insensitive first)."""
    choices = [str(c) for c in choices]
    same = [c for c in choices if c.lower() == word.lower()]
    close = same or difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def _is_number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


def _real(key: str, v: Any, unit: str, ok=None, rule: str = "", allow_inf: bool = False):
    """``v`` as a float; ``ok(x)`` must hold, else the reason is ``rule``."""
    if not _is_number(v):
        raise InvalidStudyKey(key, v, f"must be a number [{unit}], got {_kind(v)}")
    x = float(v)
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise InvalidStudyKey(key, v, f"must be finite [{unit}]")
    if ok is not None and not ok(x):
        raise InvalidStudyKey(key, v, f"{rule} [{unit}]")
    return x


def _positive(key: str, v: Any, unit: str, what: str = "must", allow_inf: bool = False):
    return _real(key, v, unit, lambda x: x > 0, f"{what} be > 0".strip(), allow_inf)


def _nonnegative(key: str, v: Any, unit: str, what: str = "must"):
    return _real(key, v, unit, lambda x: x >= 0, f"{what} be >= 0".strip())


INT64_MAX = 2**63 - 1
"""The largest integer a results file (HDF5 int64) holds."""


def _integer(key: str, v: Any, minimum: int, what: str = "", maximum: int = INT64_MAX) -> int:
    """``v`` as an int in ``[minimum, maximum]``; a TOML integer (``8``, not ``8.0`` or ``1e9``)."""
    if isinstance(v, bool | np.bool_) or not isinstance(v, numbers.Integral):
        hint = ""
        if _is_number(v) and math.isfinite(v) and float(v).is_integer():
            hint = f" (write {int(v)} without a decimal point or exponent)"
        raise InvalidStudyKey(key, v, f"must be an integer{what}, got {_kind(v)}{hint}")
    if v < minimum and maximum >= INT64_MAX:
        raise InvalidStudyKey(key, v, f"must be an integer >= {minimum}{what}")
    if not minimum <= v <= maximum:
        raise InvalidStudyKey(key, v, f"must be an integer in [{minimum}, {maximum}]{what}")
    return int(v)


def _boolean(key: str, v: Any) -> bool:
    if not isinstance(v, bool | np.bool_):
        raise InvalidStudyKey(key, v, f"must be true or false, got {_kind(v)}")
    return bool(v)


def _text(key: str, v: Any, what: str = "a string") -> str:
    if not isinstance(v, str):
        raise InvalidStudyKey(key, v, f"must be {what}, got {_kind(v)}")
    return v


def _choice(key: str, v: Any, choices: tuple[str, ...]) -> str:
    _text(key, v, f"one of {list(choices)}")
    if v not in choices:
        raise InvalidStudyKey(key, v, f"must be one of {list(choices)}{_suggest(v, choices)}")
    return v


def _vector(key: str, v: Any, n: int, unit: str, allow_inf: bool = False) -> tuple[float, ...]:
    if isinstance(v, str | Mapping) or not isinstance(v, list | tuple | np.ndarray):
        raise InvalidStudyKey(key, v, f"must be an array of {n} numbers [{unit}], got {_kind(v)}")
    if len(v) != n:
        raise InvalidStudyKey(key, v, f"must have {n} entries [{unit}], got {len(v)}")
    return tuple(_real(f"{key}[{i}]", x, unit, allow_inf=allow_inf) for i, x in enumerate(v))


def _points(key: str, v: Any) -> tuple[tuple[float, float], ...]:
    if isinstance(v, str | Mapping) or not isinstance(v, list | tuple | np.ndarray):
        raise InvalidStudyKey(key, v, f"must be an array of [x, y] points [m], got {_kind(v)}")
    if len(v) < 3:
        raise InvalidStudyKey(key, v, f"needs at least 3 points [x, y] [m], got {len(v)}")
    return tuple(_vector(f"{key}[{i}]", p, 2, "m") for i, p in enumerate(v))  # type: ignore[misc]


def _pairs(key: str, v: Any) -> dict[str, Any]:
    """A mapping or a sequence of (name, value) pairs as a dict with str keys."""
    if isinstance(v, Mapping):
        items = list(v.items())
    elif isinstance(v, list | tuple) and all(
        isinstance(p, list | tuple) and len(p) == 2 for p in v
    ):
        items = [tuple(p) for p in v]
    else:
        raise InvalidStudyKey(key, v, f"must be a table, got {_kind(v)}")
    for name, _ in items:
        _text(f"{key}", name, "a table with string keys")
    return dict(items)


def _model_error(default_key: str, exc: Exception, keys: tuple[str, ...], prefix: str):
    """Wrap a ModelError/TopologyError ``"Owner: name ..."`` into an InvalidStudyKey."""
    text = str(exc)
    match = re.match(r"^[\w.]+: (\w+)", text)
    key = default_key
    if match and match.group(1) in keys:
        key = f"{prefix}.{match.group(1)}"
    return InvalidStudyKey(key, None, text)


# ---------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key, ensure_ascii=False)


def _toml_value(v: Any) -> str:
    """A TOML literal for a bool, number, string, path, array or (inline) table."""
    if isinstance(v, bool | np.bool_):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        x = float(v)
        if math.isnan(x):
            return "nan"
        return ("inf" if x > 0 else "-inf") if math.isinf(x) else repr(x)
    if isinstance(v, str | os.PathLike):
        return json.dumps(str(v), ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list | tuple | np.ndarray):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"no TOML form for {type(v).__name__}")
