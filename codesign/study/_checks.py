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

__all__ = [
    "MAX_MAGNITUDE",
    "MAX_NAME_LENGTH",
    "MAX_NESTING",
    "MAX_STRING_LENGTH",
    "MAX_STUDY_BYTES",
    "MIN_MAGNITUDE",
    "InvalidStudyKey",
]

MAX_MAGNITUDE = 1e15
"""Largest magnitude of a real number of a study (SI units; IPOPT's [solver] options aside)."""
MIN_MAGNITUDE = 1e-30
"""Smallest value of a study's positive quantities (the mass properties take r⁴)."""
MAX_NESTING = 16
"""Deepest nesting of arrays and tables in a study file."""
MAX_STRING_LENGTH = 10_000
"""Longest string (value or key) in a study file [characters]."""
MAX_NAME_LENGTH = 200
"""Longest study or object name [characters] (they name HDF5 groups and files)."""
MAX_STUDY_BYTES = 16_000_000
"""Largest study file [bytes]."""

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
    try:
        x = float(v)
    except OverflowError:  # an integer beyond a double
        x = math.inf if v > 0 else -math.inf
        allow_inf = False
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise InvalidStudyKey(key, v, f"must be finite [{unit}]")
    if math.isfinite(x) and abs(x) > MAX_MAGNITUDE:
        raise InvalidStudyKey(key, v, f"must have a magnitude <= {MAX_MAGNITUDE:g} [{unit}]")
    if ok is not None and not ok(x):
        raise InvalidStudyKey(key, v, f"{rule} [{unit}]")
    return x


def _positive(key: str, v: Any, unit: str, what: str = "must", allow_inf: bool = False):
    x = _real(key, v, unit, lambda x: x > 0, f"{what} be > 0".strip(), allow_inf)
    if x < MIN_MAGNITUDE:
        raise InvalidStudyKey(key, v, f"must be >= {MIN_MAGNITUDE:g} [{unit}]")
    return x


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


def _label(key: str, v: Any) -> str:
    """A study or object name: non-empty, short, no '/', no control character, not '.'/'..'."""
    _text(key, v)
    if not v or "/" in v or v in (".", ".."):
        raise InvalidStudyKey(key, v, "must be a non-empty name without '/' (and not '.' or '..')")
    if len(v) > MAX_NAME_LENGTH:
        raise InvalidStudyKey(key, v, f"must be at most {MAX_NAME_LENGTH} characters, got {len(v)}")
    bad = _control(v)
    if bad is not None:
        raise InvalidStudyKey(key, v, f"must not contain control characters, got {bad!r}")
    return v


def _control(text: str, allowed: str = "") -> str | None:
    """The first control character of ``text`` (Unicode Cc, Cf, Zl, Zp) not in ``allowed``."""
    import unicodedata

    for ch in text:
        if ch not in allowed and unicodedata.category(ch) in ("Cc", "Cf", "Zl", "Zp"):
            return ch
    return None


def _free_text(key: str, v: Any) -> str:
    """Free text (a description): a string without control characters but newlines and tabs."""
    _text(key, v)
    bad = _control(v, "\n\t")
    if bad is not None:
        raise InvalidStudyKey(key, v, f"must not contain control characters, got {bad!r}")
    return v


def check_document(data: Any) -> None:
    """Refuse a parsed study nested deeper than :data:`MAX_NESTING` or with over-long strings.

    Walks ``data`` without recursion; the error names the dotted key.
    """
    stack: list[tuple[str, Any, int]] = [("", data, 0)]
    while stack:
        key, value, depth = stack.pop()
        if depth > MAX_NESTING:
            raise InvalidStudyKey(
                key or "(top)", None, f"arrays and tables nest deeper than {MAX_NESTING} levels"
            )
        if isinstance(value, str) and len(value) > MAX_STRING_LENGTH:
            raise InvalidStudyKey(
                key, value, f"strings are at most {MAX_STRING_LENGTH} characters, got {len(value)}"
            )
        if isinstance(value, Mapping):
            for k, v in value.items():
                name = f"{key}.{_toml_key(k)}" if key else _toml_key(k)
                if len(k) > MAX_STRING_LENGTH:
                    raise InvalidStudyKey(
                        name[:100] + "...", None,
                        f"keys are at most {MAX_STRING_LENGTH} characters, got {len(k)}",
                    )  # fmt: skip
                stack.append((name, v, depth + 1))
        elif isinstance(value, list):
            stack.extend((f"{key}[{i}]", v, depth + 1) for i, v in enumerate(value))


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
